//! The scene-file tests: every key, every error message, every shipped scene.
//!
//! One test binary for the crate (one link instead of one per file); each module is a
//! topic.

mod analytic;
mod checkpoint;
mod common;
mod contact_keys;
mod errors_references;
mod errors_values;
mod evaluations;
mod fuzz;
mod lab;
mod physics_keys;
mod physics_scenes;
mod scenes;
mod settings_keys;
