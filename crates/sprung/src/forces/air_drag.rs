//! Quadratic air drag per particle (physics.md §3, the quadratic form with its physical
//! coefficient): f = −½·ρ·C_d·A·|v|·v, with A the particle's cross-section.

use super::{Force, ForceContext};
use crate::error::{Result, non_negative};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};

/// Quadratic drag in still air with a drag coefficient and an area per particle.
#[derive(Clone, Debug, PartialEq)]
pub struct AirDrag {
    /// Air density ρ, kg/m³ (1.2 at sea level).
    pub density: f64,
    /// Drag coefficient C_d (0.47 for a sphere).
    pub drag_coefficient: f64,
    /// Cross-section A of every particle, m²; `None`: π·r² from `Model::radius`.
    pub area: Option<f64>,
}

impl AirDrag {
    /// Sea-level air density, kg/m³.
    pub const AIR_DENSITY: f64 = 1.2;
    /// Drag coefficient of a sphere.
    pub const SPHERE: f64 = 0.47;

    /// Drag of spheres (A = π r²) in air: ρ = 1.2 kg/m³, C_d = 0.47.
    #[must_use]
    pub fn spheres() -> Self {
        Self {
            density: Self::AIR_DENSITY,
            drag_coefficient: Self::SPHERE,
            area: None,
        }
    }

    /// Checks ρ, C_d and A >= 0.
    pub fn validate(&self) -> Result<()> {
        non_negative("air_drag density", self.density)?;
        non_negative("air_drag drag_coefficient", self.drag_coefficient)?;
        if let Some(a) = self.area {
            non_negative("air_drag area", a)?;
        }
        Ok(())
    }

    /// ½·ρ·C_d·A of a particle of radius `radius`, kg/m.
    fn coefficient<R: Real>(&self, radius: R) -> f64 {
        let r = radius.as_f64();
        let area = self.area.unwrap_or(std::f64::consts::PI * r * r);
        0.5 * self.density * self.drag_coefficient * area
    }
}

impl<R: Real> Force<R> for AirDrag {
    fn name(&self) -> &str {
        "air_drag"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let (radius, v) = (&ctx.model.radius, ctx.v);
        parallel::for_each(f, |i, fi| {
            let c = R::lit(self.coefficient(radius[i]));
            *fi -= v[i] * (c * v[i].length());
        });
    }

    fn dissipation(&self, ctx: &ForceContext<R>) -> f64 {
        let m = ctx.model;
        parallel::sum(ctx.v.len(), |i| {
            if m.inv_mass[i] == R::zero() {
                return 0.0;
            }
            let s = ctx.v[i].length().as_f64();
            self.coefficient(m.radius[i]) * s * s * s
        })
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
