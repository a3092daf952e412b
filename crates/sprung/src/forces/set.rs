//! The force set (physics.md §4): a world's forces sorted by kind, and the one order in
//! which they are summed.
//!
//! The kinds are the model's springs (summed along the spring plan, and fused with the
//! particle update by the Euler pair), uniform accelerations (gravity: added after the
//! division by the mass, which is exact and saves a pass), magnetic fields (which the
//! `boris` integrator applies as a rotation instead of a force), every other force, and
//! the control forces. Each force is sorted once, when it is added, by the kind it reports
//! ([`Force::kind`]); no evaluation asks a force what it is.
//!
//! A sum of forces is, in this order and nothing else: the magnetic fields and the other
//! forces in the order they were added, then the control forces, then the springs; the
//! accelerations are a_i = w_i·f_i + Σ g, the uniform accelerations summed in the order
//! added (in f64). Every integrator and the fused pass follow it, so they agree bit for bit.

use super::{ControlForce, Force, ForceContext, Gravity, Magnetic, SpringForces};
use crate::real::{Real, Vec3, Vector3, vec3_from};

/// What a force is to the force set, reported by [`Force::kind`] when it is added.
#[derive(Clone, Copy, Debug)]
pub enum ForceKind<'a> {
    /// A force summed as it is, in the order added.
    Other,
    /// The model's springs ([`SpringForces`]).
    Springs,
    /// The same acceleration for every particle: this gravity is kept in the force's place.
    Uniform(&'a Gravity),
    /// The magnetic force q·v×B of this field, which is kept in the force's place.
    Magnetic(&'a Magnetic),
}

/// The kinds of the force set, for code that reads the forces ([`ForceSet::kinds`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ForceGroup {
    /// The model's springs.
    Springs,
    /// A uniform acceleration.
    Uniform,
    /// A magnetic field.
    Magnetic,
    /// Any other force.
    Other,
}

/// Which forces a sum takes as forces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Magnetism {
    /// The magnetic fields are forces q·v×B like the others.
    AsForce,
    /// The magnetic fields are left out (the integrator rotates the velocities instead).
    Rotated,
}

/// Where the force added k-th is kept.
#[derive(Clone, Copy, Debug)]
enum Slot {
    Springs(usize),
    Uniform(usize),
    Magnetic(usize),
    Other(usize),
}

/// A world's forces by kind, with the order they were added in.
pub struct ForceSet<R: Real> {
    springs: Vec<SpringForces<R>>,
    uniform: Vec<Gravity>,
    magnetic: Vec<Magnetic>,
    other: Vec<Box<dyn Force<R>>>,
    control: Vec<ControlForce<R>>,
    /// Every force but the control forces, in the order added.
    order: Vec<Slot>,
}

impl<R: Real> Default for ForceSet<R> {
    fn default() -> Self {
        Self {
            springs: Vec::new(),
            uniform: Vec::new(),
            magnetic: Vec::new(),
            other: Vec::new(),
            control: Vec::new(),
            order: Vec::new(),
        }
    }
}

impl<R: Real> ForceSet<R> {
    /// An empty set.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `force` after those already there, sorted by the kind it reports.
    pub fn add(&mut self, force: Box<dyn Force<R>>) {
        match force.kind() {
            ForceKind::Springs => return self.add_springs(SpringForces::new()),
            ForceKind::Uniform(g) => {
                let g = g.clone();
                return self.add_uniform(g);
            }
            ForceKind::Magnetic(m) => {
                let m = m.clone();
                return self.add_magnetic(m);
            }
            ForceKind::Other => {}
        }
        self.add_other(force);
    }

    /// Adds the model's springs as a force.
    pub fn add_springs(&mut self, springs: SpringForces<R>) {
        self.order.push(Slot::Springs(self.springs.len()));
        self.springs.push(springs);
    }

    /// Adds a uniform acceleration.
    pub fn add_uniform(&mut self, gravity: Gravity) {
        self.order.push(Slot::Uniform(self.uniform.len()));
        self.uniform.push(gravity);
    }

    /// Adds a magnetic field.
    pub fn add_magnetic(&mut self, field: Magnetic) {
        self.order.push(Slot::Magnetic(self.magnetic.len()));
        self.magnetic.push(field);
    }

    /// Adds a force summed as it is (whatever kind it reports).
    pub fn add_other(&mut self, force: Box<dyn Force<R>>) {
        self.order.push(Slot::Other(self.other.len()));
        self.other.push(force);
    }

    /// Adds a control force (summed after every other force but the springs).
    pub fn add_control(&mut self, force: ControlForce<R>) {
        self.control.push(force);
    }

    /// The number of forces, control forces not counted.
    #[must_use]
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether there is no force (control forces not counted).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The forces (control forces not included) in the order added, with their kinds.
    pub fn kinds(&self) -> impl Iterator<Item = (ForceGroup, &dyn Force<R>)> + '_ {
        self.order.iter().map(move |s| match *s {
            Slot::Springs(i) => (ForceGroup::Springs, &self.springs[i] as &dyn Force<R>),
            Slot::Uniform(i) => (ForceGroup::Uniform, &self.uniform[i] as &dyn Force<R>),
            Slot::Magnetic(i) => (ForceGroup::Magnetic, &self.magnetic[i] as &dyn Force<R>),
            Slot::Other(i) => (ForceGroup::Other, &*self.other[i]),
        })
    }

    /// The forces (control forces not included) in the order added.
    pub fn iter(&self) -> impl Iterator<Item = &dyn Force<R>> + '_ {
        self.kinds().map(|(_, f)| f)
    }

    /// The forces summed as they are, then the control forces, mutable (for code that
    /// evaluates one force at a time).
    pub fn others_mut(&mut self) -> impl Iterator<Item = &mut dyn Force<R>> + '_ {
        let other = self.other.iter_mut().map(|f| &mut **f as &mut dyn Force<R>);
        let control = self.control.iter_mut().map(|f| f as &mut dyn Force<R>);
        other.chain(control)
    }

    /// The model's springs as forces (one in a world as made).
    #[must_use]
    pub fn springs(&self) -> &[SpringForces<R>] {
        &self.springs
    }

    /// As [`springs`](Self::springs), mutable.
    pub fn springs_mut(&mut self) -> &mut [SpringForces<R>] {
        &mut self.springs
    }

    /// The uniform accelerations, in the order added.
    #[must_use]
    pub fn uniform(&self) -> &[Gravity] {
        &self.uniform
    }

    /// The magnetic fields, in the order added.
    #[must_use]
    pub fn magnetic(&self) -> &[Magnetic] {
        &self.magnetic
    }

    /// The control forces, in the order added.
    #[must_use]
    pub fn control(&self) -> &[ControlForce<R>] {
        &self.control
    }

    /// Whether any force (control forces not counted) is external (`Force::is_external`).
    #[must_use]
    pub fn any_external(&self) -> bool {
        self.iter().any(|f| f.is_external())
    }

    /// Whether [`accumulate_others`](Self::accumulate_others) adds anything: a magnetic
    /// field, another force or a control force.
    #[must_use]
    pub fn has_others(&self) -> bool {
        !(self.magnetic.is_empty() && self.other.is_empty() && self.control.is_empty())
    }

    /// The sum of the uniform accelerations, m/s² (in f64, in the order added).
    #[must_use]
    pub fn uniform_acceleration(&self) -> Vec3<R> {
        let mut g = [0.0f64; 3];
        for u in &self.uniform {
            (0..3).for_each(|k| g[k] += u.g[k]);
        }
        vec3_from::<R>(g)
    }

    /// Adds the magnetic fields (if `magnetism` takes them as forces) and the other forces
    /// into `f` in the order added, then the control forces.
    pub fn accumulate_others(
        &mut self,
        ctx: &ForceContext<R>,
        f: &mut [Vec3<R>],
        magnetism: Magnetism,
    ) {
        let Self {
            magnetic,
            other,
            control,
            order,
            ..
        } = self;
        for slot in order.iter() {
            match *slot {
                Slot::Magnetic(i) if magnetism == Magnetism::AsForce => {
                    magnetic[i].accumulate(ctx, f);
                }
                Slot::Other(i) => other[i].accumulate(ctx, f),
                _ => {}
            }
        }
        for force in control.iter_mut() {
            force.accumulate(ctx, f);
        }
    }

    /// Adds the springs' forces into `f`.
    pub fn accumulate_springs(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        for s in &mut self.springs {
            s.accumulate(ctx, f);
        }
    }

    /// Writes the magnetic field B (tesla) of the magnetic fields at `ctx.x` into `b`;
    /// returns whether there is any (`b` is all zero when there is none).
    pub fn magnetic_field(&self, ctx: &ForceContext<R>, b: &mut [Vec3<R>]) -> bool {
        b.fill(Vec3::<R>::ZERO);
        for m in &self.magnetic {
            m.add_field::<R>(ctx.x, b);
        }
        !self.magnetic.is_empty()
    }
}

#[cfg(test)]
mod tests;
