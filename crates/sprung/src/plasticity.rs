//! Plastic deformation and breaking of springs (physics.md §6), run as a stage of
//! `World::step` after integration, never inside a force.
//!
//! Notation for one spring: ℓ₀ its rest length as built, ℓ its rest length now, L = |p_b − p_a|
//! its length now, ε = (L − ℓ)/ℓ its elastic strain (> 0 stretched, < 0 compressed).
//!
//! **Creep rule.** When |ε| > ε_y (the yield strain), the rest length moves toward the
//! length at which the strain would be exactly at yield, ℓ* = L / (1 + sign(ε)·ε_y):
//!
//! ```text
//! ℓ ← ℓ + (ℓ* − ℓ)·(1 − exp(−c·dt))          c: creep rate, 1/s (∞: at once)
//! ℓ ← clamp(ℓ, ℓ₀·(1 − ε_max), ℓ₀·(1 + ε_max))   ε_max: maximum plastic strain
//! ```
//!
//! Held at a fixed length L, ℓ(t) = ℓ* + (ℓ₀ − ℓ*)·exp(−c·t) (capped): the factor
//! 1 − exp(−c·dt) makes the result independent of dt. Below yield nothing changes, so a
//! spring springs back to ℓ; above it, the permanent (plastic) strain (ℓ − ℓ₀)/ℓ₀ is what
//! the strain beyond yield left. The spring energy this removes, ½k[(L − ℓ)² − (L − ℓ')²] ≥ 0,
//! is counted as dissipated (plastic work).
//!
//! **Breaking.** A spring whose strain ε exceeds its break strain ε_b (stretching only) at
//! the end of a step is removed, with its energy ½k(L − ℓ)² counted as dissipated; the cloth
//! triangles that had it as an edge are removed too (no more wind, no more drawing). All
//! springs past ε_b in one step break together, in index order: the result is the same on
//! every run and for any thread count. Springs of rest length 0 have no strain: they never
//! yield and never break.

use crate::error::{Error, Result};
use crate::model::{Model, Springs};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};

/// Yield, creep and break limits of a spring (physics.md §6); one per spring family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringLimits {
    /// Elastic strain ε_y beyond which the spring creeps (dimensionless, >= 0; ∞: never).
    pub yield_strain: f64,
    /// Creep rate c, 1/s (>= 0; ∞: the rest length jumps to ℓ* at once).
    pub creep_rate: f64,
    /// Largest plastic strain |ℓ − ℓ₀|/ℓ₀ (dimensionless, >= 0; ∞: no cap).
    pub max_plastic_strain: f64,
    /// Stretch strain ε_b beyond which the spring breaks (dimensionless, > 0; ∞: never).
    pub break_strain: f64,
}

impl Default for SpringLimits {
    fn default() -> Self {
        Self::ELASTIC
    }
}

impl SpringLimits {
    /// A spring that never yields and never breaks.
    pub const ELASTIC: SpringLimits = SpringLimits {
        yield_strain: f64::INFINITY,
        creep_rate: 0.0,
        max_plastic_strain: 0.0,
        break_strain: f64::INFINITY,
    };

    /// Plastic beyond `yield_strain`, creeping at `creep_rate` (1/s) up to `max_plastic_strain`.
    #[must_use]
    pub fn plastic(yield_strain: f64, creep_rate: f64, max_plastic_strain: f64) -> Self {
        Self {
            yield_strain,
            creep_rate,
            max_plastic_strain,
            break_strain: f64::INFINITY,
        }
    }

    /// Elastic, breaking beyond `break_strain`.
    #[must_use]
    pub fn breaking(break_strain: f64) -> Self {
        Self {
            break_strain,
            ..Self::ELASTIC
        }
    }

    /// Whether the rest length can change.
    #[must_use]
    pub fn is_plastic(&self) -> bool {
        self.yield_strain.is_finite() && self.creep_rate > 0.0 && self.max_plastic_strain > 0.0
    }

    /// Whether the spring can break.
    #[must_use]
    pub fn can_break(&self) -> bool {
        self.break_strain.is_finite()
    }

    /// Checks the ranges; `what` names the limits in the message.
    pub fn validate(&self, what: &str) -> Result<()> {
        let bad = |k: &str, m: String| Err(Error::invalid(format!("{what} {k}"), m));
        if self.yield_strain.is_nan() || self.yield_strain < 0.0 {
            return bad(
                "yield_strain",
                format!("must be >= 0 (∞: never yields), got {}", self.yield_strain),
            );
        }
        if self.creep_rate.is_nan() || self.creep_rate < 0.0 {
            return bad(
                "creep_rate",
                format!("must be >= 0 per second, got {}", self.creep_rate),
            );
        }
        if self.max_plastic_strain.is_nan() || self.max_plastic_strain < 0.0 {
            let m = format!("must be >= 0 (∞: no cap), got {}", self.max_plastic_strain);
            return bad("max_plastic_strain", m);
        }
        if self.break_strain.is_nan() || self.break_strain <= 0.0 {
            return bad(
                "break_strain",
                format!("must be > 0 (∞: never breaks), got {}", self.break_strain),
            );
        }
        Ok(())
    }
}

/// A spring removed by breaking.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrokenSpring {
    /// The step at whose end it broke.
    pub step: u64,
    /// Time then, seconds.
    pub t: f64,
    /// Its end particles.
    pub a: u32,
    /// Its other end.
    pub b: u32,
    /// Its strain ε = (L − ℓ)/ℓ when it broke (> its break strain).
    pub strain: f64,
    /// Its index in `Model::springs` just before it was removed.
    pub index: usize,
    /// Its stable id (`Springs::id`): its index when the model was made.
    pub id: u32,
}

/// Length and strain of spring `s`; strain 0 for rest length 0.
fn strain_of<R: Real>(sp: &Springs<R>, s: usize, x: &[Vec3<R>]) -> (f64, f64) {
    let d = x[sp.b[s] as usize] - x[sp.a[s] as usize];
    let len = d.length().as_f64();
    let rest = sp.rest_length[s].as_f64();
    (len, if rest > 0.0 { (len - rest) / rest } else { 0.0 })
}

/// Applies the creep rule to every plastic spring; returns the energy it removed (J).
/// `scratch` holds one energy term per spring (reused).
pub(crate) fn creep<R: Real>(
    sp: &mut Springs<R>,
    x: &[Vec3<R>],
    dt: f64,
    scratch: &mut Vec<f64>,
) -> f64 {
    if sp.limits.is_empty() {
        return 0.0;
    }
    scratch.clear();
    scratch.resize(sp.len(), 0.0);
    let (a, b, k, rest0, limits) = (&sp.a, &sp.b, &sp.stiffness, &sp.rest_length0, &sp.limits);
    parallel::for_each2(&mut sp.rest_length, scratch, |s, rest, du| {
        let lim = &limits[s];
        let l = rest.as_f64();
        if !lim.is_plastic() || l <= 0.0 {
            return;
        }
        let len = (x[b[s] as usize] - x[a[s] as usize]).length().as_f64();
        let eps = (len - l) / l;
        if eps.abs() <= lim.yield_strain {
            return;
        }
        let target = len / (1.0 + eps.signum() * lim.yield_strain);
        let alpha = 1.0 - (-lim.creep_rate * dt).exp();
        let l0 = rest0[s].as_f64();
        let cap = lim.max_plastic_strain;
        let new = (l + (target - l) * alpha).clamp(l0 * (1.0 - cap), l0 * (1.0 + cap));
        let new_r = R::lit(new);
        let new = new_r.as_f64();
        let kk = k[s].as_f64();
        *du = 0.5 * kk * ((len - l).powi(2) - (len - new).powi(2));
        *rest = new_r;
    });
    parallel::sum(scratch.len(), |s| scratch[s])
}

/// The springs whose stretch strain exceeds their break strain, in index order, with their
/// strains and energies ½k(L − ℓ)².
pub(crate) fn find_broken<R: Real>(sp: &Springs<R>, x: &[Vec3<R>]) -> Vec<(usize, f64, f64)> {
    if sp.limits.is_empty() {
        return Vec::new();
    }
    let past =
        |s: usize| sp.limits[s].can_break() && strain_of(sp, s, x).1 > sp.limits[s].break_strain;
    let Some(first) = parallel::find_first(sp.len(), past) else {
        return Vec::new();
    };
    (first..sp.len())
        .filter(|&s| past(s))
        .map(|s| {
            let (len, eps) = strain_of(sp, s, x);
            let e = len - sp.rest_length[s].as_f64();
            (s, eps, 0.5 * sp.stiffness[s].as_f64() * e * e)
        })
        .collect()
}

/// Keeps the elements of `v` whose index is not in `gone` (sorted), in order.
fn retain_by_index<T>(v: &mut Vec<T>, gone: &[bool]) {
    if v.is_empty() {
        return;
    }
    let mut k = 0;
    v.retain(|_| {
        k += 1;
        !gone[k - 1]
    });
}

/// The new start of a range after removing the flagged elements before it.
fn shrink(r: &std::ops::Range<usize>, kept_before: &[usize]) -> std::ops::Range<usize> {
    kept_before[r.start]..kept_before[r.end]
}

/// Removes springs `broken` (sorted indices) from the model: the spring arrays keep their
/// order, body ranges shrink, triangles with a removed spring as an edge go, and the
/// incidence is rebuilt.
pub(crate) fn remove_springs<R: Real>(model: &mut Model<R>, broken: &[usize]) {
    if broken.is_empty() {
        return;
    }
    let sp = &mut model.springs;
    let n = sp.len();
    let mut gone = vec![false; n];
    for &s in broken {
        gone[s] = true;
    }
    // Edges of the removed springs, for the triangles.
    let mut edges: Vec<(u32, u32)> = broken
        .iter()
        .map(|&s| (sp.a[s].min(sp.b[s]), sp.a[s].max(sp.b[s])))
        .collect();
    edges.sort_unstable();
    let mut kept_before = Vec::with_capacity(n + 1);
    let mut kept = 0;
    for &g in &gone {
        kept_before.push(kept);
        kept += usize::from(!g);
    }
    kept_before.push(kept);
    retain_by_index(&mut sp.a, &gone);
    retain_by_index(&mut sp.b, &gone);
    retain_by_index(&mut sp.rest_length, &gone);
    retain_by_index(&mut sp.stiffness, &gone);
    retain_by_index(&mut sp.damping, &gone);
    retain_by_index(&mut sp.family, &gone);
    retain_by_index(&mut sp.limits, &gone);
    retain_by_index(&mut sp.rest_length0, &gone);
    if sp.id.is_empty() {
        sp.id = (0..n as u32).collect();
    }
    retain_by_index(&mut sp.id, &gone);
    // Triangles losing an edge.
    let has = |i: u32, j: u32| edges.binary_search(&(i.min(j), i.max(j))).is_ok();
    let tgone: Vec<bool> = model
        .triangles
        .iter()
        .map(|t| has(t[0], t[1]) || has(t[1], t[2]) || has(t[2], t[0]))
        .collect();
    let mut tkept_before = Vec::with_capacity(tgone.len() + 1);
    let mut tk = 0;
    for &g in &tgone {
        tkept_before.push(tk);
        tk += usize::from(!g);
    }
    tkept_before.push(tk);
    retain_by_index(&mut model.triangles, &tgone);
    for body in &mut model.bodies {
        body.springs = shrink(&body.springs, &kept_before);
        body.triangles = shrink(&body.triangles, &tkept_before);
    }
    model.rebuild_topology();
}

/// Packs the builder's sparse limits into per-spring arrays (empty when no spring has any).
pub(crate) fn pack_limits<R: Real>(
    count: usize,
    sparse: &[(usize, SpringLimits)],
    rest: &[R],
) -> (Vec<SpringLimits>, Vec<R>) {
    if sparse.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let mut limits = vec![SpringLimits::ELASTIC; count];
    for &(s, l) in sparse {
        if s < count {
            limits[s] = l;
        }
    }
    (limits, rest.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_names_the_key() {
        let l = SpringLimits {
            yield_strain: -1.0,
            ..SpringLimits::ELASTIC
        };
        assert!(
            l.validate("cloth structural")
                .unwrap_err()
                .to_string()
                .contains("yield_strain")
        );
        assert!(SpringLimits::plastic(0.1, 5.0, 0.5).validate("x").is_ok());
        assert!(SpringLimits::breaking(0.0).validate("x").is_err());
    }

    #[test]
    fn retain_keeps_order() {
        let mut v = vec![0, 1, 2, 3, 4];
        retain_by_index(&mut v, &[false, true, false, true, false]);
        assert_eq!(v, [0, 2, 4]);
    }
}
