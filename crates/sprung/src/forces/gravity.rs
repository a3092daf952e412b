//! Uniform gravity (physics.md §4): f_i = m_i·g, U = −Σ m_i g·p_i.

use super::{Force, ForceContext, ForceKind};
use crate::parallel;
use crate::real::{Real, Vec3, to_f64, vec3_from};

/// Uniform gravity with acceleration `g` (m/s²), e.g. `[0, -9.81, 0]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Gravity {
    /// Acceleration of gravity, m/s².
    pub g: [f64; 3],
}

impl Gravity {
    /// Gravity with acceleration `g`.
    #[must_use]
    pub fn new(g: [f64; 3]) -> Self {
        Self { g }
    }
    /// Earth's gravity along −y.
    #[must_use]
    pub fn earth() -> Self {
        Self {
            g: [0.0, -9.81, 0.0],
        }
    }
}

impl<R: Real> Force<R> for Gravity {
    fn name(&self) -> &str {
        "gravity"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let g: Vec3<R> = vec3_from::<R>(self.g);
        let mass = &ctx.model.mass;
        parallel::for_each(f, |i, fi| *fi += g * mass[i]);
    }

    /// Uniform: the force set adds g after dividing the other forces by the mass, which is
    /// exact and saves a pass (`accumulate` still adds m·g for callers that use it).
    fn kind(&self) -> ForceKind<'_> {
        ForceKind::Uniform(self)
    }

    fn potential_energy(&self, ctx: &ForceContext<R>) -> Option<f64> {
        let m = &ctx.model;
        // Only particles that move count: a pinned particle's term is a constant.
        Some(parallel::sum(ctx.x.len(), |i| {
            if m.inv_mass[i] == R::zero() {
                return 0.0;
            }
            let p = to_f64::<R>(ctx.x[i]);
            -m.mass[i].as_f64() * (self.g[0] * p[0] + self.g[1] * p[1] + self.g[2] * p[2])
        }))
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
