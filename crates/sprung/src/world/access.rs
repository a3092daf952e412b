//! What a world lets one read: the model, the state, time and counts, the settings in use,
//! the forces and the control.

use super::World;
use crate::control::Control;
use crate::damping::VelocityDamping;
use crate::forces::ForceSet;
use crate::integrators::IntegratorKind;
use crate::integrators::System;
use crate::model::Model;
use crate::real::{Real, Vec3, Vector3};
use crate::state::State;

impl<R: Real> World<R> {
    /// The model.
    #[must_use]
    pub fn model(&self) -> &Model<R> {
        &self.model
    }
    /// The state as the integrator stores it (see `State::layout`).
    #[must_use]
    pub fn state(&self) -> &State<R> {
        &self.state
    }
    /// Positions, metres. The buffer is never reallocated once the world is made: every
    /// step, teleport and restore writes it in place (a particle count never changes), so a
    /// pointer to it, as Python's zero-copy `World.x` holds, stays valid as long as the
    /// world does.
    #[must_use]
    pub fn positions(&self) -> &[Vec3<R>] {
        &self.state.x
    }
    /// Whole-step velocities (m/s) at the current time, whatever the integrator stores.
    pub fn velocities(&mut self) -> Vec<Vec3<R>> {
        let mut out = vec![Vec3::<R>::ZERO; self.state.len()];
        self.velocities_into(&mut out);
        out
    }
    /// Writes whole-step velocities into `out` (length = particle count).
    pub fn velocities_into(&mut self, out: &mut [Vec3<R>]) {
        self.integrator
            .velocity(&mut system!(self), &self.state, R::lit(self.dt), out);
    }
    /// Simulated time, seconds.
    #[must_use]
    pub fn time(&self) -> f64 {
        self.state.t
    }
    /// Steps taken.
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Force evaluations so far.
    #[must_use]
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }
    /// The fixed step, seconds.
    #[must_use]
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The integrator.
    #[must_use]
    pub fn integrator(&self) -> IntegratorKind {
        self.integrator.kind()
    }
    /// Velocity damping.
    #[must_use]
    pub fn damping(&self) -> VelocityDamping {
        self.damping
    }
    /// The forces by kind (`ForceSet::iter`: in the order added, springs first; the
    /// control forces apart, `ForceSet::control`).
    #[must_use]
    pub fn forces(&self) -> &ForceSet<R> {
        &self.forces
    }
    /// The control (queued and scheduled discontinuities, explosions).
    #[must_use]
    pub fn control(&self) -> &Control {
        &self.control
    }
}
