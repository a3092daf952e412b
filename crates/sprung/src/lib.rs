//! # sprung
//!
//! A particle and mass-spring physics engine: explicit integrators (and the Boris pusher for
//! charges), implicit Euler for stiff springs, rigid clusters by shape matching, springs
//! with damping, gravity (uniform and n-body, direct or Barnes–Hut), drag,
//! wind, buoyancy, electric and magnetic forces, control forces, impulses, teleports and
//! explosions, ropes and cloth, energy accounting and a fixed-step loop for games. Every
//! formula is the one in `physics.md`; sections are cited in the code.
//!
//! ```
//! use sprung::{ModelBuilder, Particle, SpringParams, World, IntegratorKind, forces::Gravity};
//! let mut b = ModelBuilder::new();
//! let anchor = b.add_particle(Particle::at([0.0, 0.0, 0.0], 1.0).pinned());
//! let bob = b.add_particle(Particle::at([1.0, 0.0, 0.0], 1.0));
//! b.add_spring(anchor, bob, SpringParams::new(100.0, 0.0), None);
//! let (model, state) = b.finalize::<f64>().unwrap();
//! let mut world = World::new(model, state, IntegratorKind::Leapfrog, 1e-3).unwrap();
//! world.add_force(Box::new(Gravity::earth()));
//! world.step_n(1000).unwrap();
//! assert!(world.positions()[1].y < 0.0);
//! ```
//!
//! Precision is a type parameter: `World<f32>` for games, `World<f64>` for studies.
//! Results are bit-identical for any number of threads: forces are gathered per particle
//! in a fixed order and sums are taken over fixed chunks.

pub mod attach;
pub mod builder;
pub mod choice;
pub mod collide;
pub mod control;
pub mod damping;
pub mod energy;
pub mod error;
pub mod explosion;
pub mod fixed_step;
pub mod forces;
pub mod integrators;
pub mod model;
pub mod parallel;
pub mod plasticity;
pub mod real;
pub mod shape_match;
mod simd;
pub mod snapshot;
pub mod spring_plan;
pub mod stability;
pub mod state;
pub mod statics;
pub mod world;
pub mod xpbd;

// The physics tests (tests/physics/, by topic) are compiled into this crate's unit-test
// binary, not as an integration test of their own: the engine is generic over the
// precision, and every binary that uses `World<f32>` and `World<f64>` compiles them again.
// Inside the crate they see only what a user sees: they name it `sprung::`, as users do.
#[cfg(test)]
extern crate self as sprung;
#[cfg(test)]
#[path = "../tests/physics/main.rs"]
mod physics_tests;
#[cfg(test)]
use physics_tests::common;

pub use attach::{AttachTarget, Attachment};
pub use builder::{
    BodyHandle, ClothDesc, Curl, HairDesc, LatticeDesc, MeshDesc, ModelBuilder, Particle, RopeDesc,
    Scalp,
};
pub use choice::Choice;
pub use collide::{Collider, Material, ParticleCollisions, Shape};
pub use control::{Control, Discontinuity, ScheduledEvent};
pub use damping::VelocityDamping;
pub use energy::{EnergyGrowth, EnergyMonitor, EnergyReport, RunawayCheck};
pub use error::{Error, Result};
pub use explosion::{Explosion, ExplosionState};
pub use fixed_step::{FixedStepLoop, FrameSteps};
pub use integrators::IntegratorKind;
pub use model::{Body, BodyKind, Model, SpringFamily, SpringParams, Springs};
pub use plasticity::{BrokenSpring, SpringLimits};
pub use real::{Precision, Real, Vec3, Vector3, vec3};
pub use shape_match::RigidCluster;
pub use simd::simd_level_name;
pub use snapshot::Snapshot;
pub use stability::{StabilityReport, StabilityVerdict, stiffest_spring};
pub use state::{State, VelocityLayout};
pub use statics::{StaticMethod, StaticResult, StaticSettings};
pub use world::{AnyWorld, DEFAULT_DT, StepSettings, World};
pub use xpbd::{Xpbd, XpbdSettings};
