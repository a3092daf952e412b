//! The physics tests of sprung, by topic (physics.md sections cited in each).
//!
//! Compiled into the crate's unit-test binary (src/lib.rs says why); each module is a
//! topic, and each uses only the public API.

mod bodies_plastic;
mod bodies_soft;
mod builders;
pub(crate) mod common;
mod contact_bounce;
mod contact_particles;
mod control;
mod convergence;
mod damping;
mod determinism;
mod discontinuities;
mod energy;
mod energy_books;
mod errors;
mod fixed_step;
mod forces_charges;
mod forces_determinism;
mod forces_explosion;
mod forces_fluids;
mod forces_nbody;
mod fused_step;
mod implicit_euler;
mod model_checks;
mod properties;
mod reversibility;
mod reversible_leapfrog;
mod runaway;
mod shape_match;
mod snapshot;
mod springs;
mod stability;
mod verlet_dt;
mod xpbd;
mod xpbd_chains;
