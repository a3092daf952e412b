//! Symplectic (semi-implicit) Euler (physics.md §2): v += a(p)·dt; p += v_new·dt.
//! Order 1, symplectic: on an oscillator the energy error oscillates (amplitude about
//! ω·dt/2 of the energy) and stays bounded for ω·dt < 2; beyond that it blows up.

use super::{Finite, FusedUpdate, Integrator, IntegratorKind, System, axpy, scratch};
use crate::error::Result;
use crate::parallel;
use crate::real::{Real, Vec3};
use crate::state::{State, VelocityLayout};

/// Symplectic Euler.
#[derive(Debug, Default)]
pub struct SymplecticEuler<R: Real> {
    a: Vec<Vec3<R>>,
}

impl<R: Real> Integrator<R> for SymplecticEuler<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::SymplecticEuler
    }

    fn start(&mut self, _sys: &mut System<R>, state: &mut State<R>, _dt: R) {
        state.layout = VelocityLayout::WholeStep;
        state.x_prev.clear();
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        let State { t, x, v, .. } = state;
        let update = FusedUpdate::SymplecticEuler { dt, damping };
        let fused = sys.fused_step(*t, x, v, &mut self.a, update);
        if let Some(bad) = fused {
            return Finite::Checked(bad);
        }
        scratch(&mut self.a, state.len());
        sys.acceleration(state.t, &state.x, &state.v, &mut self.a);
        let a = &self.a;
        parallel::for_each(&mut state.v, |i, vi| *vi = *vi * damping + a[i] * dt);
        axpy(&mut state.x, &state.v, dt);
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
