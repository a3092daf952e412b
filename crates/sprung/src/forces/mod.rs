//! Forces (physics.md §4): each one file, each only adds into `f` and reports its energy.
//!
//! A force never overwrites `f`, never moves particles and never allocates per step. The
//! engine turns `f` into accelerations with `inv_mass`, so pinned particles (inv_mass 0)
//! are not moved whatever a force adds.

mod air_drag;
mod buoyancy;
mod control;
mod drag;
mod electric;
mod gravity;
mod magnetic;
mod nbody;
mod octree;
mod pairwise;
mod pressure;
mod set;
mod springs;
mod wind;

pub use control::{ControlForce, ControlProfile, ParticleClosure, interpolate};
pub use drag::Drag;
pub use gravity::Gravity;
pub use pressure::{Ambient, Pressure, enclosed_volume};
pub use set::{ForceGroup, ForceKind, ForceSet, Magnetism};
pub use springs::{SpringEnergy, SpringForces};

pub use air_drag::AirDrag;
pub use buoyancy::Buoyancy;
pub use electric::{CoulombParams, Electric, ElectricParams};
pub use magnetic::{MU0_OVER_4PI, Magnetic, MagneticDipole};
pub use nbody::{NBodyGravity, NBodyParams};
pub use pairwise::{DIRECT_POTENTIAL_MAX, NBodyMethod};
pub use wind::{Gust, Wind, WindParams};

use crate::model::Model;
use crate::real::{Real, Vec3};

/// What a force sees: the model and one state (positions, whole-step velocities, time).
pub struct ForceContext<'a, R: Real> {
    /// The model.
    pub model: &'a Model<R>,
    /// Time, seconds.
    pub t: f64,
    /// Positions, metres.
    pub x: &'a [Vec3<R>],
    /// Velocities, metres per second (the best the integrator has at this stage).
    pub v: &'a [Vec3<R>],
}

/// A force: adds into the force array and says what it does to the energy.
pub trait Force<R: Real>: Send + Sync {
    /// The name of this force, used for its potential-energy column (`gravity`, `spring`).
    fn name(&self) -> &str;
    /// Adds this force, in newtons, into `f` (one entry per particle).
    fn accumulate(&mut self, ctx: &ForceContext<R>, f: &mut [Vec3<R>]);
    /// Potential energy in joules, for a conservative force; `None` for one that has none.
    fn potential_energy(&self, _ctx: &ForceContext<R>) -> Option<f64> {
        None
    }
    /// Rate at which this force removes energy, watts (>= 0): drag, spring damping.
    fn dissipation(&self, _ctx: &ForceContext<R>) -> f64 {
        0.0
    }
    /// Rate at which this force adds energy from outside, watts: control forces, wind.
    fn input_power(&self, _ctx: &ForceContext<R>) -> f64 {
        0.0
    }
    /// Whether the force depends on time or on something outside the system, so that
    /// energy is not expected to be conserved.
    fn is_external(&self) -> bool {
        false
    }
    /// What this force is to the world's [`ForceSet`], which sorts it by this once, when
    /// it is added. Default: [`ForceKind::Other`], a force summed as it is.
    fn kind(&self) -> ForceKind<'_> {
        ForceKind::Other
    }
    /// The force as `Any`, for code that needs to know what a force is (closed forms, bindings).
    fn as_any(&self) -> &dyn std::any::Any;
}
