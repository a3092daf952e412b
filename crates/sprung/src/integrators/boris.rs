//! Boris (physics.md §4, Lorentz force): the standard charged-particle pusher, in a
//! drift–kick–drift form that keeps whole-step velocities.
//!
//! One step from (x_n, v_n):
//!   x_{n+1/2} = x_n + v_n·dt/2;
//!   a = the non-magnetic acceleration at x_{n+1/2} (electric field, gravity, springs, ...),
//!   B = the magnetic field there (the force set's magnetic fields);
//!   v⁻ = c·v_n + a·dt/2 (c: velocity damping);
//!   rotation with t = (q/m)·B·dt/2, s = 2t/(1 + |t|²): v' = v⁻ + v⁻×t, v⁺ = v⁻ + v'×s;
//!   v_{n+1} = v⁺ + a·dt/2;  x_{n+1} = x_{n+1/2} + v_{n+1}·dt/2.
//! The rotation keeps |v| exactly (up to rounding) and turns it by 2·atan(|t|), so in a
//! uniform B the kinetic energy is constant and the orbit is a circle of radius exactly
//! m·v/(|q|·B) about the exact centre. With B = 0 this is the drift–kick–drift leapfrog
//! (order 2, symplectic, time-reversible). One force evaluation per step.
//!
//! Velocity-dependent forces (drag, spring damping) see a predicted mid-step velocity,
//! v_n + (v_n − v_{n−1})/2, from the last step's change (none after a start, an impulse or
//! a teleport), which keeps them second order.

use super::kept::Kept;
use super::{Finite, Integrator, IntegratorKind, System, axpy, scratch};
use crate::error::Result;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};
use crate::snapshot::{SnapshotReader, SnapshotWriter};
use crate::state::State;

/// The Boris pusher (drift–kick–drift).
#[derive(Debug, Default)]
pub struct Boris<R: Real> {
    /// Non-magnetic acceleration at the mid-step positions.
    a: Vec<Vec3<R>>,
    /// Magnetic field at the mid-step positions, tesla.
    b: Vec<Vec3<R>>,
    /// Predicted mid-step velocities.
    v_mid: Vec<Vec3<R>>,
    /// Velocity change of the last step, v_{n} − v_{n−1}, valid when fresh.
    dv: Kept<R>,
}

/// The Boris rotation of `v` by t = `qm_half_dt`·B.
#[inline]
fn rotate<R: Real>(v: Vec3<R>, t: Vec3<R>) -> Vec3<R> {
    let s = t * (R::lit(2.0) / (R::one() + t.length_squared()));
    let v_prime = v + v.cross(t);
    v + v_prime.cross(s)
}

impl<R: Real> Integrator<R> for Boris<R> {
    fn kind(&self) -> IntegratorKind {
        IntegratorKind::Boris
    }

    fn save_state(&self, w: &mut SnapshotWriter) {
        self.dv.save(w);
    }

    fn load_state(&mut self, r: &mut SnapshotReader, particles: usize) -> Result<()> {
        self.dv.load(r, "boris velocity change", particles)
    }

    fn step(&mut self, sys: &mut System<R>, state: &mut State<R>, dt: R, damping: R) -> Finite {
        let n = state.len();
        let h = dt * R::lit(0.5);
        scratch(&mut self.a, n);
        scratch(&mut self.b, n);
        scratch(&mut self.v_mid, n);
        if self.dv.fresh {
            let (dv, v) = (&self.dv.values, &state.v);
            parallel::for_each(&mut self.v_mid, |i, vm| *vm = v[i] + dv[i] * R::lit(0.5));
        } else {
            self.v_mid.copy_from_slice(&state.v);
        }
        axpy(&mut state.x, &state.v, h);
        let t_mid = state.t + h.as_f64();
        sys.acceleration_without_magnetic(t_mid, &state.x, &self.v_mid, &mut self.a);
        let magnetic = sys.magnetic_field(t_mid, &state.x, &self.v_mid, &mut self.b);
        let (a, b, model) = (&self.a, &self.b, sys.model);
        scratch(&mut self.dv.values, n);
        parallel::for_each2(&mut state.v, &mut self.dv.values, |i, v, dv| {
            let old = *v;
            let mut w = *v * damping + a[i] * h;
            let qm = model.charge[i] * model.inv_mass[i];
            if magnetic && qm != R::zero() {
                w = rotate::<R>(w, b[i] * (qm * h));
            }
            *v = w + a[i] * h;
            *dv = *v - old;
        });
        axpy(&mut state.x, &state.v, h);
        self.dv.fresh = true;
        Finite::Unchecked
    }

    fn set_particle(
        &mut self,
        _sys: &mut System<R>,
        state: &mut State<R>,
        i: usize,
        x: Vec3<R>,
        v: Vec3<R>,
        _dt: R,
    ) {
        state.x[i] = x;
        state.v[i] = v;
        // The last velocity change predicts the mid-step velocity; a stage's change is not
        // one to extrapolate.
        if let Some(dv) = self.dv.values.get_mut(i) {
            *dv = Vec3::<R>::ZERO;
        }
    }

    fn invalidate(&mut self) {
        self.dv.fresh = false;
    }

    fn change_dt(
        &mut self,
        _sys: &mut System<R>,
        _state: &mut State<R>,
        old: R,
        new: R,
    ) -> Result<()> {
        // The last change was over `old`; over `new` it scales (keeps the prediction first order).
        let k = new / old;
        parallel::for_each(&mut self.dv.values, |_, dv| *dv *= k);
        Ok(())
    }
}
