#!/usr/bin/env bash
# Seeds each target's corpus from the repository's own files and runs every
# cargo-fuzz target for SECONDS (default 60) seconds, one after the other.
# Usage, from the repository root: fuzz/run.sh [SECONDS] [TARGET...]
# Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# Crashes land in fuzz/artifacts/<target>/; the corpus in fuzz/corpus/<target>/.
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
for target in "${targets[@]}"; do
    echo "== $target: ${seconds}s"
    cargo +nightly fuzz run --target-dir "$target_dir" "$target" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
done
