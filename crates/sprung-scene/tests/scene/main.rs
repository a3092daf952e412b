//! The scene-file tests: every key, every error message, every shipped scene.
//!
//! Compiled into the crate's unit-test binary (src/lib.rs says why); each module is a
//! topic, and each uses only the public API.

mod analytic;
mod checkpoint;
pub(crate) mod common;
mod contact_keys;
mod errors_references;
mod errors_values;
mod evaluations;
mod fuzz;
mod lab;
mod module_order;
mod physics_keys;
mod physics_scenes;
mod scenes;
mod settings_keys;
