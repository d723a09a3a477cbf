#!/usr/bin/env bash
# Fuzzes the scene, profile and lift-table parsers and the outline geometry for a
# bounded time with cargo fuzz (libFuzzer; needs a nightly toolchain and
# `cargo install cargo-fuzz`).
#
#   tools/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 150 s, all four targets)
#
# The committed seed corpus fuzz/corpus/<target>/ is read, never written: new inputs go
# to a scratch corpus under $FUZZ_WORK (default ~/.cache/vvl-fuzz-work). A crash leaves its
# input in fuzz/artifacts/<target>/; copy it into fuzz/corpus/<target>/ once fixed, so
# that the replay test (`cargo test --release fuzz_corpus`) keeps it fixed.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-150}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene profile lift_table outline)
work=${FUZZ_WORK:-$HOME/.cache/vvl-fuzz-work}
export CARGO_TARGET_DIR=${FUZZ_TARGET_DIR:-$HOME/.cache/vvl-fuzz-target}
export RERUN_ANALYTICS=off
for t in "${targets[@]}"; do cargo +nightly fuzz build --fuzz-dir fuzz "$t"; done
[ "$secs" -gt 0 ] || exit 0
for t in "${targets[@]}"; do
    mkdir -p "$work/$t"
    echo "== $t: ${secs} s"
    cargo +nightly fuzz run --fuzz-dir fuzz "$t" "$work/$t" "fuzz/corpus/$t" -- \
        -max_total_time="$secs" -rss_limit_mb=2048 -timeout=20 -print_final_stats=1 2>&1 |
        grep -E "^(#[0-9]+ +DONE|Done|stat::number_of_executed_units|stat::peak_rss_mb|==[0-9]+==|SUMMARY|artifact_prefix|Test unit written)" || true
done
