//! Forward Euler and symplectic (semi-implicit) Euler (physics.md §2), one implementation:
//! they differ only in whether the position moves with the old velocity or the new one.
//!
//! - Forward (explicit) Euler: p += v·dt; v += a(p_old, v_old)·dt. Order 1. On an undamped
//!   oscillator each step multiplies the energy by 1 + ω²dt²: it always gains energy, which
//!   is why it is here — to show it.
//! - Symplectic Euler: v += a(p)·dt; p += v_new·dt. Order 1, symplectic: on an oscillator the
//!   energy error oscillates (amplitude about ω·dt/2 of the energy) and stays bounded for
//!   ω·dt < 2; beyond that it blows up.
//!
//! Both store whole-step velocities, so impulses, teleports and changes of dt are the
//! trait's defaults.

use super::{
    Finite, FusedStep, FusedUpdate, Integrator, IntegratorKind, System, axpy, kick, scratch,
};
use crate::real::{Real, Vec3};
use crate::state::State;

/// The Euler pair, parametrised by the order of the two updates: the position moves
/// before the velocity (forward Euler) when `SYMPLECTIC` is false, after it (symplectic
/// Euler) when true.
#[derive(Debug, Default)]
pub struct EulerMethod<R: Real, const SYMPLECTIC: bool> {
    a: Vec<Vec3<R>>,
}

/// Forward Euler.
pub type Euler<R> = EulerMethod<R, false>;

/// Symplectic Euler.
pub type SymplecticEuler<R> = EulerMethod<R, true>;

impl<R: Real, const SYMPLECTIC: bool> Integrator<R> for EulerMethod<R, SYMPLECTIC> {
    fn kind(&self) -> IntegratorKind {
        if SYMPLECTIC {
            IntegratorKind::SymplecticEuler
        } else {
            IntegratorKind::Euler
        }
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        let State { t, x, v, .. } = state;
        let update = if SYMPLECTIC {
            FusedUpdate::SymplecticEuler { dt, damping }
        } else {
            FusedUpdate::Euler { dt, damping }
        };
        if let FusedStep::Done(finite) = sys.fused_step(*t, x, v, &mut self.a, update) {
            return finite;
        }
        scratch(&mut self.a, state.len());
        sys.acceleration(state.t, &state.x, &state.v, &mut self.a);
        if !SYMPLECTIC {
            axpy(&mut state.x, &state.v, dt);
        }
        kick(&mut state.v, &self.a, dt, damping);
        if SYMPLECTIC {
            axpy(&mut state.x, &state.v, dt);
        }
        Finite::Unchecked
    }
}
