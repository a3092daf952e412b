//! Preconditioned conjugate gradients on a symmetric positive definite operator of
//! per-particle 3-vectors, written once for implicit Euler's step (physics.md §1.8) and the
//! Newton solve of the rest state (§8.3): each gives the product and the preconditioner.

use glam::DVec3;

use super::implicit_euler::dot;
use crate::parallel;

/// A symmetric operator A and a preconditioner P⁻¹ ≈ A⁻¹.
pub(crate) trait Operator {
    /// `q = A·p`.
    fn product(&mut self, p: &[DVec3], q: &mut [DVec3]);
    /// `z = P⁻¹·r`.
    fn precondition(&self, r: &[DVec3], z: &mut [DVec3]);
}

/// What a solve did.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Outcome {
    /// Iterations taken.
    pub(crate) iterations: u32,
    /// ‖r‖ / ‖b‖ at the end (0 when b = 0).
    pub(crate) residual: f64,
    /// False when it stopped on a direction of zero or negative curvature (or NaN).
    pub(crate) curved: bool,
}

/// The vectors of a solve: the solution and four of scratch, one entry per particle.
pub(crate) struct Vectors<'a> {
    /// The solution, from 0.
    pub(crate) x: &'a mut [DVec3],
    /// The right-hand side b on entry, the residual on return.
    pub(crate) r: &'a mut [DVec3],
    pub(crate) z: &'a mut [DVec3],
    pub(crate) p: &'a mut [DVec3],
    pub(crate) q: &'a mut [DVec3],
}

/// Solves A·x = b from x = 0 until ‖r‖ ≤ `eta`·‖b‖ or `cap` iterations, or until a
/// direction's curvature is not positive.
pub(crate) fn solve(a: &mut impl Operator, v: Vectors, eta: f64, cap: u32) -> Outcome {
    let Vectors { x, r, z, p, q } = v;
    x.fill(DVec3::ZERO);
    let b_norm = dot(r, r).sqrt();
    if b_norm == 0.0 {
        return Outcome {
            iterations: 0,
            residual: 0.0,
            curved: true,
        };
    }
    a.precondition(r, z);
    p.copy_from_slice(z);
    let mut rz = dot(r, z);
    let (mut residual, mut iterations, mut curved) = (1.0, 0, true);
    while iterations < cap {
        a.product(p, q);
        let pq = dot(p, q);
        // A zero (or, by rounding, negative) curvature: nothing more to gain.
        if pq.is_nan() || pq <= 0.0 {
            curved = false;
            break;
        }
        let alpha = rz / pq;
        let (pr, qr) = (&*p, &*q);
        parallel::for_each2(x, r, |i, xi, ri| {
            *xi += pr[i] * alpha;
            *ri -= qr[i] * alpha;
        });
        iterations += 1;
        residual = dot(r, r).sqrt() / b_norm;
        if residual <= eta {
            break;
        }
        a.precondition(r, z);
        let rz_new = dot(r, z);
        let beta = rz_new / rz;
        rz = rz_new;
        let zr = &*z;
        parallel::for_each(p, |i, pi| *pi = zr[i] + *pi * beta);
    }
    Outcome {
        iterations,
        residual,
        curved,
    }
}
