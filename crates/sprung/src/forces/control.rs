//! Control forces (physics.md §4): forces applied on purpose, per particle — constant,
//! keyframed (linear interpolation, held before the first and after the last key), or a
//! Rust closure of (t, particle, x, v). Their work is counted as energy put in.

use super::{Force, ForceContext};
use crate::real::{Real, Vec3, to_f64, vec3_from};

/// A closure giving the force (newtons) on one particle from (t, index, x, v).
pub type ParticleClosure<R> = Box<dyn Fn(f64, usize, Vec3<R>, Vec3<R>) -> Vec3<R> + Send + Sync>;

/// How a control force varies.
pub enum ControlProfile<R: Real> {
    /// The same force at all times, newtons.
    Constant([f64; 3]),
    /// `(time, force)` keys, times strictly increasing; linear in between.
    Keyframes(Vec<(f64, [f64; 3])>),
    /// Any function of time and the particle's state.
    Closure(ParticleClosure<R>),
}

impl<R: Real> std::fmt::Debug for ControlProfile<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ControlProfile::Constant(c) => write!(f, "Constant({c:?})"),
            ControlProfile::Keyframes(k) => write!(f, "Keyframes({k:?})"),
            ControlProfile::Closure(_) => write!(f, "Closure"),
        }
    }
}

/// A control force on a set of particles.
#[derive(Debug)]
pub struct ControlForce<R: Real> {
    /// The particles it pushes.
    pub particles: Vec<u32>,
    /// How it varies.
    pub profile: ControlProfile<R>,
}

/// The keyframed value at `t`: linear between keys, held outside them.
#[must_use]
pub fn interpolate(keys: &[(f64, [f64; 3])], t: f64) -> [f64; 3] {
    match keys {
        [] => [0.0; 3],
        [(t0, f0), ..] if t <= *t0 => *f0,
        [.., (tn, fnn)] if t >= *tn => *fnn,
        _ => {
            // First key strictly after t; keys are sorted (validated by the builder).
            let k = keys.partition_point(|(tk, _)| *tk <= t);
            let (ta, fa) = keys[k - 1];
            let (tb, fb) = keys[k];
            let s = (t - ta) / (tb - ta);
            [0, 1, 2].map(|c| fa[c] + (fb[c] - fa[c]) * s)
        }
    }
}

impl<R: Real> ControlForce<R> {
    /// A constant force on `particles`.
    #[must_use]
    pub fn constant(particles: Vec<u32>, force: [f64; 3]) -> Self {
        Self {
            particles,
            profile: ControlProfile::Constant(force),
        }
    }

    /// A keyframed force; keys must have strictly increasing times.
    pub fn keyframes(particles: Vec<u32>, keys: Vec<(f64, [f64; 3])>) -> crate::Result<Self> {
        if keys.is_empty() {
            return Err(crate::Error::InvalidParameter {
                what: "control keyframes".into(),
                message: "need at least one (time, force) key".into(),
            });
        }
        for w in keys.windows(2) {
            if w[1].0.partial_cmp(&w[0].0) != Some(std::cmp::Ordering::Greater) {
                return Err(crate::Error::InvalidParameter {
                    what: "control keyframes".into(),
                    message: format!(
                        "times must increase strictly, got {} then {}",
                        w[0].0, w[1].0
                    ),
                });
            }
        }
        Ok(Self {
            particles,
            profile: ControlProfile::Keyframes(keys),
        })
    }

    /// A force computed by `f(t, i, x_i, v_i)`.
    #[must_use]
    pub fn closure(particles: Vec<u32>, f: ParticleClosure<R>) -> Self {
        Self {
            particles,
            profile: ControlProfile::Closure(f),
        }
    }

    /// The force on particle `i` at time `t`.
    #[inline]
    fn at(&self, t: f64, uniform: Vec3<R>, i: usize, x: &[Vec3<R>], v: &[Vec3<R>]) -> Vec3<R> {
        match &self.profile {
            ControlProfile::Closure(f) => f(t, i, x[i], v[i]),
            _ => uniform,
        }
    }

    fn uniform(&self, t: f64) -> Vec3<R> {
        match &self.profile {
            ControlProfile::Constant(c) => vec3_from::<R>(*c),
            ControlProfile::Keyframes(k) => vec3_from::<R>(interpolate(k, t)),
            ControlProfile::Closure(_) => vec3_from::<R>([0.0; 3]),
        }
    }
}

impl<R: Real> Force<R> for ControlForce<R> {
    fn name(&self) -> &str {
        "control"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let u = self.uniform(ctx.t);
        for &i in &self.particles {
            let i = i as usize;
            f[i] += self.at(ctx.t, u, i, ctx.x, ctx.v);
        }
    }

    fn input_power(&self, ctx: &ForceContext<R>) -> f64 {
        let u = self.uniform(ctx.t);
        let mut p = 0.0;
        for &i in &self.particles {
            let i = i as usize;
            if ctx.model.inv_mass[i] == R::zero() {
                continue;
            }
            let fi = to_f64::<R>(self.at(ctx.t, u, i, ctx.x, ctx.v));
            let vi = to_f64::<R>(ctx.v[i]);
            p += fi[0] * vi[0] + fi[1] * vi[1] + fi[2] * vi[2];
        }
        p
    }

    fn is_external(&self) -> bool {
        true
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
