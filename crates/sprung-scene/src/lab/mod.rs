//! The integrator laboratory (`sprung lab`, `sprung.lab` in Python): for each integrator on
//! one scene, measured rather than quoted,
//!
//! - the **observed order** of convergence: the phase-space error sqrt(|Δx|² + |Δv|²/ω²)
//!   (ω of the stiffest spring; T in place of 1/ω without springs), the largest over up to
//!   64 times in (0, T], for four steps dt, dt/2, dt/4, dt/8, against the scene's closed form ([`Analytic`]) where it
//!   has one, else against RK4 at dt/32; the order is log₂ of the ratio of the last two
//!   errors that stand clear of rounding (physics.md §2.10);
//! - the **energy drift** per simulated second at the finest step: (E(T) − E(0))/(scale·T),
//!   E the balance total + dissipated − injected (physics.md §7.5) less what implicit Euler
//!   books as its own numerical loss (so that its drift shows), scale the larger of |E(0)|
//!   and the largest kinetic energy seen, with the relative error's curve for plotting;
//! - the **reversibility error**: from the end of that run, `World::reverse` and as many
//!   steps back, the largest distance of a particle from its start (physics.md §2.10, §2.13);
//! - the **largest stable dt**, found by bisection on blow-up (the step fails, runs away, or
//!   the energy error exceeds 10⁴ times the energy scale within [`LabSettings::trial_steps`]
//!   steps), beside the prediction of the stiffest spring (stability.rs): ω·dt < 2 for the
//!   symplectic methods, 2√2 for RK4, none for forward Euler (unstable at every dt on an
//!   oscillator) and the implicit solvers.
//!
//! Every run is in f64, whatever the scene's precision, so that the orders are not lost to
//! rounding. The lab lives in the scene crate because it needs the scene's closed forms and
//! builds worlds from scenes, and both the command line and Python already depend on it.

mod measure;

use crate::{Analytic, Scene};
use sprung::{IntegratorKind, World};

pub use measure::{Blowup, stable_dt};

/// What to measure.
#[derive(Clone, Debug)]
pub struct LabSettings {
    /// The integrators, in the order of the table.
    pub integrators: Vec<IntegratorKind>,
    /// The end time T of the convergence runs, seconds (default: the scene's duration).
    pub duration: Option<f64>,
    /// Steps of each trial run of the stability bisection.
    pub trial_steps: u64,
    /// Sample times of the errors and the energy curve (at most 64).
    pub energy_samples: usize,
}

impl Default for LabSettings {
    fn default() -> Self {
        Self {
            integrators: default_integrators(),
            duration: None,
            trial_steps: 2000,
            energy_samples: 64,
        }
    }
}

/// Every integrator but XPBD (whose springs are constraints: another model, not another
/// step of the same one).
#[must_use]
pub fn default_integrators() -> Vec<IntegratorKind> {
    IntegratorKind::ALL
        .into_iter()
        .filter(|k| *k != IntegratorKind::Xpbd)
        .collect()
}

/// Integrator names, comma-separated, or an error naming the bad one and listing the
/// allowed ones.
pub fn parse_integrators(names: &str) -> Result<Vec<IntegratorKind>, String> {
    let kinds: Vec<IntegratorKind> = names
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|n| IntegratorKind::from_name(n).map_err(|e| e.to_string()))
        .collect::<Result<_, _>>()?;
    if kinds.is_empty() {
        return Err(format!(
            "name at least one integrator; expected some of: {}",
            IntegratorKind::names().join(", ")
        ));
    }
    Ok(kinds)
}

/// One integrator's measurements.
#[derive(Clone, Debug)]
pub struct LabRow {
    /// The integrator.
    pub integrator: IntegratorKind,
    /// Its order in theory (physics.md §2.2).
    pub expected_order: u32,
    /// The steps and the position errors at T (NaN where the run blew up).
    pub errors: Vec<(f64, f64)>,
    /// The observed order (NaN when no two errors stand clear of rounding).
    pub observed_order: f64,
    /// Relative energy drift per simulated second at the finest step (1/s).
    pub energy_drift_per_second: f64,
    /// (t, (E(t) − E(0))/scale) along the finest run.
    pub energy_curve: Vec<(f64, f64)>,
    /// Largest distance from the start after N steps forward and N back, metres.
    pub reversibility_error: f64,
    /// N of the reversibility run.
    pub reversal_steps: u64,
    /// The largest stable dt found by bisection, seconds; `None` when nothing blew up up to
    /// [`LabReport::dt_cap`].
    pub stable_dt: Option<f64>,
    /// The prediction of the stiffest spring's ω (stability.rs), seconds; `None` where the
    /// method has none (forward Euler, implicit solvers) or the scene has no spring.
    pub predicted_dt: Option<f64>,
    /// Why a measurement is missing (a run that blew up), if one is.
    pub note: Option<String>,
}

/// The whole lab.
#[derive(Clone, Debug)]
pub struct LabReport {
    /// Scene name.
    pub scene: String,
    /// End time T of the convergence runs, seconds.
    pub duration: f64,
    /// The coarsest step of the ladder, seconds.
    pub dt: f64,
    /// What the errors are measured against: `closed form` or `rk4 at dt = …`.
    pub reference: String,
    /// The stiffest spring's ω, rad/s, if there is a spring.
    pub omega_max: Option<f64>,
    /// The largest dt the bisection tried, seconds.
    pub dt_cap: f64,
    /// One row per integrator, in the order asked.
    pub rows: Vec<LabRow>,
}

/// How far a lab has come: `(done, total)` units of work and what it is doing.
pub type Progress<'a> = &'a mut dyn FnMut(u64, u64, &str);

/// Builds the worlds of a lab: f64, with the integrator and step asked for.
pub trait WorldSource {
    /// A new world at the start state.
    fn world(&self) -> Result<World<f64>, String>;
    /// The closed-form solution, if any.
    fn analytic(&self) -> Option<Analytic>;
    /// The scene's name.
    fn name(&self) -> String;
    /// The scene's duration, seconds.
    fn duration(&self) -> f64;
}

impl WorldSource for Scene {
    fn world(&self) -> Result<World<f64>, String> {
        self.build::<f64>().map_err(|e| e.to_string())
    }
    fn analytic(&self) -> Option<Analytic> {
        Scene::analytic(self)
    }
    fn name(&self) -> String {
        self.name.clone()
    }
    fn duration(&self) -> f64 {
        self.simulation.steps as f64 * self.simulation.dt
    }
}

/// Runs the lab on `source` (a scene). Errors for a scene that does not build or a bad
/// duration; a run that blows up is a row with a note, not an error.
pub fn run_lab(
    source: &dyn WorldSource,
    settings: &LabSettings,
    progress: Progress,
) -> Result<LabReport, String> {
    if settings.integrators.is_empty() {
        return Err(format!(
            "name at least one integrator; expected some of: {}",
            IntegratorKind::names().join(", ")
        ));
    }
    let mut base = source.world()?;
    let scene_dt = base.dt();
    let t_req = settings.duration.unwrap_or_else(|| source.duration());
    if !(t_req.is_finite() && t_req > 0.0) {
        return Err(format!(
            "the lab's duration must be a positive number of seconds, got {t_req}"
        ));
    }
    let omega_max = sprung::stiffest_spring(base.model(), scene_dt).map(|r| r.omega);
    // The coarsest step: 8 times the scene's, at most ω·dt = 0.4 (inside every method's
    // asymptotic range), and at most T.
    let mut dt0 = 8.0 * scene_dt;
    if let Some(w) = omega_max {
        dt0 = dt0.min(0.4 / w);
    }
    dt0 = dt0.min(t_req);
    let coarse_steps = (t_req / dt0).round().max(1.0) as u64;
    let duration = coarse_steps as f64 * dt0;
    let ladder: Vec<f64> = (0..4).map(|k| dt0 / f64::from(1u32 << k)).collect();
    let fine_steps = coarse_steps * 8;
    let analytic = source.analytic();
    // Velocity errors weigh as position errors over 1/ω (or T without springs).
    let tau = omega_max.map_or(duration, |w| 1.0 / w);
    // The errors are the largest over these times (in coarse steps), not at T alone: at
    // special times (an oscillator's whole periods) a method's leading error can vanish.
    let count = settings.energy_samples.clamp(1, 64) as u64;
    let count = count.min(coarse_steps);
    let samples: Vec<u64> = (1..=count).map(|j| j * coarse_steps / count).collect();
    let (reference, ref_x) = match &analytic {
        Some(a) => (
            "closed form".to_string(),
            measure::closed_form(&mut base, a, samples, dt0, tau),
        ),
        None => {
            let dt_ref = dt0 / 32.0;
            let x = measure::reference_run(source, samples, dt0, 32, tau)?;
            (format!("rk4 at dt = {dt_ref:.4e} s"), x)
        }
    };
    let dt_cap = (source.duration().max(duration)).max(scene_dt * 1024.0);
    let n = settings.integrators.len() as u64;
    // Work units: the convergence runs (15 coarse-step equivalents each, in fine steps),
    // the reversal (8), the bisection (counted as 1 unit per trial, scaled).
    let per = 15 * coarse_steps + 8 * coarse_steps + 1;
    let total = n * per;
    let mut rows = Vec::new();
    for (k, &kind) in settings.integrators.iter().enumerate() {
        let done = k as u64 * per;
        progress(done, total, kind.name());
        let row = measure::row(
            source,
            kind,
            &ladder,
            &ref_x,
            omega_max,
            dt_cap,
            settings,
            fine_steps,
            &mut |d| progress(done + d.min(per), total, kind.name()),
        )?;
        rows.push(row);
    }
    progress(total, total, "done");
    Ok(LabReport {
        scene: source.name(),
        duration,
        dt: dt0,
        reference,
        omega_max,
        dt_cap,
        rows,
    })
}

impl LabReport {
    /// The table for the terminal.
    #[must_use]
    pub fn table(&self) -> String {
        let mut s = format!(
            "lab: {} — T = {} s, dt = {:.4e} s / 2^k (k = 0..3), errors against the {}\n",
            self.scene, self.duration, self.dt, self.reference
        );
        s.push_str(&format!(
            "  {:<20} {:>6} {:>9} {:>14} {:>13} {:>12} {:>12}\n",
            "integrator",
            "order",
            "observed",
            "drift (1/s)",
            "reversal (m)",
            "stable dt",
            "predicted"
        ));
        for r in &self.rows {
            let stable = r
                .stable_dt
                .map_or(format!("> {:.3e}", self.dt_cap), |d| format!("{d:.4e}"));
            let predicted = r
                .predicted_dt
                .map_or("-".to_string(), |d| format!("{d:.4e}"));
            let num = |x: f64, f: &dyn Fn(f64) -> String| {
                if x.is_finite() { f(x) } else { "-".to_string() }
            };
            s.push_str(&format!(
                "  {:<20} {:>6} {:>9} {:>14} {:>13} {:>12} {:>12}\n",
                r.integrator.name(),
                r.expected_order,
                num(r.observed_order, &|x| format!("{x:.3}")),
                num(r.energy_drift_per_second, &|x| format!("{x:+.3e}")),
                num(r.reversibility_error, &|x| format!("{x:.3e}")),
                stable,
                predicted
            ));
            if let Some(note) = &r.note {
                s.push_str(&format!("    note: {note}\n"));
            }
        }
        s
    }
}
