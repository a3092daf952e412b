//! Contact (physics.md §5): static and kinematic colliders (plane, sphere, box, capsule) and
//! particle–particle collisions found with a spatial hash.
//!
//! Contacts are a named stage of `World::step`, after integration and the discontinuities
//! ("resolve positional constraints and collisions", physics.md §1). A particle of radius r
//! (`Model::radius`) closer than r to a collider's surface is projected out along the
//! surface normal (a teleport); if it approaches, its normal velocity relative to the
//! collider becomes +e·v_c and Coulomb friction reduces its tangential velocity
//! ([`contact_impulse`]). Both go through the integrator (`teleport`, `add_velocity`), so
//! every integrator works, verlet included (whose p_old moves). The energy removed shows up
//! in `EnergyReport::dissipated`; the work of a moving collider, u·J, in `injected`.
//!
//! Pairs of particles closer than their contact distance (sum of radii, at least the
//! settings' `thickness`) and not joined by a spring are resolved in sorted pair order
//! (Gauss–Seidel): projected apart in proportion to their inverse masses, with the same
//! impulse on their relative velocity. Then colliders, so that no particle ends a step
//! inside one.

mod collider;
mod hash;
pub(crate) mod resolve;
mod shape;

pub(crate) use collider::check_keyframes;
pub use collider::{Collider, Material, contact_impulse};
pub use hash::{SpatialHash, contact_distance, pairs_brute_force};
pub use shape::Shape;

use crate::error::{Error, Result};

/// Settings of particle–particle collisions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleCollisions {
    /// Smallest contact distance of two particles, metres (cloth thickness; 0: radii only).
    pub thickness: f64,
    /// Restitution and friction between particles.
    pub material: Material,
    /// Passes over the pairs per step (>= 1); more make stacks stiffer.
    pub iterations: usize,
}

impl Default for ParticleCollisions {
    fn default() -> Self {
        Self {
            thickness: 0.0,
            material: Material::default(),
            iterations: 2,
        }
    }
}

impl ParticleCollisions {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<()> {
        if !(self.thickness.is_finite() && self.thickness >= 0.0) {
            return Err(Error::invalid(
                "particle collisions thickness",
                format!("must be a finite number >= 0, got {}", self.thickness),
            ));
        }
        if !(1..=64).contains(&self.iterations) {
            return Err(Error::invalid(
                "particle collisions iterations",
                format!("must be in 1..=64, got {}", self.iterations),
            ));
        }
        self.material.validate("particle collisions")
    }
}
