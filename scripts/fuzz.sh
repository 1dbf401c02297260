#!/usr/bin/env bash
# Fuzz every loader for a bounded time: the glTF loader (.gltf and .glb,
# with a structure-aware mutator), the map loaders (EXR, .hdr) and the
# lights.json reader (crates/core/fuzz). Seeds come from our own code and,
# at run time, ../shared's models and maps (scripts/fuzz-seeds.py). Exits
# non-zero on the first crash, leaving the input in crates/core/fuzz/artifacts.
# Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET] [ASSETS_DIR]
# MEDIANCUT_PREBUILT=1 takes the release binary and example as they are
# (CI: `cargo test --release` built them, and a plain `cargo build`, with
# other features unified, would rebuild half the dependencies).
# MEDIANCUT_FUZZ_SANITIZER picks cargo-fuzz's sanitizer: address (ASan,
# the default) or none (CI: half the build time; see .ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
sanitizer="${MEDIANCUT_FUZZ_SANITIZER:-address}"
assets="${2:-${MEDIANCUT_ASSETS:-}}"
if [ "${MEDIANCUT_PREBUILT:-}" != 1 ]; then
    cargo build --release --quiet
fi
corpus=crates/core/fuzz/corpus
files="$(mktemp -d)"
python3 scripts/fuzz-seeds.py "$corpus" "$files" ${assets:+"$assets"}
cd crates/core
log="$(mktemp)"
for target in load_gltf load_map read_lights; do
    # A 4 MiB input bound and 6 GiB of memory: a file may declare up to our
    # budgets (scene/validate), which the loader refuses past, not before.
    status=0
    MEDIANCUT_FUZZ_DIR="$files" cargo +nightly fuzz run --release --sanitizer "$sanitizer" "$target" "fuzz/corpus/$target" -- \
        -max_total_time="$seconds" -max_len=4194304 -rss_limit_mb=6144 -timeout=30 \
        -print_final_stats=1 >"$log" 2>&1 || status=$?
    echo "$target: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') executions in ${seconds} s, corpus $(ls "fuzz/corpus/$target" | wc -l) inputs"
    if [ "$status" -ne 0 ]; then
        tail -60 "$log"
        echo "$target: the fuzzer found a crash (input in crates/core/fuzz/artifacts/$target)"
        exit 1
    fi
done
rm -f "$log"
rm -rf "$files"
