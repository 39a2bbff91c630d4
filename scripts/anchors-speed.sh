#!/usr/bin/env bash
# Side-by-side timing of lucerna against the llvmpipe and euc anchors.
#
#   ANCHORS=/path/to/anchors scripts/anchors-speed.sh
#
# ANCHORS is a working copy of ../shared/anchors set up by its setup.sh
# (llvmpipe venv, euc build, scenes/gen/*.obj), holding sphere_{lo,80k,1m}.toml:
# the anchor scenes in lucerna's format (see crates/lucerna-scene/README.md).
# Prints one line per scene and method with the three median frame times (ms).
set -euo pipefail
: "${ANCHORS:?set ANCHORS to the anchors working copy}"
root=$(cd "$(dirname "$0")/.." && pwd)
cargo build --release -p lucerna --manifest-path "$root/Cargo.toml" >/dev/null
lucerna="${CARGO_TARGET_DIR:-$root/target}/release/lucerna"
stats=$(mktemp)
trap 'rm -f "$stats" /tmp/anchors-speed.png' EXIT
cd "$ANCHORS"
median() { python3 -c "import json,sys;print(json.loads(sys.stdin.read().strip().splitlines()[-1])['median_ms_render_readback'])"; }
for s in lo 80k 1m; do
  for m in flat gouraud phong; do
    l=$(llvmpipe/.venv/bin/python llvmpipe/render_llvmpipe.py "scenes/sphere_$s.json" --method "$m" --threads 2 --frames 11 --warmup 2 2>/dev/null | median)
    e=$(euc/target/release/euc_anchor "scenes/sphere_$s.json" --method "$m" --threads 2 --frames 11 --warmup 2 2>/dev/null | median)
    "$lucerna" render "sphere_$s.toml" --method "$m" --linear --threads 2 --frames 11 --stats "$stats" -o /tmp/anchors-speed.png >/dev/null 2>&1
    o=$(python3 -c "import json;print(round(json.load(open('$stats'))['median_ms'],1))")
    echo "$s $m llvmpipe=$l euc2=$e lucerna=$o load=$(cut -d' ' -f1 /proc/loadavg)"
  done
done
