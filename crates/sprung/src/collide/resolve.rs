//! The contact stage's work on plain arrays: particle pairs (Gauss–Seidel in sorted pair
//! order, so the result is fixed), then colliders (each particle on its own, in parallel).
//! Positions and whole-step velocities are resolved on copies; the world then applies the
//! changes through the integrator (teleport, add_velocity), so verlet's p_old follows.

use glam::DVec3;

use super::ParticleCollisions;
use super::collider::{Material, contact_impulse};
use super::hash::{SpatialHash, contact_distance};
use super::shape::Shape;
use crate::model::Model;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3, vec3_from};

/// A collider where it is this step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Placed {
    /// Shape at the current time.
    pub shape: Shape,
    /// Its velocity over the last step, m/s.
    pub velocity: DVec3,
    /// Its material.
    pub material: Material,
}

/// What happened to one particle.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Outcome {
    /// Energy removed, joules.
    pub dissipated: f64,
    /// Energy put in by a moving collider, joules.
    pub injected: f64,
    /// Whether it was touched.
    pub hit: bool,
    /// Whether a contact left its position or velocity non-finite (the world reports it as
    /// instability).
    pub non_finite: bool,
}

/// Scratch kept between steps (no allocation once sized).
#[derive(Clone, Debug, Default)]
pub(crate) struct ContactWork<R: Real> {
    /// Positions being resolved.
    pub x: Vec<Vec3<R>>,
    /// Whole-step velocities being resolved.
    pub v: Vec<Vec3<R>>,
    /// Whole-step velocities after integration, before any contact.
    pub v1: Vec<Vec3<R>>,
    /// Whole-step velocities at the start of the step.
    pub v0: Vec<Vec3<R>>,
    /// Per-particle outcome.
    pub out: Vec<Outcome>,
    /// Candidate pairs.
    pub pairs: Vec<[u32; 2]>,
    /// The grid.
    pub hash: SpatialHash,
}

#[inline]
fn d3<R: Real>(v: Vec3<R>) -> DVec3 {
    let a = v.to_array();
    DVec3::new(a[0].as_f64(), a[1].as_f64(), a[2].as_f64())
}

#[inline]
fn r3<R: Real>(v: DVec3) -> Vec3<R> {
    vec3_from::<R>(v.to_array())
}

/// Whether a spring joins `i` and `j`.
fn linked<R: Real>(model: &Model<R>, i: usize, j: u32) -> bool {
    let inc = model.incidence();
    let sp = &model.springs;
    inc.entries[inc.offsets[i] as usize..inc.offsets[i + 1] as usize]
        .iter()
        .any(|&e| {
            let s = (e >> 1) as usize;
            (if e & 1 == 0 { sp.b[s] } else { sp.a[s] }) == j
        })
}

impl<R: Real> ContactWork<R> {
    /// Acceleration of particle i over the step so far, m/s²: its velocity change since the
    /// start of the step, forces and the contacts already resolved (a particle a contact has
    /// stopped is no longer falling).
    fn acc(&self, i: usize, inv_dt: f64) -> DVec3 {
        (d3::<R>(self.v[i]) - d3::<R>(self.v0[i])) * inv_dt
    }

    /// Finds the touching pairs (no two particles joined by a spring, neither pinned) and
    /// resolves them `iterations` times in pair order. (The world counts the energy this
    /// removes from the state before and after: with shock propagation no closed form per
    /// contact holds.)
    ///
    /// A particle resting on a collider this step (`out[i].hit` before this call) counts as
    /// immovable against one that is not (shock propagation): a stack is pushed up off the
    /// ground instead of its bottom layer being pushed into it, and the impact-speed rule
    /// (`contact_impulse`) then pays for the lift with the upper particle's weight.
    pub fn resolve_pairs(&mut self, model: &Model<R>, pc: &ParticleCollisions, dt: f64) {
        let grounded: Vec<bool> = self.out.iter().map(|o| o.hit).collect();
        let mut pairs = std::mem::take(&mut self.pairs);
        self.hash
            .pairs(&self.x, &model.radius, pc.thickness, &mut pairs);
        let w = &model.inv_mass;
        // Pinned and kinematic particles (w = 0) are moved by the user, not by contacts: a
        // pair with one is left out (colliders are the way to push particles around).
        pairs.retain(|&[i, j]| {
            w[i as usize] != R::zero()
                && w[j as usize] != R::zero()
                && !linked(model, i as usize, j)
        });
        let inv_dt = 1.0 / dt;
        for _ in 0..pc.iterations.max(1) {
            for &[i, j] in &pairs {
                let (i, j) = (i as usize, j as usize);
                let (mut wi, mut wj) = (w[i].as_f64(), w[j].as_f64());
                if grounded[i] != grounded[j] {
                    (wi, wj) = if grounded[i] {
                        (0.0, wj.max(wi))
                    } else {
                        (wi.max(wj), 0.0)
                    };
                }
                let (xi, xj) = (d3::<R>(self.x[i]), d3::<R>(self.x[j]));
                let d = xj - xi;
                let len = d.length();
                let reach = contact_distance(
                    model.radius[i].as_f64(),
                    model.radius[j].as_f64(),
                    pc.thickness,
                );
                if len >= reach {
                    continue;
                }
                let n = if len > 0.0 { d / len } else { DVec3::Y };
                let depth = reach - len;
                let (fi, fj) = (wi / (wi + wj), wj / (wi + wj));
                self.x[i] = r3::<R>(xi - n * (depth * fi));
                self.x[j] = r3::<R>(xj + n * (depth * fj));
                let (vi, vj) = (d3::<R>(self.v[i]), d3::<R>(self.v[j]));
                let a_n = (self.acc(j, inv_dt) - self.acc(i, inv_dt)).dot(n);
                if let Some((dv, _)) = contact_impulse(vj - vi, n, depth, a_n, &pc.material) {
                    self.v[i] = r3::<R>(vi - dv * fi);
                    self.v[j] = r3::<R>(vj + dv * fj);
                }
                for k in [i, j] {
                    self.out[k].hit = true;
                    if !(self.x[k].is_finite() && self.v[k].is_finite()) {
                        self.out[k].non_finite = true;
                    }
                }
            }
        }
        self.pairs = pairs;
    }

    /// Pushes every moving particle out of the colliders (up to four passes over them, in
    /// order) with the impulse of `contact_impulse`; returns (dissipated, injected) in joules.
    pub fn resolve_colliders(
        &mut self,
        model: &Model<R>,
        colliders: &[Placed],
        dt: f64,
    ) -> (f64, f64) {
        if colliders.is_empty() {
            return (0.0, 0.0);
        }
        let inv_dt = 1.0 / dt;
        let eps = R::epsilon().as_f64();
        let v0 = &self.v0;
        parallel::for_each3(&mut self.x, &mut self.v, &mut self.out, |i, x, v, out| {
            // Energies are per call (the sums below); `hit` stays set across calls.
            (out.dissipated, out.injected) = (0.0, 0.0);
            if model.inv_mass[i] == R::zero() {
                return;
            }
            let r = model.radius[i].as_f64();
            let m = model.mass[i].as_f64();
            let acc = (d3::<R>(*v) - d3::<R>(v0[i])) * inv_dt;
            let (mut p, mut vel) = (d3::<R>(*x), d3::<R>(*v));
            let mut touched = false;
            for _pass in 0..4 {
                let mut inside = false;
                for c in colliders {
                    let (dist, n) = c.shape.distance(p, DVec3::ZERO);
                    if dist >= r {
                        continue;
                    }
                    inside = true;
                    touched = true;
                    // A skin of a few ulps so that the rounded position is outside too.
                    let depth = r - dist;
                    p += n * (depth + 4.0 * eps * (p.abs().max_element() + r));
                    if let Some((dv, per_mass)) =
                        contact_impulse(vel - c.velocity, n, depth, acc.dot(n), &c.material)
                    {
                        vel += dv;
                        out.dissipated += m * per_mass;
                        out.injected += m * c.velocity.dot(dv);
                    }
                }
                if !inside {
                    break;
                }
            }
            if touched {
                out.hit = true;
                *x = r3::<R>(p);
                *v = r3::<R>(vel);
                // Huge or non-finite inputs (a blow-up) can give NaN here, or overflow f32.
                out.non_finite |= !(x.is_finite() && v.is_finite());
            }
        });
        let out = &self.out;
        (
            parallel::sum(out.len(), |i| out[i].dissipated),
            parallel::sum(out.len(), |i| out[i].injected),
        )
    }
}
