//! [`StepSettings`]: everything a step depends on besides the model, the state, the forces
//! and the integrator, with one set of defaults. The scene file's `[simulation]` table, the
//! command line (`sprung run`, `sprung bench`) and Python all start from these defaults.

use super::World;
use crate::damping::VelocityDamping;
use crate::energy::RunawayCheck;
use crate::error::{Result, positive};
use crate::integrators::{SolverReport, SolverSettings};
use crate::real::Real;

/// How a [`World`] steps. `StepSettings::default()` is what a world has unless told
/// otherwise; [`World::with_settings`] takes them all at once, [`World::settings`] gives
/// them back.
///
/// Which settings give the benchmark's speed (`sprung bench cloth`, docs/performance.md):
/// `fused: true` with symplectic Euler or Euler, and `energy_tracking: false`; with the
/// energy books on, the fused pass sums them too, at a small cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSettings {
    /// The fixed step, seconds (> 0). Default 1e-3.
    pub dt: f64,
    /// Velocity damping applied every step (physics.md §3). Default none.
    pub damping: VelocityDamping,
    /// Whether the energy account is kept: the dissipated and injected books, and with them
    /// the runaway check. Off, a step does nothing but move particles (the benchmark's
    /// setting); `World::energy` still reports kinetic and potential energy. Default on.
    pub energy_tracking: bool,
    /// Whether symplectic Euler and Euler sum the springs and update each chunk of
    /// particles in one pass (the fused step). Both paths give the same bits; off is for
    /// checking that and for measuring what fusion saves. Default on.
    pub fused: bool,
    /// The runaway check (finite but runaway growth of energy or extent stops as an error);
    /// `None` turns it off. It runs only while energy tracking is on. Default on, with
    /// `RunawayCheck::default()`.
    pub runaway: Option<RunawayCheck>,
    /// The linear solve of implicit Euler (ignored by the other integrators). Default
    /// `SolverSettings::default()`.
    pub solver: SolverSettings,
}

/// The fixed step of `StepSettings::default()`, seconds.
pub const DEFAULT_DT: f64 = 1e-3;

impl Default for StepSettings {
    fn default() -> Self {
        Self {
            dt: DEFAULT_DT,
            damping: VelocityDamping::None,
            energy_tracking: true,
            fused: true,
            runaway: Some(RunawayCheck::default()),
            solver: SolverSettings::default(),
        }
    }
}

impl StepSettings {
    /// The defaults with step `dt`.
    #[must_use]
    pub fn with_dt(dt: f64) -> Self {
        Self {
            dt,
            ..Self::default()
        }
    }

    /// Checks every field: a positive finite dt, a valid damping, runaway check and solve.
    pub fn validate(&self) -> Result<()> {
        positive("dt", self.dt)?;
        self.damping.validate()?;
        if let Some(c) = &self.runaway {
            c.validate()?;
        }
        self.solver.validate()
    }
}

impl<R: Real> World<R> {
    /// The settings the world steps with now.
    #[must_use]
    pub fn settings(&self) -> StepSettings {
        StepSettings {
            dt: self.dt,
            damping: self.damping,
            energy_tracking: self.track_energy,
            fused: self.fused,
            runaway: self.runaway_check().copied(),
            solver: self.solver,
        }
    }

    /// Applies `s` (checked first: nothing changes on an error), keeping positions and
    /// whole-step velocities.
    pub fn set_settings(&mut self, s: StepSettings) -> Result<()> {
        s.validate()?;
        if s.dt != self.dt {
            self.set_dt(s.dt)?;
        }
        self.set_damping(s.damping)?;
        self.set_fused_step(s.fused);
        if s.energy_tracking != self.track_energy {
            self.set_energy_tracking(s.energy_tracking);
        }
        if s.runaway != self.runaway_check().copied() {
            self.set_runaway_check(s.runaway)?;
        }
        self.set_solver_settings(s.solver)
    }

    /// Sets the tolerance (relative residual) and iteration cap of the linear solve of
    /// implicit Euler; kept when the integrator changes. Errors for a tolerance outside
    /// (0, 1) or a cap of 0.
    pub fn set_solver_settings(&mut self, settings: SolverSettings) -> Result<()> {
        settings.validate()?;
        self.solver = settings;
        self.integrator.set_solver(settings);
        Ok(())
    }

    /// The linear solve's settings (implicit Euler).
    #[must_use]
    pub fn solver_settings(&self) -> SolverSettings {
        self.solver
    }

    /// What the last step's linear solve did (iterations, relative residual), for an
    /// integrator that solves one (implicit Euler); `None` for the others.
    #[must_use]
    pub fn solver_report(&self) -> Option<SolverReport> {
        self.integrator.solver_report()
    }
}
