//! Energy (physics.md §7): kinetic, each potential term, total, dissipated, put in; and a
//! check that flags a run whose energy grows although nothing adds energy.

mod snapshot;

/// The energy of a world at one time, joules.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyReport {
    /// Time, seconds.
    pub t: f64,
    /// ½·Σ m|v|² over the particles that move (whole-step velocities).
    pub kinetic: f64,
    /// Each potential term by force name (`gravity`, `spring`), in the order forces were added.
    pub potential: Vec<(String, f64)>,
    /// Kinetic plus all potential terms.
    pub total: f64,
    /// Energy removed so far (physics.md §7): by velocity damping, drag and air drag,
    /// spring damping, contacts (restitution and friction), attachments, rigid clusters,
    /// plastic flow and broken springs, XPBD's projection, and implicit Euler's numerical
    /// damping (its own loss; a gain is counted in `injected`).
    pub dissipated: f64,
    /// Energy put in so far (physics.md §7): by the input power of forces that do work from
    /// outside (control forces, wind, time-dependent fields), impulses, teleports and
    /// position or velocity edits (`set_positions`, `set_velocities`), explosions, and
    /// moving colliders.
    pub injected: f64,
}

impl EnergyReport {
    /// total + dissipated − injected: constant for an exact integration.
    #[must_use]
    pub fn balance(&self) -> f64 {
        self.total + self.dissipated - self.injected
    }

    /// The potential term called `name`, if any.
    #[must_use]
    pub fn potential_term(&self, name: &str) -> Option<f64> {
        self.potential
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, e)| *e)
    }
}

/// A run's energy grew although nothing added energy.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergyGrowth {
    /// When it was first seen, seconds.
    pub t: f64,
    /// By how much total + dissipated exceeded its start, joules.
    pub growth: f64,
    /// That growth relative to the energy scale of the run.
    pub relative: f64,
}

impl std::fmt::Display for EnergyGrowth {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "energy grew by {:.3e} J ({:.2}% of the run's energy scale) by t = {:.4} s although nothing adds energy: \
             the integrator or dt is wrong for this scene (forward Euler always gains energy; symplectic methods need ω·dt < 2)",
            self.growth,
            100.0 * self.relative,
            self.t
        )
    }
}

/// Watches a sequence of energy reports for growth.
///
/// The scale is origin-free: the largest kinetic energy and the largest change of any
/// potential term seen so far (a cloth hung 100 m up is not 100 times less sensitive).
#[derive(Clone, Debug)]
pub struct EnergyMonitor {
    /// Relative growth that counts as growth (default 0.02).
    pub tolerance: f64,
    start: Option<EnergyReport>,
    scale: f64,
    first_growth: Option<EnergyGrowth>,
}

impl Default for EnergyMonitor {
    fn default() -> Self {
        Self::new(0.02)
    }
}

impl EnergyMonitor {
    /// A monitor that flags relative growth above `tolerance`.
    #[must_use]
    pub fn new(tolerance: f64) -> Self {
        Self {
            tolerance,
            start: None,
            scale: 0.0,
            first_growth: None,
        }
    }

    /// Takes the next report; returns the growth the first time it exceeds the tolerance.
    pub fn observe(&mut self, r: &EnergyReport) -> Option<EnergyGrowth> {
        let Some(start) = &self.start else {
            self.scale = r.kinetic.abs();
            self.start = Some(r.clone());
            return None;
        };
        let mut scale = self.scale.max(r.kinetic.abs());
        for (name, e) in &r.potential {
            if let Some(e0) = start.potential_term(name) {
                scale = scale.max((e - e0).abs());
            }
        }
        self.scale = scale;
        let growth = (r.total + r.dissipated) - (start.total + start.dissipated);
        let floor = 1e-12 * start.total.abs().max(f64::MIN_POSITIVE);
        let relative = growth / scale.max(floor);
        if self.first_growth.is_none() && growth > 0.0 && relative > self.tolerance {
            let g = EnergyGrowth {
                t: r.t,
                growth,
                relative,
            };
            self.first_growth = Some(g.clone());
            return Some(g);
        }
        None
    }

    /// The first growth seen, if any.
    #[must_use]
    pub fn growth(&self) -> Option<&EnergyGrowth> {
        self.first_growth.as_ref()
    }
}

/// When a run counts as diverged although every number is still finite (`World` stops it
/// with `Error::Runaway`).
///
/// - Energy: total + dissipated grew by more than `energy_factor` times the starting energy
///   scale while nothing puts energy in (`World::adds_energy` is false). The scale is the
///   largest of the starting kinetic energy, |total| and each |potential term|, and at least
///   `energy_floor_per_kg` times the moving mass (so a scene starting at rest does not trip).
/// - Distance: a particle farther from the centre of the starting bounding box (particles
///   and bounded colliders) than `distance_factor` times its size (at least 1 m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunawayCheck {
    /// Growth, in starting energy scales, that counts as runaway (default 1e3).
    pub energy_factor: f64,
    /// Smallest energy scale per kilogram of moving mass, J/kg (default 1).
    pub energy_floor_per_kg: f64,
    /// Distance, in sizes of the starting bounding box, that counts as runaway (default 1e6).
    pub distance_factor: f64,
    /// Steps between checks, after one at the first step (default 64; each costs an energy
    /// evaluation).
    pub interval: u64,
}

impl Default for RunawayCheck {
    fn default() -> Self {
        Self {
            energy_factor: 1e3,
            energy_floor_per_kg: 1.0,
            distance_factor: 1e6,
            interval: 64,
        }
    }
}

impl RunawayCheck {
    /// Checks the ranges.
    pub fn validate(&self) -> crate::Result<()> {
        crate::error::positive("runaway check energy_factor", self.energy_factor)?;
        crate::error::non_negative(
            "runaway check energy_floor_per_kg",
            self.energy_floor_per_kg,
        )?;
        crate::error::positive("runaway check distance_factor", self.distance_factor)?;
        if self.interval == 0 {
            return Err(crate::Error::InvalidParameter {
                what: "runaway check interval".into(),
                message: "must be at least 1 step".into(),
            });
        }
        Ok(())
    }
}
