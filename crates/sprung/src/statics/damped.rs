//! Dynamic relaxation (physics.md §8.2): the world's explicit step (symplectic Euler, with
//! attachments and contacts) under velocity damping kept critical for the slowest mode.
//!
//! The step is dt = 1/ω̂, ω̂² the Gershgorin bound on the largest eigenvalue of M⁻¹K of
//! the springs at rest (max over free i of Σ_s k_s/m_i + Σ_s k_s/√(m_i m_j), j free), so
//! every spring mode has ω·dt ≤ 1. (Damping shrinks symplectic Euler's stable range: with
//! v ← c·v + a·dt a mode is stable for (ω·dt)² < 2·(1 + c), so ω·dt < √2 whatever c; the
//! explicit runs' 1.5 would not do.) After each step the slowest mode's ω is estimated from
//! the change of the net force over the change of position (Underwood's Rayleigh quotient):
//! ω² = −Δx·Δf / Δx·MΔx, and the next step damps velocities by e^{−2ω·dt}, critical damping
//! of that mode. It stops when the residual is at most the tolerance and so is the force
//! scale of the motion left, max m_i·|v_i|·ω (a mode moving at v carries a force m·ω·v).

use glam::DVec3;

use super::{Outcome, residual};
use crate::damping::VelocityDamping;
use crate::error::Result;
use crate::integrators::IntegratorKind;
use crate::real::{Real, Vec3, Vector3, to_f64};
use crate::world::World;

/// The Gershgorin bound ω̂ (rad/s) on the springs' fastest mode over the free particles;
/// 0 without springs between free particles and anything.
fn fastest_mode<R: Real>(world: &World<R>) -> f64 {
    let model = world.model();
    let sp = &model.springs;
    let n = model.particle_count();
    let mut row = vec![0.0f64; n];
    let free = |i: usize| model.inv_mass[i] != R::zero();
    for s in 0..sp.len() {
        let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
        let k = sp.stiffness[s].as_f64();
        let (ma, mb) = (model.mass[a].as_f64(), model.mass[b].as_f64());
        let off = k / (ma * mb).sqrt();
        if free(a) {
            row[a] += k / ma + if free(b) { off } else { 0.0 };
        }
        if free(b) {
            row[b] += k / mb + if free(a) { off } else { 0.0 };
        }
    }
    row.iter().copied().fold(0.0, f64::max).sqrt()
}

/// Relaxes `world` until the residual is at most `tol` (N) or `cap` steps have run.
pub(super) fn relax<R: Real>(world: &mut World<R>, tol: f64, cap: u64) -> Result<Outcome> {
    let n = world.model().particle_count();
    let omega_max = fastest_mode(world);
    let dt = if omega_max > 0.0 {
        1.0 / omega_max
    } else {
        world.dt()
    };
    world.set_energy_tracking(false);
    world.set_integrator(IntegratorKind::SymplecticEuler);
    world.set_dt(dt)?;
    world.set_velocities(&vec![Vec3::<R>::ZERO; n])?;
    let mass: Vec<f64> = world.model().mass.iter().map(|m| m.as_f64()).collect();
    let free: Vec<bool> = world
        .model()
        .inv_mass
        .iter()
        .map(|w| *w != R::zero())
        .collect();

    let mut scratch = Vec::new();
    let mut x_prev = world.positions().to_vec();
    let mut f_prev = vec![DVec3::ZERO; n];
    world.rest_forces(&x_prev, &mut scratch, &mut f_prev);
    let mut res = residual(world, &x_prev, &f_prev, true);
    let mut f = vec![DVec3::ZERO; n];
    let mut omega = 0.0f64;
    let mut steps = 0;
    let mut v = vec![Vec3::<R>::ZERO; n];
    // At rest from the start (zero velocities), or once residual and motion are both small.
    let mut at_rest = res.0 <= tol;
    while !at_rest && steps < cap {
        // Critical damping of the slowest mode estimated so far: v ← v·e^{−2ω·dt}.
        // (The linear model's factor 1 − dt·drag is exactly that factor.)
        let drag = -(-2.0 * omega * dt).exp_m1() / dt;
        world.set_damping(VelocityDamping::Linear(drag))?;
        world.step()?;
        steps += 1;
        let x = world.positions().to_vec();
        world.rest_forces(&x, &mut scratch, &mut f);
        let (mut num, mut den) = (0.0, 0.0);
        for i in (0..n).filter(|&i| free[i]) {
            let dx = DVec3::from(to_f64::<R>(x[i])) - DVec3::from(to_f64::<R>(x_prev[i]));
            num -= dx.dot(f[i] - f_prev[i]);
            den += mass[i] * dx.length_squared();
        }
        if den > 0.0 && num > 0.0 {
            omega = (num / den).sqrt().min(omega_max.max(f64::MIN_POSITIVE));
        }
        res = residual(world, &x, &f, true);
        if res.0 <= tol {
            // At rest, not passing through the equilibrium: the motion left is small too.
            world.velocities_into(&mut v);
            let scale = if omega > 0.0 { omega } else { 1.0 / dt };
            let motion = (0..n)
                .filter(|&i| free[i])
                .map(|i| mass[i] * DVec3::from(to_f64::<R>(v[i])).length() * scale)
                .fold(0.0, f64::max);
            at_rest = motion <= tol;
        }
        x_prev = x;
        std::mem::swap(&mut f, &mut f_prev);
    }
    Ok(Outcome {
        x: x_prev
            .iter()
            .map(|p| DVec3::from(to_f64::<R>(*p)))
            .collect(),
        converged: at_rest,
        iterations: steps,
        linear_iterations: 0,
        residual: res,
        dt: Some(dt),
    })
}
