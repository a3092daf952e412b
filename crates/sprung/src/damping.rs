//! Velocity damping (physics.md §3): the cheap model of all friction.

use crate::error::{Error, Result};

/// Velocity damping per step: `Exact` v ← v·(1 − drag)^dt (loses exactly the fraction
/// `drag` of speed per simulated second, whatever dt), `Linear` v ← v·(1 − dt·drag).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VelocityDamping {
    /// No damping.
    None,
    /// v ← v·(1 − drag)^dt; `drag` in [0, 1).
    Exact(f64),
    /// v ← v·(1 − dt·drag); needs dt·drag <= 1.
    Linear(f64),
}

impl VelocityDamping {
    /// The model names, for scene files.
    pub const MODELS: [&'static str; 2] = ["exact", "linear"];

    /// Damping `drag` (per second) with the model called `model`.
    pub fn from_name(model: &str, drag: f64) -> Result<Self> {
        let d = match model {
            "exact" => VelocityDamping::Exact(drag),
            "linear" => VelocityDamping::Linear(drag),
            _ => {
                return Err(Error::UnknownName {
                    kind: "damping model",
                    name: model.to_string(),
                    allowed: Self::MODELS.to_vec(),
                });
            }
        };
        d.validate()?;
        Ok(d)
    }

    /// Checks the drag value.
    pub fn validate(self) -> Result<()> {
        match self {
            VelocityDamping::None => Ok(()),
            VelocityDamping::Exact(d) if d.is_finite() && (0.0..1.0).contains(&d) => Ok(()),
            VelocityDamping::Exact(d) => Err(Error::invalid(
                "damping drag",
                format!(
                    "the exact model loses the fraction `drag` of speed per second, so drag must be in [0, 1), got {d}"
                ),
            )),
            VelocityDamping::Linear(d) if d.is_finite() && d >= 0.0 => Ok(()),
            VelocityDamping::Linear(d) => Err(Error::invalid(
                "damping drag",
                format!("must be a finite number >= 0, got {d}"),
            )),
        }
    }

    /// The velocity factor c for one step of `dt`.
    #[must_use]
    pub fn factor(self, dt: f64) -> f64 {
        match self {
            VelocityDamping::None => 1.0,
            VelocityDamping::Exact(d) => (1.0 - d).powf(dt),
            VelocityDamping::Linear(d) => (1.0 - dt * d).max(0.0),
        }
    }
}
