//! summary.json and the table printed at the end of a run.

use crate::sim::Recording;
use serde::Serialize;

/// What summary.json holds.
#[derive(Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Integrator name.
    pub integrator: String,
    /// `f32` or `f64`.
    pub precision: String,
    /// Step, seconds.
    pub dt: f64,
    /// Steps run.
    pub steps: u64,
    /// Simulated time reached, seconds.
    pub simulated_seconds: f64,
    /// Frames recorded.
    pub frames: usize,
    /// Particles.
    pub particles: usize,
    /// Springs.
    pub springs: usize,
    /// Threads in the pool.
    pub threads: usize,
    /// Wall time spent stepping, seconds.
    pub wall_seconds: f64,
    /// Steps per wall second.
    pub steps_per_second: f64,
    /// Relative drift of total + dissipated − injected from start to end.
    pub energy_drift: f64,
    /// Largest relative error of that balance during the run.
    pub max_energy_error: f64,
    /// Joules: the energy scale the relative figures use.
    pub energy_scale: f64,
    /// A warning when the energy grew although nothing adds energy.
    pub energy_warning: Option<String>,
    /// `ok`; `unstable` when the run blew up or ran away; `interrupted` when a signal
    /// stopped it (the frames so far are written).
    pub status: String,
    /// The signal that stopped the run (`SIGINT`, `SIGTERM`), if one did.
    pub signal: Option<String>,
    /// Why it stopped early.
    pub error: Option<String>,
    /// How far the run came back from its start after `--reverse-at` reversed it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reversal: Option<crate::commands::run::Reversal>,
}

impl Summary {
    /// The summary of a recording.
    pub fn new(
        scene: &str,
        integrator: &str,
        precision: &str,
        dt: f64,
        springs: usize,
        rec: &Recording,
    ) -> Self {
        let stats = rec.energy_stats();
        Self {
            scene: scene.to_string(),
            integrator: integrator.to_string(),
            precision: precision.to_string(),
            dt,
            steps: rec.steps,
            simulated_seconds: rec.t.last().copied().unwrap_or(0.0),
            frames: rec.frames(),
            particles: rec.n,
            springs,
            threads: rayon::current_num_threads(),
            wall_seconds: rec.wall_seconds,
            steps_per_second: if rec.wall_seconds > 0.0 {
                rec.steps as f64 / rec.wall_seconds
            } else {
                0.0
            },
            energy_drift: stats.drift,
            max_energy_error: stats.max_error,
            energy_scale: stats.scale,
            energy_warning: rec.growth.as_ref().map(|g| g.to_string()),
            status: if rec.error.is_some() {
                "unstable".into()
            } else if rec.interrupted.is_some() {
                "interrupted".into()
            } else {
                "ok".into()
            },
            signal: rec
                .interrupted
                .map(|s| crate::interrupt::name(s).to_string()),
            error: rec.error.clone().or_else(|| {
                rec.interrupted.map(|s| {
                    format!(
                        "interrupted by {} at step {} (t = {} s); the frames recorded so far are written",
                        crate::interrupt::name(s),
                        rec.steps,
                        sprung::error::seconds(rec.t.last().copied().unwrap_or(0.0))
                    )
                })
            }),
            reversal: crate::commands::run::Reversal::of(rec),
        }
    }

    /// A short table for the terminal.
    pub fn table(&self) -> String {
        let rows = [
            ("scene", self.scene.clone()),
            (
                "integrator",
                format!("{} ({})", self.integrator, self.precision),
            ),
            (
                "particles / springs",
                format!("{} / {}", self.particles, self.springs),
            ),
            (
                "steps",
                format!(
                    "{} x dt = {} s -> t = {:.4} s",
                    self.steps, self.dt, self.simulated_seconds
                ),
            ),
            ("frames", self.frames.to_string()),
            (
                "wall time",
                format!(
                    "{:.3} s ({:.0} steps/s, {} threads)",
                    self.wall_seconds, self.steps_per_second, self.threads
                ),
            ),
            (
                "energy drift",
                format!(
                    "{:+.3e} (max error {:.3e}, scale {:.3e} J)",
                    self.energy_drift, self.max_energy_error, self.energy_scale
                ),
            ),
            ("status", self.status.clone()),
        ];
        let mut s = String::new();
        for (k, v) in rows {
            s.push_str(&format!("  {k:<20} {v}\n"));
        }
        if let Some(r) = &self.reversal {
            s.push_str(&r.row());
        }
        if let Some(w) = &self.energy_warning {
            s.push_str(&format!("  warning: {w}\n"));
        }
        if let Some(e) = &self.error {
            s.push_str(&format!("  error: {e}\n"));
        }
        s
    }
}
