#!/usr/bin/env bash
# Equal error on Crytek Sponza (docs/PERFORMANCE.md): how long the reference path tracer needs to
# reach the cone tracer's image error, both against the path tracer at 1024 spp, in one run.
# The cone tracer's time is its frame in a sequence whose sun moves (vct bench: injection, filter,
# gather; the octree build and the sky's voxel gather are per-sequence setup, reported beside it);
# the path tracer's is its render as it reports it (BVH and paths; no per-sequence setup to
# amortize). Neither includes loading the scene.
# Needs ../shared/scenes (skips without). Usage: bench/measure-equal-error.sh [path/to/vct] [R]
set -euo pipefail
cd "$(dirname "$0")/.."
vct=${1:-build/dev/src/apps/vct}
res=${2:-256}
scene=bench/sponza-sun.json
if [[ ! -f ../shared/scenes/crytek-sponza/sponza.obj ]]; then
  echo "measure-equal-error.sh: ../shared/scenes/crytek-sponza/sponza.obj is absent; skipping"
  exit 0
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
small=(--width 320 --height 180)
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), commit $(git rev-parse --short HEAD), $(date -u +%F); $scene 320x180, 1 bounce"

# TRUTH=file.exr re-uses a ground truth rendered before (it takes minutes), else it is rendered.
truth=${TRUTH:-$out/truth.exr}
[[ -f "$truth" ]] || "$vct" render "$scene" "${small[@]}" --mode reference --spp 1024 --bounces 1 -o "$truth" 2>/dev/null
row() {  # name seconds image
  "$vct" compare "$3" "$truth" | python3 -c '
import json, sys
d = json.load(sys.stdin)
cells = [sys.argv[1], "%.3f" % float(sys.argv[2])] + ["%.4f" % d[k] for k in ("mae_rel", "relmse", "ssim")]
print("| " + " | ".join(cells) + " |")' "$1" "$2"
}
echo "| renderer | seconds | mae_rel | relmse | SSIM |"
echo "| --- | --- | --- | --- | --- |"
for sky in rays cones; do
  args=("$scene" "${small[@]}" --aa 4 --voxel-res "$res" --sky-light "$sky")
  "$vct" render "${args[@]}" -o "$out/vct.exr" 2>/dev/null
  frame=$("$vct" bench "${args[@]}" --frames 3 --json 2>/dev/null |
    python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["frame_ms"] / 1e3, "%.2f" % (sum(j["setup"].values()) / 1e3))')
  row "vct R=$res --sky-light $sky, frame (setup ${frame#* } s)" "${frame%% *}" "$out/vct.exr"
done
for spp in 1 2 4 8 16 32 64; do
  # The render's own seconds, as vct prints them (BVH and tracing; the scene's loading is left out,
  # as it is from the cone tracer's frame).
  t=$("$vct" render "$scene" "${small[@]}" --mode reference --spp $spp --bounces 1 --seed 77 -o "$out/r.exr" 2>&1 |
    sed -n 's/.*spp, \([0-9.]*\) s.*/\1/p' | tail -1)
  row "reference $spp spp" "$t" "$out/r.exr"
done
