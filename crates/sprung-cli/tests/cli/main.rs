//! The `sprung` command end to end: each test runs the binary.
//!
//! One test binary for the crate (one link instead of one per file); each module is a
//! topic.

mod bench;
mod checkpoint;
mod cli;
mod compare_stiff;
mod export;
mod lab;
mod reverse;
mod serve;
