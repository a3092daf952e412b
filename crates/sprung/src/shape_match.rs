//! Rigid clusters by shape matching (Müller, Heidelberger, Teschner and Gross 2005,
//! "Meshless deformations based on shape matching"): a group of particles that moves as one
//! rigid body (stiffness 1) or is pulled softly toward its shape (stiffness below 1), under
//! any integrator. It is a stage after integration (world/post.rs).
//!
//! For each cluster, with masses m_i, rest positions x_i⁰ (as added) and their centre of mass
//! c⁰, and the current centre of mass c:
//!
//! A_pq = Σ m_i (x_i − c)(x_i⁰ − c⁰)ᵀ, R = the rotation of the polar decomposition of A_pq,
//! g_i = R·(x_i⁰ − c⁰) + c, x_i += s·(g_i − x_i), v_i += s·(g_i − x_i)/dt.
//!
//! R is found by the iterative method of Müller, Bender, Chentanez and Macklin 2016 ("A
//! robust method to extract the rotational part of deformations"), warm-started from the
//! cluster's rotation of the step before: it stays a rotation (never a reflection), and is
//! defined for flat clusters and for inverted ones.
//!
//! The corrections carry no net force and no net torque: Σ m_i (g_i − x_i) = 0 because c is
//! the centre of mass, and Σ m_i (x_i − c) × R(x_i⁰ − c⁰) = 0 because R is the polar rotation
//! (A_pq·Rᵀ is symmetric). So the velocity change conserves the cluster's linear momentum and
//! its angular momentum (at the positions it is applied at). Pinned particles are never
//! moved; they count in the fit with [`PIN_WEIGHT`] times their mass, so that the shape is
//! placed where its pins hold it (the limit of infinite mass, as a pin is to the
//! integrators; then the momenta are not conserved: the pins hold the cluster). The world measures the energy the projection removes and counts it as
//! dissipated (or, when it adds some, as injected).
//!
//! Clusters are projected one after the other in the order added (a particle may belong to
//! several): a fixed order, so the result does not depend on the thread count.

use glam::{DMat3, DQuat, DVec3};

use crate::error::{Error, Result};
use crate::model::Model;
use crate::real::{Real, Vec3, to_f64, vec3_from};

/// One cluster of particles matched to its rest shape.
#[derive(Clone, Debug)]
pub struct RigidCluster {
    /// Its particles, in the order given.
    particles: Vec<u32>,
    /// Stiffness s in (0, 1]: the fraction of the way to the goal taken each step.
    stiffness: f64,
    /// Weight of each particle in the fit: its mass, kg (times [`PIN_WEIGHT`] if pinned).
    mass: Vec<f64>,
    /// x_i⁰ − c⁰ of each particle, metres.
    rest: Vec<DVec3>,
    /// The rotation found at the last step (the next step's first guess).
    rotation: DQuat,
}

/// How many times its mass a pinned particle weighs in the fit of its cluster.
pub const PIN_WEIGHT: f64 = 1e6;

/// Iterations at most of the rotation extraction, per cluster and step.
const ROTATION_ITERATIONS: usize = 50;

/// The extraction stops when the rotation it would apply is below this angle, radians.
const ROTATION_TOLERANCE: f64 = 1e-14;

impl RigidCluster {
    /// A cluster of `particles` (indices into `model`) with its rest shape taken from `x`.
    /// Errors for an empty list, an index out of range, a particle listed twice, a stiffness
    /// outside (0, 1], fewer than three particles or all on one line, or all pinned.
    pub fn new<R: Real>(
        model: &Model<R>,
        x: &[Vec3<R>],
        particles: &[usize],
        stiffness: f64,
    ) -> Result<Self> {
        let n = model.particle_count();
        if particles.is_empty() {
            return Err(Error::invalid(
                "rigid cluster particles",
                "the list is empty; give at least 3 particles not on one line",
            ));
        }
        let mut seen = vec![false; n];
        for &p in particles {
            if p >= n {
                return Err(Error::OutOfRange {
                    what: "rigid cluster particle".into(),
                    index: p,
                    count: n,
                });
            }
            if seen[p] {
                return Err(Error::invalid(
                    "rigid cluster particles",
                    format!("particle {p} is listed twice; each particle may appear once"),
                ));
            }
            seen[p] = true;
        }
        let in_range = stiffness > 0.0 && stiffness <= 1.0;
        if !in_range {
            return Err(Error::invalid(
                "rigid cluster stiffness",
                format!("must be in (0, 1] (1: rigid), got {stiffness}"),
            ));
        }
        if particles.len() < 3 {
            return Err(Error::invalid(
                "rigid cluster particles",
                format!(
                    "needs at least 3 particles not on one line, got {}",
                    particles.len()
                ),
            ));
        }
        if particles.iter().all(|&p| model.is_pinned(p)) {
            return Err(Error::invalid(
                "rigid cluster particles",
                "all of them are pinned; a cluster needs a particle that can move",
            ));
        }
        let mass: Vec<f64> = particles
            .iter()
            .map(|&p| {
                let m = model.mass[p].as_f64();
                if model.is_pinned(p) {
                    m * PIN_WEIGHT
                } else {
                    m
                }
            })
            .collect();
        let pos: Vec<DVec3> = particles
            .iter()
            .map(|&p| DVec3::from(to_f64::<R>(x[p])))
            .collect();
        let c0 = centre(&mass, &pos);
        let rest: Vec<DVec3> = pos.iter().map(|&p| p - c0).collect();
        // All on one line through c⁰ when every offset is parallel to the longest one.
        let far =
            rest.iter().copied().fold(
                DVec3::ZERO,
                |a, b| if b.length() > a.length() { b } else { a },
            );
        let size = far.length();
        let flat = size == 0.0
            || rest
                .iter()
                .all(|q| q.cross(far).length() <= 1e-9 * size * size);
        if flat {
            return Err(Error::invalid(
                "rigid cluster particles",
                "they are all on one line (or at one point); a rigid cluster needs at least 3 particles not on one line",
            ));
        }
        Ok(Self {
            particles: particles.iter().map(|&p| p as u32).collect(),
            stiffness,
            mass,
            rest,
            rotation: DQuat::IDENTITY,
        })
    }

    /// Its particles.
    #[must_use]
    pub fn particles(&self) -> &[u32] {
        &self.particles
    }

    /// Its stiffness in (0, 1].
    #[must_use]
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// The rotation of its rest shape found at the last step (identity before the first).
    #[must_use]
    pub fn rotation(&self) -> DQuat {
        self.rotation
    }

    /// Sets the rotation the next step starts from (a restored snapshot).
    pub(crate) fn set_rotation(&mut self, q: DQuat) {
        self.rotation = q;
    }

    /// Moves the cluster's free particles `stiffness` of the way to their goal positions and
    /// changes their velocities by the same displacement over `dt` (whole-step velocities).
    pub fn project<R: Real>(
        &mut self,
        model: &Model<R>,
        x: &mut [Vec3<R>],
        v: &mut [Vec3<R>],
        dt: f64,
    ) {
        let pos: Vec<DVec3> = self
            .particles
            .iter()
            .map(|&p| DVec3::from(to_f64::<R>(x[p as usize])))
            .collect();
        let c = centre(&self.mass, &pos);
        let mut a = DMat3::ZERO;
        for ((&m, &p), &q) in self.mass.iter().zip(&pos).zip(&self.rest) {
            let d = (p - c) * m;
            a += DMat3::from_cols(d * q.x, d * q.y, d * q.z);
        }
        self.rotation = extract_rotation(&a, self.rotation);
        let r = DMat3::from_quat(self.rotation);
        let s = self.stiffness;
        for ((&p, &xi), &q) in self.particles.iter().zip(&pos).zip(&self.rest) {
            let i = p as usize;
            if model.is_pinned(i) {
                continue;
            }
            let d = (r * q + c - xi) * s;
            x[i] = vec3_from::<R>((xi + d).to_array());
            v[i] += vec3_from::<R>((d / dt).to_array());
        }
    }
}

/// The mass-weighted centre of `pos`.
fn centre(mass: &[f64], pos: &[DVec3]) -> DVec3 {
    let total: f64 = mass.iter().sum();
    let sum = mass
        .iter()
        .zip(pos)
        .fold(DVec3::ZERO, |s, (&m, &p)| s + p * m);
    sum / total
}

/// The rotation R of the polar decomposition A = R·S, by the iterative method of Müller et
/// al. 2016 from the guess `q`: each iteration turns R about
/// ω = Σ_k R·e_k × A·e_k / (|Σ_k R·e_k · A·e_k| + ε), the direction that reduces the
/// torque between R and A, by |ω|; it stops when |ω| is below the tolerance. At the fixed
/// point A·Rᵀ is symmetric, which is the condition of the polar rotation.
#[must_use]
pub fn extract_rotation(a: &DMat3, q: DQuat) -> DQuat {
    let mut q = q.normalize();
    let scale = a.x_axis.length() + a.y_axis.length() + a.z_axis.length();
    if scale == 0.0 || !scale.is_finite() {
        return q;
    }
    for _ in 0..ROTATION_ITERATIONS {
        let r = DMat3::from_quat(q);
        let torque = r.x_axis.cross(a.x_axis) + r.y_axis.cross(a.y_axis) + r.z_axis.cross(a.z_axis);
        let align = r.x_axis.dot(a.x_axis) + r.y_axis.dot(a.y_axis) + r.z_axis.dot(a.z_axis);
        let omega = torque / (align.abs() + 1e-12 * scale);
        let angle = omega.length();
        if angle < ROTATION_TOLERANCE {
            break;
        }
        q = (DQuat::from_axis_angle(omega / angle, angle) * q).normalize();
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rotation_of_a_rotated_stretched_matrix_is_found() {
        // A = R·S with S symmetric positive definite: the method gives R back, from the
        // identity and from a guess far off.
        let r = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, -0.5).normalize(), 2.5);
        let s = DMat3::from_cols(
            DVec3::new(2.0, 0.3, 0.1),
            DVec3::new(0.3, 1.0, -0.2),
            DVec3::new(0.1, -0.2, 0.5),
        );
        let a = DMat3::from_quat(r) * s;
        for guess in [DQuat::IDENTITY, DQuat::from_rotation_x(-3.0)] {
            let got = extract_rotation(&a, guess);
            assert!(got.dot(r).abs() > 1.0 - 1e-12, "{got:?} against {r:?}");
        }
    }

    #[test]
    fn a_flat_matrix_still_gives_a_rotation() {
        // Rank 2 (a planar cluster): the rotation is still unique and proper.
        let r = DQuat::from_rotation_z(0.7) * DQuat::from_rotation_x(0.4);
        let s = DMat3::from_diagonal(DVec3::new(1.0, 0.5, 0.0));
        let got = extract_rotation(&(DMat3::from_quat(r) * s), DQuat::IDENTITY);
        assert!(got.dot(r).abs() > 1.0 - 1e-10, "{got:?} against {r:?}");
    }
}
