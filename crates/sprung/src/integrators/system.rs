//! What an integrator may ask of the world: accelerations a(t, x, v), summed by the world's
//! force set in its one order (forces/set.rs), and the fused spring-and-update pass.

use super::{FusedUpdate, scratch};
use crate::forces::{ForceContext, ForceSet, Magnetism};
use crate::model::Model;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};

/// What an integrator may ask of the world: accelerations a(t, x, v).
pub struct System<'a, R: Real> {
    /// The model.
    pub model: &'a Model<R>,
    /// The forces, by kind (control forces included).
    pub forces: &'a mut ForceSet<R>,
    /// Counts force evaluations.
    pub evaluations: &'a mut u64,
    /// Whether integrators may use the fused spring-and-update pass ([`System::fused_step`]).
    pub fused: bool,
}

/// What a step already knows about the finiteness of the new state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Finite {
    /// Nothing: the world checks every position and velocity.
    Unchecked,
    /// Checked during the step: the first particle whose position or velocity is not
    /// finite, if any.
    Checked(Option<usize>),
}

/// What [`System::fused_step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FusedStep {
    /// Nothing: the fused pass is off, or the model's springs are not one force of this
    /// system; the integrator takes its generic path.
    Unavailable,
    /// The step, checked for non-finite values on the way.
    Done(Finite),
}

impl<R: Real> System<'_, R> {
    /// Writes a_i = w_i·Σ f_i(t, x, v) into `a` (zero for pinned particles).
    pub fn acceleration(&mut self, t: f64, x: &[Vec3<R>], v: &[Vec3<R>], a: &mut [Vec3<R>]) {
        self.accelerations(t, x, v, a, Magnetism::AsForce);
    }

    /// As [`acceleration`](Self::acceleration) but without the magnetic fields, which the
    /// Boris integrator applies as a rotation.
    pub fn acceleration_without_magnetic(
        &mut self,
        t: f64,
        x: &[Vec3<R>],
        v: &[Vec3<R>],
        a: &mut [Vec3<R>],
    ) {
        self.accelerations(t, x, v, a, Magnetism::Rotated);
    }

    /// As [`acceleration`](Self::acceleration) but without the springs, which the XPBD
    /// solver turns into constraints: a_i = w_i·Σ f_i + the uniform accelerations over every
    /// other force and the control forces (zero for pinned particles).
    pub fn acceleration_without_springs(
        &mut self,
        t: f64,
        x: &[Vec3<R>],
        v: &[Vec3<R>],
        a: &mut [Vec3<R>],
    ) {
        *self.evaluations += 1;
        a.fill(Vec3::<R>::ZERO);
        let ctx = ForceContext {
            model: self.model,
            t,
            x,
            v,
        };
        self.forces.accumulate_others(&ctx, a, Magnetism::AsForce);
        self.to_accelerations(a);
    }

    /// Writes the magnetic field B (tesla) of the magnetic fields at `x` into `b`; returns
    /// whether there is any magnetic field (`b` is all zero when there is none).
    pub fn magnetic_field(
        &mut self,
        t: f64,
        x: &[Vec3<R>],
        v: &[Vec3<R>],
        b: &mut [Vec3<R>],
    ) -> bool {
        let ctx = ForceContext {
            model: self.model,
            t,
            x,
            v,
        };
        self.forces.magnetic_field(&ctx, b)
    }

    fn accelerations(
        &mut self,
        t: f64,
        x: &[Vec3<R>],
        v: &[Vec3<R>],
        a: &mut [Vec3<R>],
        magnetism: Magnetism,
    ) {
        *self.evaluations += 1;
        a.fill(Vec3::<R>::ZERO);
        let ctx = ForceContext {
            model: self.model,
            t,
            x,
            v,
        };
        // The force set's order, the same as the fused pass's (forces/set.rs).
        self.forces.accumulate_others(&ctx, a, magnetism);
        self.forces.accumulate_springs(&ctx, a);
        self.to_accelerations(a);
    }

    /// Turns the summed forces `f` into a = w·f + the uniform accelerations in place.
    fn to_accelerations(&self, f: &mut [Vec3<R>]) {
        let g = self.forces.uniform_acceleration();
        // A pinned particle gets exactly zero, even when a force is infinite (inf·0 = NaN).
        let w = &self.model.inv_mass;
        parallel::for_each(f, |i, ai| {
            *ai = if w[i] == R::zero() {
                Vec3::<R>::ZERO
            } else {
                *ai * w[i] + g
            }
        });
    }

    /// One pass that sums the forces at (t, x, v) and updates each particle while its chunk
    /// is in cache: `update` is applied with the same a_i as
    /// [`acceleration`](Self::acceleration) gives (bit for bit). The forces other than
    /// springs and uniform accelerations, if any, are summed into `scratch_f` first. Does
    /// nothing when the fused pass is off or the model's springs are not one force of this
    /// system ([`FusedStep::Unavailable`]).
    pub fn fused_step(
        &mut self,
        t: f64,
        x: &mut [Vec3<R>],
        v: &mut [Vec3<R>],
        scratch_f: &mut Vec<Vec3<R>>,
        update: FusedUpdate<R>,
    ) -> FusedStep {
        if !self.fused || self.forces.springs().len() != 1 {
            return FusedStep::Unavailable;
        }
        *self.evaluations += 1;
        let base = if self.forces.has_others() {
            scratch(scratch_f, x.len());
            scratch_f.fill(Vec3::<R>::ZERO);
            let ctx = ForceContext {
                model: self.model,
                t,
                x: &*x,
                v: &*v,
            };
            self.forces
                .accumulate_others(&ctx, scratch_f, Magnetism::AsForce);
            Some(scratch_f.as_mut_slice())
        } else {
            None
        };
        let g = self.forces.uniform_acceleration();
        let springs = &mut self.forces.springs_mut()[0];
        FusedStep::Done(Finite::Checked(
            springs.fused_update(self.model, x, v, base, g, update),
        ))
    }
}
