//! Velocity Verlet (physics.md §2): p += v·dt + a·dt²/2; v += (a + a_new)·dt/2.
//! Order 2, symplectic; one force evaluation per step (a_new is kept for the next step).
//! A velocity-dependent force sees the predicted velocity v + a·dt at the new positions.

use super::kept::Kept;
use super::{Finite, Integrator, IntegratorKind, System, scratch};
use crate::error::Result;
use crate::parallel;
use crate::real::{Real, Vec3};
use crate::snapshot::{SnapshotReader, SnapshotWriter};
use crate::state::State;

/// Velocity Verlet.
#[derive(Debug, Default)]
pub struct VelocityVerlet<R: Real> {
    /// a at the current positions, valid when fresh.
    a: Kept<R>,
    a_new: Vec<Vec3<R>>,
    v_pred: Vec<Vec3<R>>,
}

impl<R: Real> Integrator<R> for VelocityVerlet<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::VelocityVerlet
    }

    fn save_state(&self, w: &mut SnapshotWriter) {
        self.a.save(w);
    }

    fn load_state(&mut self, r: &mut SnapshotReader, particles: usize) -> Result<()> {
        self.a.load(r, "velocity_verlet acceleration", particles)
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        let n = state.len();
        self.a.ensure(sys, state);
        scratch(&mut self.a_new, n);
        scratch(&mut self.v_pred, n);
        let half_dt2 = dt * dt * R::lit(0.5);
        let a = &self.a.values;
        parallel::for_each3(
            &mut state.x,
            &mut state.v,
            &mut self.v_pred,
            |i, x, v, vp| {
                *x += *v * dt + a[i] * half_dt2;
                *vp = *v + a[i] * dt;
            },
        );
        sys.acceleration(
            state.t + dt.as_f64(),
            &state.x,
            &self.v_pred,
            &mut self.a_new,
        );
        let (a, a_new, h) = (&self.a.values, &self.a_new, dt * R::lit(0.5));
        parallel::for_each(&mut state.v, |i, v| {
            *v = (*v + (a[i] + a_new[i]) * h) * damping
        });
        std::mem::swap(&mut self.a.values, &mut self.a_new);
        // With damping the kept a was computed for the undamped velocity; it is a
        // position-dependent quantity for conservative forces, so it stays usable.
        self.a.fresh = true;
        Finite::Unchecked
    }

    fn invalidate(&mut self) {
        self.a.fresh = false;
    }
}
