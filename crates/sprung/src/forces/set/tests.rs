//! The force set: what each force is sorted into, and the order of the sum (physics.md §4.1).

use super::*;
use crate::forces::{Drag, Electric};
use crate::model::Model;
use crate::{ModelBuilder, Particle};

/// A force that says it is the given gravity (a user's uniform force).
struct SaysUniform(Gravity);

impl Force<f64> for SaysUniform {
    fn name(&self) -> &str {
        "says-uniform"
    }
    fn accumulate(&mut self, _ctx: &ForceContext<f64>, _f: &mut [Vec3<f64>]) {}
    fn kind(&self) -> ForceKind<'_> {
        ForceKind::Uniform(&self.0)
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

/// A force that says it is the model's springs.
struct SaysSprings;

impl Force<f64> for SaysSprings {
    fn name(&self) -> &str {
        "says-springs"
    }
    fn accumulate(&mut self, _ctx: &ForceContext<f64>, _f: &mut [Vec3<f64>]) {}
    fn kind(&self) -> ForceKind<'_> {
        ForceKind::Springs
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}

fn one_charge() -> Model<f64> {
    let mut b = ModelBuilder::new();
    let i = b.add_particle(Particle::at([0.0; 3], 1.0));
    b.set_charge(i, 1.0);
    b.finalize::<f64>().unwrap().0
}

#[test]
fn each_force_is_sorted_by_the_kind_it_reports_and_read_in_the_order_added() {
    let mut set = ForceSet::<f64>::new();
    set.add(Box::new(Drag::new(0.1, 0.0)));
    set.add(Box::new(Gravity::new([0.0, -2.0, 0.0])));
    set.add(Box::new(Magnetic::uniform([0.0, 0.0, 1.0])));
    set.add(Box::new(SaysUniform(Gravity::new([1.0, 0.0, 0.0]))));
    set.add(Box::new(SaysSprings));
    set.add_control(ControlForce::constant(vec![0], [1.0, 0.0, 0.0]));
    let kinds: Vec<(ForceGroup, &str)> = set.kinds().map(|(k, f)| (k, f.name())).collect();
    assert_eq!(
        kinds,
        [
            (ForceGroup::Other, "drag"),
            (ForceGroup::Uniform, "gravity"),
            (ForceGroup::Magnetic, "magnetic"),
            (ForceGroup::Uniform, "gravity"),
            (ForceGroup::Springs, "spring"),
        ]
    );
    assert_eq!((set.len(), set.control().len()), (5, 1));
    assert_eq!(set.springs().len(), 1);
    assert_eq!(set.magnetic(), [Magnetic::uniform([0.0, 0.0, 1.0])]);
    assert_eq!(
        set.uniform(),
        [
            Gravity::new([0.0, -2.0, 0.0]),
            Gravity::new([1.0, 0.0, 0.0])
        ]
    );
    assert_eq!(set.uniform_acceleration(), Vec3::<f64>::new(1.0, -2.0, 0.0));
    // The control force is not one of these; none of these is external.
    assert!(set.has_others() && !set.any_external());
}

#[test]
fn magnetic_fields_and_other_forces_are_summed_in_the_order_added() {
    // On x: the field gives 2^-53, the drag 2^-53, the electric field 1. Added in that order
    // the sum is (2^-53 + 2^-53) + 1 = 1 + 2^-52; the others first would give 1.
    let model = one_charge();
    let tiny = f64::EPSILON / 2.0;
    let (x, v) = ([Vec3::<f64>::ZERO], [Vec3::<f64>::new(-tiny, 1.0, 0.0)]);
    let ctx = ForceContext {
        model: &model,
        t: 0.0,
        x: &x,
        v: &v,
    };
    let mut set = ForceSet::<f64>::new();
    set.add(Box::new(Magnetic::uniform([0.0, 0.0, tiny])));
    set.add(Box::new(Drag::new(1.0, 0.0)));
    set.add(Box::new(Electric::<f64>::uniform([1.0, 0.0, 0.0]).unwrap()));
    let mut f = [Vec3::<f64>::ZERO];
    set.accumulate_others(&ctx, &mut f, Magnetism::AsForce);
    assert_eq!(f[0].x, 1.0 + f64::EPSILON);
    // Without the field (Boris rotates instead): the drag, then the electric field.
    let mut f = [Vec3::<f64>::ZERO];
    set.accumulate_others(&ctx, &mut f, Magnetism::Rotated);
    assert_eq!(f[0].x, 1.0);
    assert_eq!(f[0].y, -1.0);
    // B is the field's alone, and only where there is one.
    let mut b = [Vec3::<f64>::new(1.0, 1.0, 1.0)];
    assert!(set.magnetic_field(&ctx, &mut b));
    assert_eq!(b[0], Vec3::<f64>::new(0.0, 0.0, tiny));
    let mut b = [Vec3::<f64>::new(1.0, 1.0, 1.0)];
    assert!(!ForceSet::<f64>::new().magnetic_field(&ctx, &mut b));
    assert_eq!(b[0], Vec3::<f64>::ZERO);
}
