//! Criterion benches of the sprung engine: `cargo bench -p sprung-bench --bench step` (spring
//! forces, every integrator, cloth steps at 64², 256² and 1024²), `--bench nbody` (direct sums
//! against Barnes–Hut) and `--bench contact` (the spatial hash against O(N²), a pile step).
//!
//! The benches live in their own crate so that building the engine's tests does not build
//! criterion; this library is empty.
