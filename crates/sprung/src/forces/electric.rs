//! Electric forces on charged particles (physics.md §4, `Model::charge`):
//! a uniform field, f_i = q_i·E, U = −Σ q_i E·p_i; and Coulomb's law between charges,
//! softened like gravity, f_i = k_e q_i Σ_j q_j (p_i − p_j)/(r² + ε²)^{3/2},
//! U = Σ_{i<j} k_e q_i q_j / sqrt(r² + ε²).
//!
//! Coulomb by Barnes–Hut uses the gravity tree with signed charges. A node's expansion keeps
//! the net charge and, when both signs occur, the dipole about the |q|-weighted centre
//! (octree.rs). A neutral dipolar cluster is therefore seen by its dipole field, not as
//! nothing; what is dropped is the quadrupole and higher, so the error of a far node is
//! O(θ²) of the field its |q| would make, not of the (possibly much smaller) net field. A
//! cluster that is neutral and has no dipole (a quadrupole) is seen only to that accuracy.

use super::pairwise::{Pairwise, check_softening};
use super::{Force, ForceContext, NBodyMethod};
use crate::error::{Result, finite3, positive};
use crate::parallel;
use crate::real::{Real, Vec3, to_f64, vec3_from};

/// Coulomb interaction between all charged particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CoulombParams {
    /// Coulomb constant k_e, N·m²/C².
    pub constant: f64,
    /// Softening length ε, metres (>= 0).
    pub softening: f64,
    /// Direct or Barnes–Hut.
    pub method: NBodyMethod,
}

impl CoulombParams {
    /// k_e = 1/(4π ε₀) in SI units, N·m²/C².
    pub const K_E: f64 = 8.987_551_792_3e9;

    /// Coulomb's law with constant `k`, softening and method.
    #[must_use]
    pub fn new(constant: f64, softening: f64, method: NBodyMethod) -> Self {
        Self {
            constant,
            softening,
            method,
        }
    }
}

/// Parameters of the electric force.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ElectricParams {
    /// Uniform field E, volts per metre (N/C).
    pub field: [f64; 3],
    /// Coulomb interaction, if any.
    pub coulomb: Option<CoulombParams>,
}

impl ElectricParams {
    /// Checks the field, k_e > 0, ε >= 0 and θ.
    pub fn validate(&self) -> Result<()> {
        finite3("electric E", self.field)?;
        if let Some(c) = &self.coulomb {
            positive("coulomb k", c.constant)?;
            check_softening("coulomb", c.softening)?;
            c.method.validate("coulomb")?;
        }
        Ok(())
    }
}

/// A uniform electric field and optional Coulomb interaction.
#[derive(Debug)]
pub struct Electric<R: Real> {
    params: ElectricParams,
    coulomb: Option<Pairwise<R>>,
}

impl<R: Real> Electric<R> {
    /// The electric force with `params` (checked).
    pub fn new(params: ElectricParams) -> Result<Self> {
        params.validate()?;
        let coulomb = params.coulomb.map(|c| Pairwise::new(c.method, c.softening));
        Ok(Self { params, coulomb })
    }

    /// A uniform field E (V/m) alone.
    pub fn uniform(field: [f64; 3]) -> Result<Self> {
        Self::new(ElectricParams {
            field,
            coulomb: None,
        })
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &ElectricParams {
        &self.params
    }
}

impl<R: Real> Force<R> for Electric<R> {
    fn name(&self) -> &str {
        "electric"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let q = &ctx.model.charge;
        if self.params.field != [0.0; 3] {
            let e = vec3_from::<R>(self.params.field);
            parallel::for_each(f, |i, fi| *fi += e * q[i]);
        }
        if let (Some(solver), Some(c)) = (self.coulomb.as_mut(), self.params.coulomb) {
            // f_i = −k_e·q_i·g_i with g the pull Σ q_j (p_j − p_i)/d³ (pairwise.rs).
            solver.accumulate(ctx.x, q, R::lit(-c.constant), f);
        }
    }

    fn potential_energy(&self, ctx: &ForceContext<R>) -> Option<f64> {
        let (m, e) = (ctx.model, self.params.field);
        // Uniform field: only particles that move count (a pinned particle's term is constant).
        let mut u = parallel::sum(ctx.x.len(), |i| {
            if m.inv_mass[i] == R::zero() || m.charge[i] == R::zero() {
                return 0.0;
            }
            let p = to_f64::<R>(ctx.x[i]);
            -m.charge[i].as_f64() * (e[0] * p[0] + e[1] * p[1] + e[2] * p[2])
        });
        if let (Some(solver), Some(c)) = (self.coulomb.as_ref(), self.params.coulomb) {
            u += solver.potential(ctx.x, &m.charge, -c.constant);
        }
        Some(u)
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
