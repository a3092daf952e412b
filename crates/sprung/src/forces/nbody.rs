//! N-body gravity (physics.md §4): f_i = Σ_j G m_i m_j (p_j − p_i)/(|p_j − p_i|² + ε²)^{3/2},
//! U = −Σ_{i<j} G m_i m_j / sqrt(r² + ε²); direct O(N²) or Barnes–Hut O(N log N).
//!
//! Every particle attracts and is attracted, pinned ones included (a pinned sun holds its
//! planets; its own acceleration is zero). Pairs of two pinned particles add a constant to U.
//! With Barnes–Hut the potential energy is summed directly (exactly) up to
//! [`DIRECT_POTENTIAL_MAX`](super::DIRECT_POTENTIAL_MAX) bodies, and with the tree (same θ) above.

use super::pairwise::{Pairwise, check_softening};
use super::{Force, ForceContext, NBodyMethod};
use crate::error::{Result, positive};
use crate::real::{Real, Vec3};

/// Parameters of n-body gravity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NBodyParams {
    /// Gravitational constant G, m³/(kg·s²).
    pub constant: f64,
    /// Softening length ε, metres (>= 0; 0 = exact Newton, singular at contact).
    pub softening: f64,
    /// Direct or Barnes–Hut.
    pub method: NBodyMethod,
}

impl NBodyParams {
    /// Newton's constant in SI units, m³/(kg·s²) (CODATA 2018).
    pub const G: f64 = 6.674_30e-11;

    /// Parameters with constant `g`, softening `softening` and `method`.
    #[must_use]
    pub fn new(constant: f64, softening: f64, method: NBodyMethod) -> Self {
        Self {
            constant,
            softening,
            method,
        }
    }

    /// Checks G > 0, ε >= 0 and θ.
    pub fn validate(&self) -> Result<()> {
        positive("nbody G", self.constant)?;
        check_softening("nbody", self.softening)?;
        self.method.validate("nbody")
    }
}

/// Pairwise gravitational attraction between all particles.
#[derive(Debug)]
pub struct NBodyGravity<R: Real> {
    params: NBodyParams,
    solver: Pairwise<R>,
}

impl<R: Real> NBodyGravity<R> {
    /// N-body gravity with `params` (checked).
    pub fn new(params: NBodyParams) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            solver: Pairwise::new(params.method, params.softening),
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &NBodyParams {
        &self.params
    }
}

impl<R: Real> Force<R> for NBodyGravity<R> {
    fn name(&self) -> &str {
        "nbody"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let g = R::lit(self.params.constant);
        self.solver.accumulate(ctx.x, &ctx.model.mass, g, f);
    }

    fn potential_energy(&self, ctx: &ForceContext<R>) -> Option<f64> {
        Some(
            self.solver
                .potential(ctx.x, &ctx.model.mass, self.params.constant),
        )
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
