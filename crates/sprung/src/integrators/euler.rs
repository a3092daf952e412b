//! Forward (explicit) Euler (physics.md §2): p += v·dt; v += a(p_old, v_old)·dt.
//! Order 1. On an undamped oscillator each step multiplies the energy by 1 + ω²dt²: it
//! always gains energy, which is why it is here — to show it.

use super::{Finite, FusedUpdate, Integrator, IntegratorKind, System, axpy, scratch};
use crate::error::Result;
use crate::parallel;
use crate::real::{Real, Vec3};
use crate::state::{State, VelocityLayout};

/// Forward Euler.
#[derive(Debug, Default)]
pub struct Euler<R: Real> {
    a: Vec<Vec3<R>>,
}

impl<R: Real> Integrator<R> for Euler<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::Euler
    }

    fn start(&mut self, _sys: &mut System<R>, state: &mut State<R>, _dt: R) {
        state.layout = VelocityLayout::WholeStep;
        state.x_prev.clear();
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        let State { t, x, v, .. } = state;
        let update = FusedUpdate::Euler { dt, damping };
        let fused = sys.fused_step(*t, x, v, &mut self.a, update);
        if let Some(bad) = fused {
            return Finite::Checked(bad);
        }
        scratch(&mut self.a, state.len());
        sys.acceleration(state.t, &state.x, &state.v, &mut self.a);
        axpy(&mut state.x, &state.v, dt);
        let a = &self.a;
        parallel::for_each(&mut state.v, |i, vi| *vi = *vi * damping + a[i] * dt);
        Finite::Unchecked
    }

    fn velocity(&mut self, _sys: &mut System<R>, state: &State<R>, _dt: R, out: &mut [Vec3<R>]) {
        out.copy_from_slice(&state.v);
    }

    fn add_velocity(&mut self, state: &mut State<R>, i: usize, dv: Vec3<R>, _dt: R) {
        state.v[i] += dv;
    }

    fn teleport(&mut self, state: &mut State<R>, i: usize, d: Vec3<R>) {
        state.x[i] += d;
    }

    fn change_dt(
        &mut self,
        _sys: &mut System<R>,
        _state: &mut State<R>,
        _old: R,
        _new: R,
    ) -> Result<()> {
        Ok(())
    }
}
