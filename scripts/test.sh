#!/usr/bin/env bash
# Every test of sprung, from a fresh checkout: formatting, lints (clippy --all-targets also
# type-checks the benches), the Rust test suites of every crate (physics tests run in f64
# and f32), the command line end to end, and the docs.
# Usage: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "cargo test (all crates)"
cargo test --workspace --locked

step "rustdoc builds without warnings"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --lib --no-deps --locked --quiet
