//! The `sprung` command end to end: each test runs the binary.
//!
//! One test binary for the crate (one link instead of one per file); each module is a
//! topic.

mod bench;
mod checkpoint;
mod cli;
mod compare_stiff;
mod energy_flag;
mod export;
mod lab;
mod reverse;
mod serve;
mod solve;
