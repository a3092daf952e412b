//! Leapfrog (physics.md §2): the symplectic-Euler update on a staggered velocity.
//!
//! The state holds v_{n−1/2}, started as v_{−1/2} = v_0 − a_0·dt/2. A step is
//! v_{n+1/2} = v_{n−1/2} + a_n·dt, p_{n+1} = p_n + v_{n+1/2}·dt. The whole-step velocity,
//! for energy and output, is v_{n−1/2} + a_n·dt/2. Order 2, symplectic, time-reversible.
//!
//! The acceleration at the end of a step is kept for the next one (one force evaluation per
//! step, and the whole-step velocity is always at hand). A change of dt re-staggers the
//! velocity about the current whole-step velocity, so nothing is silently wrong; the run
//! is then still second order, but exact reversibility holds only across steps of one dt.

use super::kept::Kept;
use super::{Finite, Integrator, IntegratorKind, System, axpy, kick, scratch};
use crate::error::Result;
use crate::parallel;
use crate::real::{Real, Vec3};
use crate::snapshot::{SnapshotReader, SnapshotWriter};
use crate::state::{State, VelocityLayout};

/// Leapfrog with a staggered velocity.
#[derive(Debug, Default)]
pub struct Leapfrog<R: Real> {
    /// a_n at the current positions, valid when fresh.
    a: Kept<R>,
    /// Predicted whole-step velocity (scratch).
    v_pred: Vec<Vec3<R>>,
}

impl<R: Real> Integrator<R> for Leapfrog<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::Leapfrog
    }

    fn save_state(&self, w: &mut SnapshotWriter) {
        self.a.save(w);
    }

    fn load_state(&mut self, r: &mut SnapshotReader, particles: usize) -> Result<()> {
        self.a.load(r, "leapfrog acceleration", particles)
    }

    fn start(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R) {
        state.x_prev.clear();
        self.a.compute(sys, state.t, &state.x, &state.v);
        let (a, h) = (&self.a.values, dt * R::lit(0.5));
        parallel::for_each(&mut state.v, |i, vi| *vi -= a[i] * h);
        state.layout = VelocityLayout::HalfStepBehind;
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        self.a.ensure(sys, state);
        kick(&mut state.v, &self.a.values, dt, damping);
        axpy(&mut state.x, &state.v, dt);
        // Velocity-dependent forces (spring damping, drag) see the whole-step velocity
        // predicted with the last acceleration, v_{n+1/2} + a_n·dt/2 (error O(dt²)), not the
        // half-step velocity (error O(dt), which would make damped runs first order).
        scratch(&mut self.v_pred, state.len());
        let (a, v, h) = (&self.a.values, &state.v, dt * R::lit(0.5));
        parallel::for_each(&mut self.v_pred, |i, p| *p = v[i] + a[i] * h);
        self.a
            .compute(sys, state.t + dt.as_f64(), &state.x, &self.v_pred);
        Finite::Unchecked
    }

    fn set_particle(
        &mut self,
        sys: &mut System<R>,
        state: &mut State<R>,
        i: usize,
        x: Vec3<R>,
        v: Vec3<R>,
        dt: R,
    ) {
        self.a.ensure(sys, state);
        state.x[i] = x;
        state.v[i] = v - self.a.values[i] * (dt * R::lit(0.5));
    }

    fn invalidate(&mut self) {
        self.a.fresh = false;
    }

    fn velocity(&mut self, sys: &mut System<R>, state: &State<R>, dt: R, out: &mut [Vec3<R>]) {
        self.a.ensure(sys, state);
        let (a, v, h) = (&self.a.values, &state.v, dt * R::lit(0.5));
        parallel::for_each(out, |i, o| *o = v[i] + a[i] * h);
    }

    fn change_dt(
        &mut self,
        sys: &mut System<R>,
        state: &mut State<R>,
        old: R,
        new: R,
    ) -> Result<()> {
        self.a.ensure(sys, state);
        // v_whole = v_{−old/2} + a·old/2, then v_{−new/2} = v_whole − a·new/2.
        let (a, h) = (&self.a.values, (old - new) * R::lit(0.5));
        parallel::for_each(&mut state.v, |i, vi| *vi += a[i] * h);
        self.a.fresh = false;
        Ok(())
    }
}
