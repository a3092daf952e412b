//! Hooke springs with spring damping (physics.md §4).
//!
//! With d = p_b − p_a and d̂ = d/|d|:
//! f_a = [k·(|d| − ℓ) + k_D·d̂·(v_b − v_a)]·d̂, f_b = −f_a.
//! A stretched spring pulls its ends together, a compressed one pushes them apart; the
//! damping term only resists stretching and shrinking, never rigid motion.
//!
//! Two passes keep the sum deterministic: every spring's force is computed once into a
//! scratch array (parallel over springs), then every particle gathers its springs in the
//! fixed order of `Model::incidence` (parallel over particles). No two tasks write the same
//! element, so the bits do not depend on the thread count.

use super::{Force, ForceContext};
use crate::model::Springs;
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};

/// The springs of the model, as a force.
#[derive(Clone, Debug, Default)]
pub struct SpringForces<R: Real> {
    /// Force of each spring on its `a` end, newtons (scratch, reused every step).
    per_spring: Vec<Vec3<R>>,
}

impl<R: Real> SpringForces<R> {
    /// The spring force (no allocation until the first step).
    #[must_use]
    pub fn new() -> Self {
        Self {
            per_spring: Vec::new(),
        }
    }
}

/// Force of spring `s` on its `a` end.
#[inline(always)]
fn spring_force<R: Real>(sp: &Springs<R>, s: usize, x: &[Vec3<R>], v: &[Vec3<R>]) -> Vec3<R> {
    let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
    let d = x[b] - x[a];
    let len = d.length();
    if len <= R::min_positive_value() {
        // Coincident ends: no direction, no force (never a NaN).
        return Vec3::<R>::ZERO;
    }
    let dir = d / len;
    let stretch = sp.stiffness[s] * (len - sp.rest_length[s]);
    let damp = sp.damping[s] * dir.dot(v[b] - v[a]);
    dir * (stretch + damp)
}

impl<R: Real> Force<R> for SpringForces<R> {
    fn name(&self) -> &str {
        "spring"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let sp = &ctx.model.springs;
        if sp.is_empty() {
            return;
        }
        self.per_spring.resize(sp.len(), Vec3::<R>::ZERO);
        let (x, v) = (ctx.x, ctx.v);
        parallel::for_each(&mut self.per_spring, |s, out| {
            *out = spring_force(sp, s, x, v)
        });
        let per_spring = &self.per_spring;
        let inc = &ctx.model.incidence;
        parallel::for_each(f, |i, fi| {
            let (lo, hi) = (inc.offsets[i] as usize, inc.offsets[i + 1] as usize);
            let mut sum = Vec3::<R>::ZERO;
            for &e in &inc.entries[lo..hi] {
                let fs = per_spring[(e >> 1) as usize];
                if e & 1 == 0 {
                    sum += fs;
                } else {
                    sum -= fs;
                }
            }
            *fi += sum;
        });
    }

    fn potential_energy(&self, ctx: &ForceContext<R>) -> Option<f64> {
        let sp = &ctx.model.springs;
        let x = ctx.x;
        Some(parallel::sum(sp.len(), |s| {
            let d = x[sp.b[s] as usize] - x[sp.a[s] as usize];
            let e = d.length().as_f64() - sp.rest_length[s].as_f64();
            0.5 * sp.stiffness[s].as_f64() * e * e
        }))
    }

    fn dissipation(&self, ctx: &ForceContext<R>) -> f64 {
        // Power of the damping term: f_a·v_a + f_b·v_b = −k_D·(d̂·(v_b − v_a))² <= 0.
        let sp = &ctx.model.springs;
        let (x, v) = (ctx.x, ctx.v);
        parallel::sum(sp.len(), |s| {
            let kd = sp.damping[s].as_f64();
            if kd == 0.0 {
                return 0.0;
            }
            let (a, b) = (sp.a[s] as usize, sp.b[s] as usize);
            let d = x[b] - x[a];
            let len = d.length();
            if len <= R::min_positive_value() {
                return 0.0;
            }
            let rate = (d / len).dot(v[b] - v[a]).as_f64();
            kd * rate * rate
        })
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
