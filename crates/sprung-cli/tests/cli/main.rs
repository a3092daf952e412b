//! The `sprung` command end to end: each test runs the binary.
//!
//! One test binary for the crate (one link instead of one per file); each module is a
//! topic.

mod bench;
mod cli;
mod energy_flag;
mod export;
