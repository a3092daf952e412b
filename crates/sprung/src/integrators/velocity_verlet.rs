//! Velocity Verlet (physics.md §2): p += v·dt + a·dt²/2; v += (a + a_new)·dt/2.
//! Order 2, symplectic; one force evaluation per step (a_new is kept for the next step).
//! A velocity-dependent force sees the predicted velocity v + a·dt at the new positions.

use super::{Finite, Integrator, IntegratorKind, System, scratch};
use crate::parallel;
use crate::real::{Real, Vec3};
use crate::state::State;

/// Velocity Verlet.
#[derive(Debug, Default)]
pub struct VelocityVerlet<R: Real> {
    a: Vec<Vec3<R>>,
    a_new: Vec<Vec3<R>>,
    v_pred: Vec<Vec3<R>>,
    fresh: bool,
}

impl<R: Real> Integrator<R> for VelocityVerlet<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::VelocityVerlet
    }

    fn save_state(&self, w: &mut crate::snapshot::SnapshotWriter) {
        crate::snapshot::save_cached::<R>(w, &self.a, self.fresh);
    }

    fn load_state(
        &mut self,
        r: &mut crate::snapshot::SnapshotReader,
        particles: usize,
    ) -> crate::error::Result<()> {
        (self.a, self.fresh) =
            crate::snapshot::load_cached::<R>(r, "velocity_verlet acceleration", particles)?;
        Ok(())
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        let n = state.len();
        if !self.fresh {
            scratch(&mut self.a, n);
            sys.acceleration(state.t, &state.x, &state.v, &mut self.a);
        }
        scratch(&mut self.a_new, n);
        scratch(&mut self.v_pred, n);
        let half_dt2 = dt * dt * R::lit(0.5);
        let a = &self.a;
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
        let (a, a_new, h) = (&self.a, &self.a_new, dt * R::lit(0.5));
        parallel::for_each(&mut state.v, |i, v| {
            *v = (*v + (a[i] + a_new[i]) * h) * damping
        });
        std::mem::swap(&mut self.a, &mut self.a_new);
        // With damping the stored a was computed for the undamped velocity; it is a
        // position-dependent quantity for conservative forces, so it stays usable.
        self.fresh = true;
        Finite::Unchecked
    }

    fn invalidate(&mut self) {
        self.fresh = false;
    }
}
