//! The up-front stability check of an explicit step (physics.md §2 and §6: "an explicit step
//! is stable only for ω·dt < 2").
//!
//! A spring of stiffness k between particles of inverse masses w_a and w_b vibrates at
//! ω = sqrt(k·(w_a + w_b)) (the reduced mass is 1/(w_a + w_b)). The stiffest spring sets the
//! largest ω·dt of the model; [`check`] returns it with the spring, its particles and its body,
//! and says which dt would be stable. Only explicit integrators have this limit:
//! [`is_explicit`] decides, so a solver without it (position-based, implicit) skips the check.

use crate::integrators::IntegratorKind;
use crate::model::Model;
use crate::real::Real;

/// Above this ω·dt a run is warned about (physics.md's limit is 2; this leaves a margin).
pub const WARN_OMEGA_DT: f64 = 1.5;
/// The limit of an explicit step, ω·dt < 2: beyond it the run blows up.
pub const LIMIT_OMEGA_DT: f64 = 2.0;
/// The ω·dt a suggested dt aims at (dt = 1.5/ω).
pub const SAFE_OMEGA_DT: f64 = 1.5;

/// Whether `kind` is an explicit integrator, stable only for ω·dt below a limit.
///
/// The stiff solvers (implicit Euler, XPBD) are not: they answer `false` here and skip
/// [`check`].
#[must_use]
pub fn is_explicit(kind: IntegratorKind) -> bool {
    match kind {
        IntegratorKind::Euler
        | IntegratorKind::SymplecticEuler
        | IntegratorKind::Leapfrog
        | IntegratorKind::VelocityVerlet
        | IntegratorKind::Verlet
        | IntegratorKind::Rk4
        | IntegratorKind::Boris
        | IntegratorKind::ReversibleLeapfrog => true,
        IntegratorKind::ImplicitEuler | IntegratorKind::Xpbd => false,
    }
}

/// How a run's largest ω·dt compares with the limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StabilityVerdict {
    /// ω·dt <= 1.5.
    Stable,
    /// 1.5 < ω·dt < 2: stable in theory, with little margin (damping and contacts take it).
    Marginal,
    /// ω·dt >= 2: an explicit step blows up.
    Unstable,
}

/// The stiffest spring of a model at a time step.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityReport {
    /// The spring's index.
    pub spring: usize,
    /// Its ends.
    pub a: u32,
    /// Its other end.
    pub b: u32,
    /// Its stiffness, N/m.
    pub stiffness: f64,
    /// ω = sqrt(k·(w_a + w_b)), rad/s.
    pub omega: f64,
    /// The time step checked, seconds.
    pub dt: f64,
    /// ω·dt.
    pub omega_dt: f64,
    /// The body the spring belongs to, if the model knows it.
    pub body: Option<String>,
}

impl StabilityReport {
    /// Stable, marginal or unstable.
    #[must_use]
    pub fn verdict(&self) -> StabilityVerdict {
        if self.omega_dt >= LIMIT_OMEGA_DT {
            StabilityVerdict::Unstable
        } else if self.omega_dt > WARN_OMEGA_DT {
            StabilityVerdict::Marginal
        } else {
            StabilityVerdict::Stable
        }
    }

    /// A time step with ω·dt = 1.5, seconds.
    #[must_use]
    pub fn stable_dt(&self) -> f64 {
        SAFE_OMEGA_DT / self.omega
    }

    /// Substeps per step of `dt` that bring each substep to ω·dt <= 1.5 (at least 1).
    #[must_use]
    pub fn substeps(&self) -> u64 {
        let n = (self.omega_dt / SAFE_OMEGA_DT).ceil();
        if n.is_finite() && n >= 1.0 {
            n.min(u64::MAX as f64) as u64
        } else {
            1
        }
    }

    /// The spring in words: `spring 12 (particles 3–4, body 'rope0', k = 400 N/m)`.
    #[must_use]
    pub fn spring_name(&self) -> String {
        let body = self
            .body
            .as_ref()
            .map(|b| format!(", body '{b}'"))
            .unwrap_or_default();
        format!(
            "spring {} (particles {}–{}{body}, k = {} N/m)",
            self.spring, self.a, self.b, self.stiffness
        )
    }

    /// What to do about it: the dt that would be stable and the substeps per step.
    #[must_use]
    pub fn advice(&self) -> String {
        format!(
            "an explicit step needs ω·dt < {LIMIT_OMEGA_DT}: use dt <= {:.3e} s (ω·dt = {SAFE_OMEGA_DT}), \
             i.e. {} substeps per step of {} s, or a softer spring",
            self.stable_dt(),
            self.substeps(),
            self.dt
        )
    }
}

impl std::fmt::Display for StabilityReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "largest ω·dt = {:.3} (ω = {:.4e} rad/s, dt = {} s) at {}",
            self.omega_dt,
            self.omega,
            self.dt,
            self.spring_name()
        )
    }
}

/// The spring with the largest ω·dt at step `dt`, if any spring can vibrate (both ends
/// pinned: ω = 0). Ties go to the lowest index.
#[must_use]
pub fn stiffest_spring<R: Real>(model: &Model<R>, dt: f64) -> Option<StabilityReport> {
    let sp = &model.springs;
    let w = &model.inv_mass;
    let mut best: Option<(usize, f64)> = None;
    for s in 0..sp.len() {
        let k = sp.stiffness[s].as_f64();
        let wsum = w[sp.a[s] as usize].as_f64() + w[sp.b[s] as usize].as_f64();
        let omega2 = k * wsum;
        if omega2 > 0.0 && best.is_none_or(|(_, o)| omega2 > o) {
            best = Some((s, omega2));
        }
    }
    let (s, omega2) = best?;
    let omega = omega2.sqrt();
    let body = model
        .bodies
        .iter()
        .find(|b| b.springs.contains(&s))
        .map(|b| b.name.clone());
    Some(StabilityReport {
        spring: s,
        a: sp.a[s],
        b: sp.b[s],
        stiffness: sp.stiffness[s].as_f64(),
        omega,
        dt,
        omega_dt: omega * dt,
        body,
    })
}

/// The stability check of a run with `kind` at step `dt`: the stiffest spring, or `None`
/// when `kind` is not explicit (it has no ω·dt limit) or no spring can vibrate.
#[must_use]
pub fn check<R: Real>(model: &Model<R>, kind: IntegratorKind, dt: f64) -> Option<StabilityReport> {
    if is_explicit(kind) {
        stiffest_spring(model, dt)
    } else {
        None
    }
}
