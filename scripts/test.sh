#!/usr/bin/env bash
# Every test of sprung, from a fresh checkout: formatting, lints (clippy --all-targets also
# type-checks the benches), the Rust test suites of every crate (physics tests run in f64
# and f32), the command line end to end, the docs, then the Python package built into .venv
# and its pytest suite, and the browser viewer (web/) built, embedded and tested in Chromium.
# Each step prints how long it took.
# Usage: bash scripts/test.sh
set -euo pipefail
cd "$(dirname "$0")/.."

started=$SECONDS
step() { printf '\n==> %s   (%ds so far)\n' "$*" $((SECONDS - started)); }
# Waits for a background step (pid, log, what a failure means): prints its log, stops on failure.
finish() {
    local status=0
    wait "$1" || status=$?
    cat "$2"
    if [ "$status" -ne 0 ]; then
        echo "error: $3 (above)" >&2
        exit 1
    fi
}

# A one-off build (CI, a fresh clone) gains nothing from incremental compilation and pays
# for writing its caches.
if [ "${CI:-}" = "true" ]; then
    export CARGO_INCREMENTAL=0
fi

# The Python side's downloads (maturin, numpy, pytest, and Ray, optional) run while Rust
# compiles: a virtual environment in .venv. Ray: when it cannot be installed, the Ray test
# skips and says so.
python="${PYTHON:-python3}"
[ -x .venv/bin/python ] || "$python" -m venv .venv
# Every cargo step and the Python build below configure PyO3 for the same interpreter, so
# the Python package's build reuses what the tests compiled.
export PYO3_PYTHON="$PWD/.venv/bin/python"
venv_log=$(mktemp)
(
    .venv/bin/python -m pip install --quiet --disable-pip-version-check "maturin>=1.16,<2" \
        "numpy>=1.21" "tomli>=1.1; python_version < '3.11'" pytest
    .venv/bin/python -m pip install --quiet --disable-pip-version-check "ray>=2.9" ||
        echo "note: Ray could not be installed; the Ray sweep test will be skipped"
) >"$venv_log" 2>&1 &
venv_pid=$!

# The viewer (web/), also while Rust compiles: Debian's chromium for its browser test
# (installed when missing), the page's npm packages (package-lock.json), then the page built
# into web/dist (renamed into place whole), which `cargo test` must find: the CLI embeds it.
web_log=$(mktemp)
(
    set -e
    t=$SECONDS
    if [ -z "${CHROMIUM:-}" ] && ! command -v chromium >/dev/null 2>&1; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
        echo "viewer: chromium installed in $((SECONDS - t)) s"
    fi
    t=$SECONDS
    (cd web && npm ci --no-audit --no-fund --loglevel=error)
    echo "viewer: npm ci in $((SECONDS - t)) s"
    t=$SECONDS
    (cd web && npm run --silent build >/dev/null)
    echo "viewer: page built in $((SECONDS - t)) s"
) >"$web_log" 2>&1 &
web_pid=$!

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets --locked -- -D warnings

if ! wait "$web_pid"; then
    cat "$web_log"
    echo "error: could not install chromium or build the viewer in web/ (above)" >&2
    exit 1
fi
cat "$web_log"

# The dev profile, as the Python package below: one build of the libraries for both.
step "cargo test (all crates; the benches' crate is type-checked above)"
cargo test --profile dev --workspace --exclude sprung-bench --locked

# The viewer in a browser (web/tests/viewer.mjs) against the binary just tested, which
# embeds the page; in the background while the docs and the Python package build.
browser_log=$(mktemp)
node web/tests/viewer.mjs target/debug/sprung >"$browser_log" 2>&1 &
browser_pid=$!


# The Python package (crates/sprung-py; its Rust unit tests and lints ran above with the
# workspace): built once (the dev profile, below) and installed into .venv with the README's command,
# then its pytest suite. pytest exits non-zero on a failure and also when it collects no
# test (5), so either stops this script.
step "Python package: build crates/sprung-py into .venv, run pytest"
if ! wait "$venv_pid"; then
    cat "$venv_log"
    echo "error: could not set up .venv (above)" >&2
    exit 1
fi
cat "$venv_log"
# Built with the dev profile, which optimises the engine (opt-level 1; release: 3) and shares
# its artifacts with the tests just compiled (Cargo.toml): only the glue is compiled again.
# A user's `pip install` builds the release profile (pyproject.toml).
# (--no-build-isolation: the maturin just installed builds it; it must be on PATH.)
MATURIN_PEP517_ARGS="--profile dev" PATH="$PWD/.venv/bin:$PATH" .venv/bin/python -m pip install --quiet \
    --disable-pip-version-check --no-build-isolation --no-deps --force-reinstall ./crates/sprung-py
# The docs, in the background of pytest (after the build above: cargo runs one build at a
# time in target/).
doc_log=$(mktemp)
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --lib --no-deps --locked --quiet >"$doc_log" 2>&1 &
doc_pid=$!
.venv/bin/python -m pytest -q -p no:cacheprovider crates/sprung-py/tests

step "rustdoc builds without warnings (started with pytest)"
finish "$doc_pid" "$doc_log" "rustdoc failed"

step "the viewer in a browser (web/tests/viewer.mjs; screenshot in web/tests/out/)"
finish "$browser_pid" "$browser_log" "the browser test failed"

printf '\n==> all tests passed in %ds\n' $((SECONDS - started))
