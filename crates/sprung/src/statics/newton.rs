//! Newton's method on the total potential energy U (physics.md §8.3).
//!
//! Each iteration solves (K + μ·M)·Δx = f for the free particles, f the net force at rest
//! (−∇U) and K the springs' stiffness blocks of implicit Euler, by the same preconditioned
//! conjugate gradients. After a full step (near the rest state) K is the true Hessian, with
//! the negative transverse terms of compressed springs; if the conjugate gradients meet
//! negative curvature there (or do not converge), the iteration is solved again with those
//! terms clamped at 0 (K positive semi-definite), as after a shortened step always. The
//! preconditioner is the clamped diagonal. The shift μ·M (Levenberg–Marquardt in the mass
//! metric) makes the matrix definite where K is only semi-definite (a flat cloth has no
//! stiffness across its plane) and keeps the first steps short when the start is far from
//! rest; it is divided by 8 after a full step and multiplied by 4 after a shortened one, so
//! near the rest state the iteration is Newton's. A backtracking line search (Armijo:
//! U(x + αΔx) ≤ U(x) − 10⁻⁴·α·f·Δx, α halved up to 40 times) makes every step go downhill;
//! where U no longer resolves the decrease (its change below 10⁻¹² of its size) a step is
//! taken if it lowers the residual. If the direction is not one of descent (f·Δx ≤ 0, the
//! inner solve cut short) it falls back to preconditioned steepest descent.

use glam::{DMat3, DVec3};

use super::{Outcome, residual};
use crate::error::Result;
use crate::integrators::{PcgWork, SolverSettings, spring_stiffness};
use crate::real::{Real, Vec3, Vector3, to_f64, vec3_from};
use crate::world::World;

/// The inner solve: relative residual and iteration cap.
const INNER: SolverSettings = SolverSettings {
    tolerance: 1e-6,
    max_iterations: 2000,
};

/// Minimises the potential energy of `world` until the residual is at most `tol` (N) or
/// `cap` iterations have run.
pub(super) fn minimise<R: Real>(world: &mut World<R>, tol: f64, cap: u64) -> Result<Outcome> {
    let n = world.model().particle_count();
    let ns = world.model().springs.len();
    let mut x = world.positions().to_vec();
    let mut scratch = Vec::new();
    let mut f = vec![DVec3::ZERO; n];
    world.rest_forces(&x, &mut scratch, &mut f);
    let mut res = residual(world, &x, &f);
    let mut u = world.static_potential(&x);
    let mut work = PcgWork::default();
    work.resize(n, ns);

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
    while res.0 > tol && iterations < cap {
        iterations += 1;
        if iterations > 1 {
            fill_blocks(world, &x, &mut work, true);
        }
        work.mass_scale = mu;
        // The preconditioner is always the clamped (definite) diagonal.
        precondition(world, &mut work, mu);
        for (bi, fi) in work.b.iter_mut().zip(&f) {
            *bi = *fi;
        }
        let mut solved = false;
        if full {
            fill_blocks(world, &x, &mut work, false);
            let r = work.solve(world.model(), INNER);
            linear += u64::from(r.iterations);
            solved = r.converged;
            if !solved {
                // Negative curvature met (or the cap): the clamped Hessian instead.
                fill_blocks(world, &x, &mut work, true);
            }
        }
        if !solved {
            linear += u64::from(work.solve(world.model(), INNER).iterations);
        }
        let mut d = work.dv.clone();
        let mut slope: f64 = d.iter().zip(&f).map(|(a, b)| a.dot(*b)).sum();
        if !(slope.is_finite() && slope > 0.0) {
            // Not a descent direction: preconditioned steepest descent instead.
            for i in 0..n {
                d[i] = work.pinv[i] * f[i];
            }
            slope = d.iter().zip(&f).map(|(a, b)| a.dot(*b)).sum();
        }
        let mut alpha = 1.0;
        let mut accepted = false;
        for _ in 0..40 {
            for i in 0..n {
                let p = DVec3::from(to_f64::<R>(x[i])) + d[i] * alpha;
                trial[i] = vec3_from::<R>(p.to_array());
            }
            let u_trial = world.static_potential(&trial);
            if u_trial <= u - 1e-4 * alpha * slope {
                accepted = true;
            } else if (u_trial - u).abs() <= 1e-12 * u.abs().max(f64::MIN_POSITIVE) {
                world.rest_forces(&trial, &mut scratch, &mut f_trial);
                accepted = residual(world, &trial, &f_trial).0 < res.0;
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
        res = residual(world, &x, &f);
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

/// `work.pinv` = the inverse of each free particle's diagonal block μ·m·I + Σ K (zero for
/// pinned particles); `work.b` of pinned particles zero.
fn precondition<R: Real>(world: &World<R>, work: &mut PcgWork, mu: f64) {
    let model = world.model();
    let inc = model.incidence();
    for i in 0..model.particle_count() {
        if model.inv_mass[i] == R::zero() {
            work.pinv[i] = DMat3::ZERO;
            continue;
        }
        let mut diag = DMat3::IDENTITY * (mu * model.mass[i].as_f64());
        for &e in &inc.entries[inc.offsets[i] as usize..inc.offsets[i + 1] as usize] {
            diag += work.s[(e >> 1) as usize];
        }
        work.pinv[i] = diag.inverse();
    }
}
