#!/usr/bin/env bash
# Seeds each target's corpus from the repository's own files and runs every
# cargo-fuzz target for SECONDS (default 60) seconds, one after the other,
# in one libFuzzer process each (the equivalent of -jobs=1).
# Usage, from the repository root: fuzz/run.sh [SECONDS] [TARGET...]
# Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# Crashes land in fuzz/artifacts/<target>/; the corpus in fuzz/corpus/<target>/;
# each target's full output in fuzz/logs/<target>.log, and a summary table
# (executions, coverage, corpus, peak memory, findings) at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(obj mtl gltf glb scene_toml)
fi
target_dir="${LUCERNA_FUZZ_TARGET_DIR:-fuzz/target}"
seed() {
    local target="$1" pattern="$2"
    mkdir -p "fuzz/corpus/$target"
    find assets crates/lucerna-scene/src -type f -name "$pattern" -size -200k \
        -exec cp {} "fuzz/corpus/$target/" \;
}
seed obj '*.obj'
seed mtl '*.mtl'
seed gltf '*.gltf'
seed glb '*.glb'
seed scene_toml '*.toml'
mkdir -p fuzz/logs
# The targets write each input into a scratch folder under TMPDIR; give each
# run its own and remove it afterwards.
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
cargo +nightly fuzz build --target-dir "$target_dir"
status=0
for target in "${targets[@]}"; do
    echo "== $target: ${seconds}s"
    before=$(find "fuzz/artifacts/$target" -type f 2>/dev/null | wc -l)
    if ! TMPDIR="$scratch" cargo +nightly fuzz run --target-dir "$target_dir" "$target" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        2>&1 | tee "fuzz/logs/$target.log"; then
        status=1
    fi
    after=$(find "fuzz/artifacts/$target" -type f 2>/dev/null | wc -l)
    echo "== $target: $((after - before)) new artifact(s)" | tee -a "fuzz/logs/$target.log"
done
echo
echo "| target | executions | exec/s | cov | ft | corpus | peak RSS MB | new artifacts |"
echo "|---|---|---|---|---|---|---|---|"
for target in "${targets[@]}"; do
    log="fuzz/logs/$target.log"
    stat() { grep -m1 "^stat::$1:" "$log" | awk '{print $2}'; }
    last=$(grep -E '^#[0-9]+' "$log" | tail -1)
    cov=$(sed -nE 's/.*cov: ([0-9]+).*/\1/p' <<<"$last")
    ft=$(sed -nE 's/.*ft: ([0-9]+).*/\1/p' <<<"$last")
    corp=$(sed -nE 's/.*corp: ([0-9]+\/[0-9]+[a-zA-Z]*).*/\1/p' <<<"$last")
    new=$(sed -nE 's/^== .*: ([0-9]+) new artifact.*/\1/p' "$log")
    echo "| $target | $(stat number_of_executed_units) | $(stat average_exec_per_sec) | $cov | $ft | $corp | $(stat peak_rss_mb) | $new |"
done
exit "$status"
