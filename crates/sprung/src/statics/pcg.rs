//! Conjugate gradients of Newton's method (physics.md §8.3) on (K + μ·M)·Δx = f restricted
//! to the displacements the contacts allow: with P the per-particle projector of
//! statics/contact.rs (zero for pinned particles), CG on P·A·P in the range of P, with the
//! 3×3 block-Jacobi preconditioner P·D⁻¹·P, D each particle's diagonal block μ·m·I + Σ K.

use glam::{DMat3, DVec3};

use crate::integrators::{PcgWork, SolverReport, dot, gather};
use crate::model::Model;
use crate::parallel;
use crate::real::Real;

/// Scratch of [`Filtered::solve`], reused across Newton iterations.
#[derive(Debug, Default)]
pub(super) struct Filtered {
    /// Per particle: the projector P_i.
    pub(super) filter: Vec<DMat3>,
    /// Per particle: P_i·D_i⁻¹·P_i.
    pinv: Vec<DMat3>,
    /// The solution Δx.
    pub(super) dx: Vec<DVec3>,
    r: Vec<DVec3>,
    z: Vec<DVec3>,
    p: Vec<DVec3>,
    q: Vec<DVec3>,
    t: Vec<DVec3>,
}

impl Filtered {
    /// Sized for `n` particles and `ns` springs; every projector I.
    pub(super) fn new(n: usize, ns: usize) -> Self {
        Self {
            filter: vec![DMat3::IDENTITY; n],
            pinv: vec![DMat3::ZERO; n],
            dx: vec![DVec3::ZERO; n],
            r: vec![DVec3::ZERO; n],
            z: vec![DVec3::ZERO; n],
            p: vec![DVec3::ZERO; n],
            q: vec![DVec3::ZERO; n],
            t: vec![DVec3::ZERO; ns],
        }
    }

    /// The block-Jacobi preconditioner from the blocks in `work.s` and the shift `mu`.
    pub(super) fn precondition<R: Real>(&mut self, model: &Model<R>, work: &PcgWork, mu: f64) {
        let inc = model.incidence();
        let (s, filter) = (&work.s, &self.filter);
        parallel::for_each(&mut self.pinv, |i, o| {
            if model.inv_mass[i] == R::zero() {
                *o = DMat3::ZERO;
                return;
            }
            let mut diag = DMat3::IDENTITY * (mu * model.mass[i].as_f64());
            for &e in &inc.entries[inc.offsets[i] as usize..inc.offsets[i + 1] as usize] {
                diag += s[(e >> 1) as usize];
            }
            *o = filter[i] * diag.inverse() * filter[i];
        });
    }

    /// The preconditioned direction P·D⁻¹·P·v of `v` (steepest descent in that metric).
    pub(super) fn apply_preconditioner(&self, i: usize, v: DVec3) -> DVec3 {
        self.pinv[i] * v
    }

    /// `q = P·(μ·M + Σ K)·p`.
    fn product<R: Real>(&mut self, model: &Model<R>, work: &PcgWork) {
        let sp = &model.springs;
        let (s, p) = (&work.s, &self.p);
        parallel::for_each(&mut self.t, |k, tk| {
            *tk = s[k] * (p[sp.a[k] as usize] - p[sp.b[k] as usize]);
        });
        gather(model, &self.t, &mut self.q);
        let (m, mu, filter) = (&model.mass, work.mass_scale, &self.filter);
        parallel::for_each(&mut self.q, |i, qi| {
            *qi = filter[i] * (*qi + p[i] * (m[i].as_f64() * mu));
        });
    }

    /// Solves P·A·P·Δx = P·b from Δx = 0 until ‖r‖ ≤ `eta`·‖P·b‖ or `cap` iterations, or
    /// until the curvature of a direction is not positive (then not converged).
    pub(super) fn solve<R: Real>(
        &mut self,
        model: &Model<R>,
        work: &PcgWork,
        b: &[DVec3],
        eta: f64,
        cap: u32,
    ) -> SolverReport {
        self.dx.fill(DVec3::ZERO);
        let filter = &self.filter;
        parallel::for_each(&mut self.r, |i, ri| *ri = filter[i] * b[i]);
        let b_norm = dot(&self.r, &self.r).sqrt();
        if b_norm == 0.0 {
            return SolverReport {
                iterations: 0,
                residual: 0.0,
                converged: true,
            };
        }
        self.apply();
        self.p.copy_from_slice(&self.z);
        let mut rz = dot(&self.r, &self.z);
        let (mut residual, mut iterations, mut curved) = (1.0, 0, true);
        while iterations < cap {
            self.product(model, work);
            let pq = dot(&self.p, &self.q);
            if pq.is_nan() || pq <= 0.0 {
                curved = false;
                break;
            }
            let alpha = rz / pq;
            let (p, q) = (&self.p, &self.q);
            parallel::for_each2(&mut self.dx, &mut self.r, |i, xi, ri| {
                *xi += p[i] * alpha;
                *ri -= q[i] * alpha;
            });
            iterations += 1;
            residual = dot(&self.r, &self.r).sqrt() / b_norm;
            if residual <= eta {
                break;
            }
            self.apply();
            let rz_new = dot(&self.r, &self.z);
            let beta = rz_new / rz;
            rz = rz_new;
            let z = &self.z;
            parallel::for_each(&mut self.p, |i, pi| *pi = z[i] + *pi * beta);
        }
        SolverReport {
            iterations,
            residual,
            converged: curved && residual <= eta,
        }
    }

    /// `z = P·D⁻¹·P·r`.
    fn apply(&mut self) {
        let (pinv, r) = (&self.pinv, &self.r);
        parallel::for_each(&mut self.z, |i, zi| *zi = pinv[i] * r[i]);
    }
}
