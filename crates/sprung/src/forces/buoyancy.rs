//! Buoyancy (Archimedes, physics.md §4): a fluid fills the half-space below a surface at
//! height h, measured along "up" = −g/|g|. A particle of radius r whose lowest point lies a
//! depth s_raw = h − (y − r) below the surface (y = p·up) has the submerged depth
//! s = clamp(s_raw, 0, 2r) and gets f = ρ_f·V_sub·|g|·up, V_sub = π·s²·(3r − s)/3 (a spherical
//! cap; half the full force when half submerged). Optional linear fluid drag while
//! submerged, scaled by the submerged fraction: f = −b·(V_sub/V)·v.
//!
//! Potential energy (a particle whose centre moves along up by dy changes s_raw by −dy).
//! With U = 0 out of the water, F = −dU/dy = ρ_f·|g|·V_sub(s) needs dU/ds_raw = ρ_f·|g|·V_sub, so
//!   U = ρ_f·|g|·∫₀^{s_raw} V_sub(σ) dσ.
//! For 0 <= s <= 2r: ∫₀^s π(3rσ² − σ³)/3 dσ = π(r·s³ − s⁴/4)/3 = π·s³·(4r − s)/12.
//! At s = 2r this is 4π·r⁴/3, and below that the integrand is the whole volume V = 4π·r³/3:
//!   U = ρ_f·|g|·(4π·r⁴/3 + V·(s_raw − 2r)) for s_raw > 2r.
//! U grows with depth: the fluid pushes a sunk particle up.

use super::{Force, ForceContext};
use crate::error::{Error, Result, finite3, non_negative};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3, to_f64, vec3_from};

use std::f64::consts::PI;

/// A fluid half-space pushing particles up.
#[derive(Clone, Debug, PartialEq)]
pub struct Buoyancy {
    /// Height h of the surface along −g, metres (y = 0 by default: water below y = 0).
    pub surface: f64,
    /// Fluid density ρ_f, kg/m³ (water 1000).
    pub density: f64,
    /// Gravity g, m/s² (its direction says which way is up; the same g as the gravity force).
    pub g: [f64; 3],
    /// Linear fluid drag b at full submersion, N·s/m (>= 0; scaled by V_sub/V).
    pub drag: f64,
}

impl Buoyancy {
    /// Water (1000 kg/m³) below y = `surface` under Earth's gravity, no drag.
    #[must_use]
    pub fn water(surface: f64) -> Self {
        Self {
            surface,
            density: 1000.0,
            g: [0.0, -9.81, 0.0],
            drag: 0.0,
        }
    }

    /// Checks the numbers; g must be non-zero.
    pub fn validate(&self) -> Result<()> {
        if !self.surface.is_finite() {
            return Err(Error::invalid(
                "buoyancy surface",
                format!("must be finite, got {}", self.surface),
            ));
        }
        non_negative("buoyancy density", self.density)?;
        non_negative("buoyancy drag", self.drag)?;
        finite3("buoyancy g", self.g)?;
        if self.g == [0.0; 3] {
            return Err(Error::invalid(
                "buoyancy g",
                "must be non-zero (it says which way is up)",
            ));
        }
        Ok(())
    }

    /// |g| and the unit vector up = −g/|g|.
    fn up(&self) -> (f64, [f64; 3]) {
        let g = (self.g[0] * self.g[0] + self.g[1] * self.g[1] + self.g[2] * self.g[2]).sqrt();
        (g, self.g.map(|c| -c / g))
    }

    /// Unclamped depth of the particle's lowest point below the surface, metres.
    fn depth(&self, up: [f64; 3], p: [f64; 3], r: f64) -> f64 {
        self.surface - (up[0] * p[0] + up[1] * p[1] + up[2] * p[2] - r)
    }

    /// Submerged volume V_sub of a sphere of radius `r` whose lowest point is `s_raw` deep, m³.
    #[must_use]
    pub fn submerged_volume(r: f64, s_raw: f64) -> f64 {
        let s = s_raw.clamp(0.0, 2.0 * r);
        PI * s * s * (3.0 * r - s) / 3.0
    }

    /// ∫₀^{s_raw} V_sub dσ (the derivation is at the top of this file), m⁴.
    fn volume_integral(r: f64, s_raw: f64) -> f64 {
        if s_raw <= 0.0 {
            0.0
        } else if s_raw <= 2.0 * r {
            PI * s_raw.powi(3) * (4.0 * r - s_raw) / 12.0
        } else {
            4.0 * PI * r.powi(4) / 3.0 + 4.0 * PI * r.powi(3) / 3.0 * (s_raw - 2.0 * r)
        }
    }
}

impl<R: Real> Force<R> for Buoyancy {
    fn name(&self) -> &str {
        "buoyancy"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let (g, up) = self.up();
        let up_r = vec3_from::<R>(up);
        let (radius, x, v) = (&ctx.model.radius, ctx.x, ctx.v);
        parallel::for_each(f, |i, fi| {
            let r = radius[i].as_f64();
            if r == 0.0 {
                return;
            }
            let s_raw = self.depth(up, to_f64::<R>(x[i]), r);
            if s_raw <= 0.0 {
                return;
            }
            let vol = Self::submerged_volume(r, s_raw);
            *fi += up_r * R::lit(self.density * vol * g);
            if self.drag > 0.0 {
                let fraction = vol / (4.0 * PI * r * r * r / 3.0);
                *fi -= v[i] * R::lit(self.drag * fraction);
            }
        });
    }

    fn potential_energy(&self, ctx: &ForceContext<R>) -> Option<f64> {
        let (g, up) = self.up();
        let m = ctx.model;
        Some(parallel::sum(ctx.x.len(), |i| {
            let r = m.radius[i].as_f64();
            if m.inv_mass[i] == R::zero() || r == 0.0 {
                return 0.0;
            }
            let s_raw = self.depth(up, to_f64::<R>(ctx.x[i]), r);
            self.density * g * Self::volume_integral(r, s_raw)
        }))
    }

    fn dissipation(&self, ctx: &ForceContext<R>) -> f64 {
        if self.drag == 0.0 {
            return 0.0;
        }
        let (_, up) = self.up();
        let m = ctx.model;
        parallel::sum(ctx.x.len(), |i| {
            let r = m.radius[i].as_f64();
            if m.inv_mass[i] == R::zero() || r == 0.0 {
                return 0.0;
            }
            let vol = Self::submerged_volume(r, self.depth(up, to_f64::<R>(ctx.x[i]), r));
            let fraction = vol / (4.0 * PI * r * r * r / 3.0);
            self.drag * fraction * ctx.v[i].length_squared().as_f64()
        })
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
