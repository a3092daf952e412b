//! Energy (physics.md §7): kinetic, each potential term, total, dissipated, put in; and a
//! check that flags a run whose energy grows although nothing adds energy.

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
    /// Energy removed so far by velocity damping, drag and spring damping (>= 0).
    pub dissipated: f64,
    /// Energy put in so far by control forces, impulses and teleports.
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
