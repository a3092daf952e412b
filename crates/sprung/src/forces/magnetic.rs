//! The magnetic (Lorentz) force (physics.md §4): f_i = q_i·v_i × B(p_i). It does no work.
//!
//! B is a uniform field plus, optionally, the fields of point magnetic dipoles,
//! B(p) = (μ₀/4π)·(3·r̂(r̂·m) − m)/|r|³ with r = p − position (zero at the dipole itself).
//! The `boris` integrator asks for B through [`Magnetic::add_field`] (the world's force set
//! keeps magnetic fields apart, [`ForceKind::Magnetic`]) and rotates the
//! velocity exactly; any other integrator sees an ordinary velocity-dependent force (and
//! spirals a charge outward, which is why Boris exists).

use super::{Force, ForceContext, ForceKind};
use crate::error::{Result, finite3};
use crate::parallel;
use crate::real::{Real, Vec3, Vector3, vec3_from};

/// μ₀/4π, T·m/A (exact before the 2019 SI; now 1.000 000 000 55e-7).
pub const MU0_OVER_4PI: f64 = 1e-7;

/// A point magnetic dipole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MagneticDipole {
    /// Where it is, metres.
    pub position: [f64; 3],
    /// Its moment m, A·m².
    pub moment: [f64; 3],
}

/// A magnetic field acting on charged particles.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Magnetic {
    /// Uniform field B, tesla.
    pub field: [f64; 3],
    /// Point dipoles adding their fields.
    pub dipoles: Vec<MagneticDipole>,
}

impl Magnetic {
    /// A uniform field B (tesla).
    #[must_use]
    pub fn uniform(field: [f64; 3]) -> Self {
        Self {
            field,
            dipoles: Vec::new(),
        }
    }

    /// Checks that every number is finite.
    pub fn validate(&self) -> Result<()> {
        finite3("magnetic B", self.field)?;
        for (k, d) in self.dipoles.iter().enumerate() {
            finite3(format!("magnetic dipole {k} position"), d.position)?;
            finite3(format!("magnetic dipole {k} moment"), d.moment)?;
        }
        Ok(())
    }

    /// B at `p`, tesla.
    #[must_use]
    pub fn field_at<R: Real>(&self, p: Vec3<R>) -> Vec3<R> {
        let mut b = vec3_from::<R>(self.field);
        for d in &self.dipoles {
            let r = p - vec3_from::<R>(d.position);
            let r2 = r.length_squared();
            if r2 == R::zero() {
                continue;
            }
            let m = vec3_from::<R>(d.moment);
            let inv_r = R::one() / r2.sqrt();
            let inv3 = inv_r * inv_r * inv_r;
            // (3 r (r·m)/r² − m)/r³
            b += (r * (R::lit(3.0) * r.dot(m) / r2) - m) * (R::lit(MU0_OVER_4PI) * inv3);
        }
        b
    }

    /// Adds B (tesla) at each position `x[i]` into `b[i]`.
    pub fn add_field<R: Real>(&self, x: &[Vec3<R>], b: &mut [Vec3<R>]) {
        parallel::for_each(b, |i, bi| *bi += self.field_at::<R>(x[i]));
    }
}

impl<R: Real> Force<R> for Magnetic {
    fn name(&self) -> &str {
        "magnetic"
    }

    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]) {
        let (q, x, v) = (&ctx.model.charge, ctx.x, ctx.v);
        parallel::for_each(f, |i, fi| {
            if q[i] != R::zero() {
                *fi += v[i].cross(self.field_at::<R>(x[i])) * q[i];
            }
        });
    }

    /// Magnetic: the `boris` integrator leaves it out of the accelerations and rotates.
    fn kind(&self) -> ForceKind<'_> {
        ForceKind::Magnetic(self)
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
