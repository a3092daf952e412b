//! Newton's method on the total potential energy U (physics.md §8.3).
//!
//! Each iteration solves (K + μ·M)·Δx = f for the free particles, f the net force at rest
//! (−∇U) and K the springs' stiffness blocks of implicit Euler, by the same preconditioned
//! conjugate gradients. After a full step (near the rest state) K is the true Hessian, with
//! the negative transverse terms of compressed springs; if the conjugate gradients meet
//! negative curvature there (or do not converge), the iteration is solved again with those
//! terms clamped at 0 (K positive semi-definite), as after a shortened step always. The
//! conjugate gradients (statics/pcg.rs) are block-Jacobi preconditioned by the clamped
//! diagonal blocks and stop at the Eisenstat–Walker forcing term η_k (inexact Newton); with
//! colliders they run in the displacements the active contacts allow (statics/contact.rs)
//! and every trial point is projected out of the colliders. The shift μ·M (Levenberg–Marquardt in the mass
//! metric) makes the matrix definite where K is only semi-definite (a flat cloth has no
//! stiffness across its plane) and keeps the first steps short when the start is far from
//! rest; it is divided by 8 after a full step and multiplied by 4 after a shortened one, so
//! near the rest state the iteration is Newton's. A backtracking line search (Armijo:
//! U(x + αΔx) ≤ U(x) − 10⁻⁴·α·f·Δx, α halved up to 40 times) makes every step go downhill;
//! where U no longer resolves the decrease (its change below 10⁻¹² of its size) a step is
//! taken if it lowers the residual. If the direction is not one of descent (f·Δx ≤ 0, the
//! inner solve cut short) it falls back to preconditioned steepest descent.

use glam::{DMat3, DVec3};

use super::contact::Contacts;
use super::pcg::Filtered;
use super::{Outcome, residual};
use crate::error::Result;
use crate::integrators::{PcgWork, spring_stiffness};
use crate::real::{Real, Vec3, Vector3, to_f64, vec3_from};
use crate::world::World;

/// The inner solve's iteration cap.
const INNER_CAP: u32 = 2000;

/// Eisenstat–Walker forcing terms (their choice 2): η_k = γ·(‖f_k‖/‖f_{k−1}‖)^α, kept at
/// least γ·η_{k−1}^α while that is above 0.1, at most `ETA_MAX`, and at least what the
/// tolerance needs (no solve tighter than the residual asked for).
const ETA_MAX: f64 = 0.1;
const ETA_GAMMA: f64 = 0.9;
const ETA_ALPHA: f64 = 2.0;
/// The forcing term of the true Hessian's solve stops short of this (a tighter solve near
/// the rest state, where Newton's quadratic convergence pays for it).
const ETA_MIN: f64 = 1e-10;

/// Minimises the potential energy of `world` until the residual is at most `tol` (N) or
/// `cap` iterations have run.
pub(super) fn minimise<R: Real>(world: &mut World<R>, tol: f64, cap: u64) -> Result<Outcome> {
    let n = world.model().particle_count();
    let ns = world.model().springs.len();
    let contacts = Contacts::of(world);
    let radius: Vec<f64> = world.model().radius.iter().map(|r| r.as_f64()).collect();
    let mut x = world.positions().to_vec();
    if !contacts.is_empty() {
        // Start outside every collider.
        for i in (0..n).filter(|&i| world.model().inv_mass[i] != R::zero()) {
            let p = contacts.project(DVec3::from(to_f64::<R>(x[i])), radius[i]);
            x[i] = vec3_from::<R>(p.to_array());
        }
    }
    let mut scratch = Vec::new();
    let mut f = vec![DVec3::ZERO; n];
    world.rest_forces(&x, &mut scratch, &mut f);
    let mut res = residual(world, &x, &f, false);
    let mut u = world.static_potential(&x);
    let mut work = PcgWork::default();
    work.resize(n, ns);
    let mut cg = Filtered::new(n, ns);

    // The shift starts at a thousandth of the stiffest particle's K/m.
    fill_blocks(world, &x, &mut work, true);
    // (1/s² when no spring holds a free particle.)
    let stiff = stiffest(world, &work);
    let mut mu = if stiff > 0.0 { 1e-3 * stiff } else { 1.0 };
    let mu_floor = mu * 1e-12;
    let (mut iterations, mut linear) = (0, 0);
    let mut trial = x.clone();
    let mut f_trial = vec![DVec3::ZERO; n];
    // Whether the last step was a full one: near the rest state the true Hessian is tried.
    let mut full = false;
    let (mut eta, mut f_norm_prev) = (ETA_MAX, f64::NAN);
    while res.0 > tol && iterations < cap {
        iterations += 1;
        if iterations > 1 {
            fill_blocks(world, &x, &mut work, true);
        }
        work.mass_scale = mu;
        contacts.filters(world, &x, &f, &mut cg.filter);
        // The preconditioner is always the clamped (definite) block diagonal.
        cg.precondition(world.model(), &work, mu);
        let f_norm = (0..n)
            .map(|i| (cg.filter[i] * f[i]).length_squared())
            .sum::<f64>()
            .sqrt();
        eta = forcing(eta, f_norm, f_norm_prev, tol);
        f_norm_prev = f_norm;
        let mut solved = false;
        if full {
            fill_blocks(world, &x, &mut work, false);
            let r = cg.solve(world.model(), &work, &f, eta, INNER_CAP);
            linear += u64::from(r.iterations);
            solved = r.converged;
            if !solved {
                // Negative curvature met (or the cap): the clamped Hessian instead.
                fill_blocks(world, &x, &mut work, true);
            }
        }
        if !solved {
            linear += u64::from(
                cg.solve(world.model(), &work, &f, eta, INNER_CAP)
                    .iterations,
            );
        }
        let mut d = cg.dx.clone();
        let slope: f64 = d.iter().zip(&f).map(|(a, b)| a.dot(*b)).sum();
        if !(slope.is_finite() && slope > 0.0) {
            // Not a descent direction: preconditioned steepest descent instead.
            for (i, di) in d.iter_mut().enumerate() {
                *di = cg.apply_preconditioner(i, f[i]);
            }
        }
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            let mut moved = 0.0;
            for i in 0..n {
                let p0 = DVec3::from(to_f64::<R>(x[i]));
                let mut p = p0 + d[i] * alpha;
                if !contacts.is_empty() && d[i] != DVec3::ZERO {
                    p = contacts.project(p, radius[i]);
                }
                trial[i] = vec3_from::<R>(p.to_array());
                moved += f[i].dot(DVec3::from(to_f64::<R>(trial[i])) - p0);
            }
            let u_trial = world.static_potential(&trial);
            // Armijo along the projected path: U falls by at least 10⁻⁴ of f·Δx.
            if moved > 0.0 && u_trial <= u - 1e-4 * moved {
                accepted = true;
            } else if (u_trial - u).abs() <= 1e-12 * u.abs().max(f64::MIN_POSITIVE) {
                world.rest_forces(&trial, &mut scratch, &mut f_trial);
                accepted = residual(world, &trial, &f_trial, false).0 < res.0;
            }
            if accepted {
                u = u_trial;
                break;
            }
            alpha *= 0.5;
        }
        full = accepted && alpha == 1.0;
        if !accepted {
            mu *= 16.0;
            continue;
        }
        mu = if alpha == 1.0 {
            (mu / 8.0).max(mu_floor)
        } else {
            mu * 4.0
        };
        std::mem::swap(&mut x, &mut trial);
        world.rest_forces(&x, &mut scratch, &mut f);
        res = residual(world, &x, &f, false);
    }
    Ok(Outcome {
        x: x.iter().map(|p| DVec3::from(to_f64::<R>(*p))).collect(),
        converged: res.0 <= tol,
        iterations,
        linear_iterations: linear,
        residual: res,
        dt: None,
    })
}

/// The forcing term η_k of this iteration from the last one's `eta`, the norm of the force
/// Newton zeroes now (`f_norm`) and before (`f_prev`, NaN at the first iteration), and the
/// tolerance `tol` on the largest force (module docs).
fn forcing(eta: f64, f_norm: f64, f_prev: f64, tol: f64) -> f64 {
    let mut next = if f_prev.is_nan() || f_prev == 0.0 {
        ETA_MAX
    } else {
        ETA_GAMMA * (f_norm / f_prev).powf(ETA_ALPHA)
    };
    let kept = ETA_GAMMA * eta.powf(ETA_ALPHA);
    if kept > 0.1 {
        next = next.max(kept);
    }
    // A linear residual of at most tol/2 in the 2-norm leaves every force below tol/2.
    let needed = if f_norm > 0.0 {
        0.5 * tol / f_norm
    } else {
        1.0
    };
    next.min(ETA_MAX).max(needed.min(ETA_MAX)).max(ETA_MIN)
}

/// Each spring's stiffness block K at `x` into `work.s`, clamped (positive semi-definite)
/// or not (the true Hessian's).
fn fill_blocks<R: Real>(world: &World<R>, x: &[Vec3<R>], work: &mut PcgWork, clamp: bool) {
    let model = world.model();
    for (s, ks) in work.s.iter_mut().enumerate() {
        *ks = spring_stiffness(model, x, s, clamp).map_or(DMat3::ZERO, |(k, _)| k);
    }
}

/// The largest (trace of a particle's diagonal block of K)/(3·m) over free particles, 1/s².
fn stiffest<R: Real>(world: &World<R>, work: &PcgWork) -> f64 {
    let model = world.model();
    let inc = model.incidence();
    (0..model.particle_count())
        .filter(|&i| model.inv_mass[i] != R::zero())
        .map(|i| {
            let mut diag = DMat3::ZERO;
            for &e in &inc.entries[inc.offsets[i] as usize..inc.offsets[i + 1] as usize] {
                diag += work.s[(e >> 1) as usize];
            }
            (diag.x_axis.x + diag.y_axis.y + diag.z_axis.z) / (3.0 * model.mass[i].as_f64())
        })
        .fold(0.0, f64::max)
}
