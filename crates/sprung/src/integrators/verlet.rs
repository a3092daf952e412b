//! Position (Störmer) Verlet (physics.md §2): p_next = p_now + c·(p_now − p_old) + a·dt².
//!
//! The velocity is implicit. `State::x_prev` holds p_old; `State::v` is scratch holding
//! the whole-step velocity predicted with the last acceleration, (p_now − p_old)/dt +
//! a_prev·dt/2, which velocity-dependent forces see (second order, where the half-step
//! velocity alone would make damped runs first order).
//! Started from p_old = p_0 − v_0·dt + a_0·dt²/2 (second order from the first step); the
//! whole-step velocity reported is (p_now − p_old)/dt + a_now·dt/2.
//!
//! Operations (physics.md §2 and §5): an impulse moves p_old by −Δv·dt; a teleport moves
//! p_now and p_old together; velocity damping c is folded into the position update; a
//! change of dt rebuilds p_old from the whole-step velocity,
//! p_old' = p_now − v·dt' + a·dt'²/2, so position and velocity are both kept.

use super::kept::Kept;
use super::{Finite, Integrator, IntegratorKind, System, scratch};
use crate::error::Result;
use crate::parallel;
use crate::real::{Real, Vec3};
use crate::snapshot::{SnapshotReader, SnapshotWriter};
use crate::state::{State, VelocityLayout};

/// Position Verlet.
#[derive(Debug, Default)]
pub struct Verlet<R: Real> {
    /// a at the current positions, valid when fresh.
    a: Kept<R>,
}

impl<R: Real> Verlet<R> {
    fn ensure_acceleration(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R) {
        if !self.a.fresh {
            let inv_dt = R::one() / dt;
            let xp = &state.x_prev;
            let x = &state.x;
            parallel::for_each(&mut state.v, |i, v| *v = (x[i] - xp[i]) * inv_dt);
            self.a.compute(sys, state.t, &state.x, &state.v);
        }
    }
}

impl<R: Real> Integrator<R> for Verlet<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::Verlet
    }

    fn save_state(&self, w: &mut SnapshotWriter) {
        self.a.save(w);
    }

    fn load_state(&mut self, r: &mut SnapshotReader, particles: usize) -> Result<()> {
        self.a.load(r, "verlet acceleration", particles)
    }

    fn start(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R) {
        self.a.compute(sys, state.t, &state.x, &state.v);
        let half_dt2 = dt * dt * R::lit(0.5);
        let inv_dt = R::one() / dt;
        state.x_prev.clear();
        state.x_prev.resize(state.len(), Vec3::<R>::default());
        let (a, x) = (&self.a.values, &state.x);
        parallel::for_each2(&mut state.x_prev, &mut state.v, |i, xp, v| {
            *xp = x[i] - *v * dt + a[i] * half_dt2;
            *v = (x[i] - *xp) * inv_dt;
        });
        state.layout = VelocityLayout::Implicit;
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        self.ensure_acceleration(sys, state, dt);
        let (dt2, inv_dt, half_dt) = (dt * dt, R::one() / dt, dt * R::lit(0.5));
        let a = &self.a.values;
        let State { x, x_prev, v, .. } = state;
        parallel::for_each3(x, x_prev, v, |i, x, xp, v| {
            let now = *x;
            *x = now + (now - *xp) * damping + a[i] * dt2;
            *xp = now;
            // Predicted whole-step velocity for velocity-dependent forces (O(dt²)).
            *v = (*x - now) * inv_dt + a[i] * half_dt;
        });
        self.a
            .compute(sys, state.t + dt.as_f64(), &state.x, &state.v);
        Finite::Unchecked
    }

    fn velocity(&mut self, sys: &mut System<R>, state: &State<R>, dt: R, out: &mut [Vec3<R>]) {
        // The kept acceleration is always fresh here except right after an impulse or
        // teleport; then the scratch velocity is stale too, so rebuild both from x, x_prev.
        if !self.a.fresh {
            let inv_dt = R::one() / dt;
            let (x, xp) = (&state.x, &state.x_prev);
            parallel::for_each(out, |i, o| *o = (x[i] - xp[i]) * inv_dt);
            scratch(&mut self.a.values, state.len());
            sys.acceleration(state.t, &state.x, out, &mut self.a.values);
            // `state.v` is left stale; the acceleration stays not fresh so that the next
            // step rebuilds both.
            let (a, h) = (&self.a.values, dt * R::lit(0.5));
            parallel::for_each(out, |i, o| *o += a[i] * h);
            return;
        }
        let (a, x, xp, h, inv_dt) = (
            &self.a.values,
            &state.x,
            &state.x_prev,
            dt * R::lit(0.5),
            R::one() / dt,
        );
        parallel::for_each(out, |i, o| *o = (x[i] - xp[i]) * inv_dt + a[i] * h);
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
        self.ensure_acceleration(sys, state, dt);
        // The whole-step velocity is (p_now − p_old)/dt + a·dt/2 (see `velocity`).
        state.x[i] = x;
        state.x_prev[i] = x - v * dt + self.a.values[i] * (dt * dt * R::lit(0.5));
        state.v[i] = v;
    }

    fn invalidate(&mut self) {
        self.a.fresh = false;
    }

    fn add_velocity(&mut self, state: &mut State<R>, i: usize, dv: Vec3<R>, dt: R) {
        state.x_prev[i] -= dv * dt;
        self.invalidate();
    }

    fn teleport(&mut self, state: &mut State<R>, i: usize, d: Vec3<R>) {
        state.x[i] += d;
        state.x_prev[i] += d;
        self.invalidate();
    }

    fn change_dt(
        &mut self,
        sys: &mut System<R>,
        state: &mut State<R>,
        old: R,
        new: R,
    ) -> Result<()> {
        self.ensure_acceleration(sys, state, old);
        let (inv_old, half_old, half_new2) =
            (R::one() / old, old * R::lit(0.5), new * new * R::lit(0.5));
        let (a, x) = (&self.a.values, &state.x);
        parallel::for_each(&mut state.x_prev, |i, xp| {
            let v = (x[i] - *xp) * inv_old + a[i] * half_old;
            *xp = x[i] - v * new + a[i] * half_new2;
        });
        self.a.fresh = false;
        Ok(())
    }
}
