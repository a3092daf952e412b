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

# The Python package (crates/sprung-py; its Rust unit tests and lints ran above with the
# workspace): a virtual environment in .venv, the package built (once, in release) and
# installed into it with the README's command, then its pytest suite. Ray is optional: when it
# cannot be installed, the Ray test skips and says so. pytest exits non-zero on a failure and
# also when it collects no test (5), so either stops this script.
step "Python package: build crates/sprung-py into .venv, run pytest"
python="${PYTHON:-python3}"
[ -x .venv/bin/python ] || "$python" -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check "maturin>=1.16,<2" "numpy>=1.21" \
    "tomli>=1.1; python_version < '3.11'" pytest
.venv/bin/python -m pip install --quiet --disable-pip-version-check "ray>=2.9" ||
    echo "note: Ray could not be installed; the Ray sweep test will be skipped"
# (--no-build-isolation: the maturin just installed builds it; it must be on PATH.)
PATH="$PWD/.venv/bin:$PATH" .venv/bin/python -m pip install --quiet --disable-pip-version-check \
    --no-build-isolation --no-deps --force-reinstall ./crates/sprung-py
.venv/bin/python -m pytest -q -p no:cacheprovider crates/sprung-py/tests
