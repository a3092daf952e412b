//! Conjugate gradients of Newton's method (physics.md §8.3) on (K + μ·M)·Δx = f restricted
//! to the displacements the contacts allow: with P the per-particle projector of
//! statics/contact.rs (zero for pinned particles), CG on P·A·P in the range of P, with the
//! 3×3 block-Jacobi preconditioner P·D⁻¹·P, D each particle's diagonal block μ·m·I + Σ K.

use glam::{DMat3, DVec3};

use crate::integrators::{PcgWork, SolverReport, gather};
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
        let Filtered {
            filter,
            pinv,
            dx,
            r,
            z,
            p,
            q,
            t,
        } = self;
        let filter = &*filter;
        parallel::for_each(r, |i, ri| *ri = filter[i] * b[i]);
        let mut op = Projected {
            model,
            work,
            filter,
            pinv,
            t,
        };
        let v = crate::integrators::cg::Vectors { x: dx, r, z, p, q };
        let out = crate::integrators::cg::solve(&mut op, v, eta, cap);
        SolverReport {
            iterations: out.iterations,
            residual: out.residual,
            converged: out.curved && out.residual <= eta,
        }
    }
}

/// P·(μ·M + Σ K)·P in the range of P, with the preconditioner P·D⁻¹·P.
struct Projected<'a, R: Real> {
    model: &'a Model<R>,
    work: &'a PcgWork,
    filter: &'a [DMat3],
    pinv: &'a [DMat3],
    t: &'a mut [DVec3],
}

impl<R: Real> crate::integrators::cg::Operator for Projected<'_, R> {
    /// `q = P·(μ·M + Σ K)·p`.
    fn product(&mut self, p: &[DVec3], q: &mut [DVec3]) {
        let model = self.model;
        let sp = &model.springs;
        let s = &self.work.s;
        parallel::for_each(self.t, |k, tk| {
            *tk = s[k] * (p[sp.a[k] as usize] - p[sp.b[k] as usize]);
        });
        gather(model, self.t, q);
        let (m, mu, filter) = (&model.mass, self.work.mass_scale, self.filter);
        parallel::for_each(q, |i, qi| {
            *qi = filter[i] * (*qi + p[i] * (m[i].as_f64() * mu));
        });
    }

    /// `z = P·D⁻¹·P·r`.
    fn precondition(&self, r: &[DVec3], z: &mut [DVec3]) {
        let pinv = self.pinv;
        parallel::for_each(z, |i, zi| *zi = pinv[i] * r[i]);
    }
}
