//! Drag as a force (physics.md §3): f = −b·v (linear) − c·|v|·v (quadratic).

use super::{Force, ForceContext};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3};

/// Linear and quadratic drag on every particle.
#[derive(Clone, Debug, PartialEq)]
pub struct Drag {
    /// Linear coefficient b, N·s/m.
    pub linear: f64,
    /// Quadratic coefficient c, N·s²/m².
    pub quadratic: f64,
}

impl Drag {
    /// Drag f = −linear·v − quadratic·|v|·v.
    #[must_use]
    pub fn new(linear: f64, quadratic: f64) -> Self {
        Self { linear, quadratic }
    }
}

impl<R: Real> Force<R> for Drag {
    fn name(&self) -> &str {
        "drag"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let (b, c) = (R::lit(self.linear), R::lit(self.quadratic));
        let v = ctx.v;
        parallel::for_each(f, |i, fi| {
            let vi = v[i];
            *fi -= vi * (b + c * vi.length());
        });
    }

    fn dissipation(&self, ctx: &ForceContext<R>) -> f64 {
        let m = ctx.model;
        parallel::sum(ctx.v.len(), |i| {
            if m.inv_mass[i] == R::zero() {
                return 0.0;
            }
            let s = ctx.v[i].length().as_f64();
            self.linear * s * s + self.quadratic * s * s * s
        })
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
