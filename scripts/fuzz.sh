#!/usr/bin/env bash
# Runs each fuzz target (fuzz/, cargo-fuzz on nightly) for SECONDS (default 60) at low
# priority, starting from the corpus kept in fuzz/corpus/<target>/ (new finds are added
# there; crashes go to fuzz/artifacts/<target>/). Not part of scripts/test.sh.
#
#   scripts/fuzz.sh            # every target, 60 s each
#   scripts/fuzz.sh 600 step_world
#
# Needs: rustup's nightly toolchain and `cargo install cargo-fuzz`.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
seconds="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(scene_parser step_world checkpoint_reader)
fi
for t in "${targets[@]}"; do
    mkdir -p "corpus/$t"
    echo "== $t: ${seconds} s"
    nice -n 19 cargo +nightly fuzz run -O "$t" "corpus/$t" -- \
        -max_total_time="$seconds" -max_len=8192 -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1
done
