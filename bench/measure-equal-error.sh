#!/usr/bin/env bash
# Equal error on Crytek Sponza (docs/PERFORMANCE.md): how long the reference path tracer needs to
# reach the cone tracer's image error, both against the path tracer at 1024 spp, in one run.
# The cone tracer's time is its frame in a sequence whose sun moves: vct bench of
# bench/sponza-sun-moving.json, the same scene with the sun's direction animated (24 frames/s), whose
# frame injects the moved sun and re-filters what its light changed (the sky's light, static, is
# not filtered again); the octree build and the sky's voxel gather are per-sequence setup, reported
# beside it, and so is the frame that re-filters all the light (vct bench of the still scene);
# the path tracer's is its render as it reports it (BVH and paths; no per-sequence setup to
# amortize). Neither includes loading the scene.
# Needs ../shared/scenes (skips without). Usage: bench/measure-equal-error.sh [path/to/vct] [R]
#   VARIANTS: vct's option sets, separated by ';' (default: the sky by rays, by the cones, and by
#   the cones with the diffuse gather at half resolution); AA (default 4): its samples per pixel.
#   The performance issue's 20× (docs/PERFORMANCE.md, "Speedups … 216d398 → 83c5c7e"):
#   AA=8 VARIANTS="--sky-light cones --gather-scale 2;--sky-light cones --gather-scale 4"
set -euo pipefail
cd "$(dirname "$0")/.."
vct=${1:-build/dev/src/apps/vct}
res=${2:-256}
scene=bench/sponza-sun.json
moving=bench/sponza-sun-moving.json  # the same at t = 0, its sun animated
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
print("| " + " | ".join(cells) + " |")' "$1" "$2" | tee -a "$out/rows.md"
}
echo "| renderer | seconds | mae_rel | relmse | SSIM |"
echo "| --- | --- | --- | --- | --- |"
aa=${AA:-4}
IFS=';' read -r -a variants <<<"${VARIANTS:---sky-light rays;--sky-light cones;--sky-light cones --gather-scale 2}"
for variant in "${variants[@]}"; do
  read -r -a options <<<"$variant"
  args=("$scene" "${small[@]}" --aa "$aa" --voxel-res "$res" "${options[@]}")
  "$vct" render "${args[@]}" -o "$out/vct.exr" 2>/dev/null
  frame=$("$vct" bench "$moving" "${args[@]:1}" --frames 5 --json 2>/dev/null |
    python3 -c 'import json,sys; j=json.load(sys.stdin); assert j["light_animation"]; print(j["frame_ms"] / 1e3, "%.2f" % (sum(j["setup"].values()) / 1e3))')
  all=$("$vct" bench "${args[@]}" --frames 3 --json 2>/dev/null |
    python3 -c 'import json,sys; print("%.3f" % (json.load(sys.stdin)["frame_ms"] / 1e3))')
  row "vct R=$res --aa $aa $variant, frame (setup ${frame#* } s; all light re-filtered: $all s)" "${frame%% *}" "$out/vct.exr"
done
for spp in 1 2 4 8 16 32 64; do
  # The render's own seconds, as vct prints them (BVH and tracing; the scene's loading is left out,
  # as it is from the cone tracer's frame).
  t=$("$vct" render "$scene" "${small[@]}" --mode reference --spp $spp --bounces 1 --seed 77 -o "$out/r.exr" 2>&1 |
    sed -n 's/.*spp, \([0-9.]*\) s.*/\1/p' | tail -1)
  row "reference $spp spp" "$t" "$out/r.exr"
done

# Where the path tracer reaches each vct row's error: its error interpolated log-log between the
# bracketing sample counts, its time linearly; the ratio is that time over vct's frame.
echo
echo "| vct | path tracer at vct's mae_rel: spp, s, × vct | at vct's SSIM: spp, s, × vct |"
echo "| --- | --- | --- |"
python3 - "$out/rows.md" <<'PY'
import math, sys
rows = [[c.strip() for c in l.strip().strip("|").split("|")] for l in open(sys.argv[1])]
ref = [(int(r[0].split()[1]), float(r[1]), float(r[2]), float(r[4])) for r in rows if r[0].startswith("reference")]
def reach(column, target, falling):
    for a, b in zip(ref, ref[1:]):
        x, y = a[column], b[column]
        if (falling and x >= target >= y) or (not falling and x <= target <= y):
            f = math.log(x / target) / math.log(x / y) if falling else (target - x) / (y - x)
            spp = a[0] * (b[0] / a[0]) ** f
            return spp, a[1] + (spp - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
    return None
for r in rows:
    if not r[0].startswith("vct"):
        continue
    t, cells = float(r[1]), [r[0]]
    for column, falling, value in ((2, True, float(r[2])), (3, False, float(r[4]))):
        hit = reach(column, value, falling)
        cells.append("%.1f spp, %.2f s, **%.1f×**" % (hit[0], hit[1], hit[1] / t) if hit else "beyond 64 spp")
    print("| " + " | ".join(cells) + " |")
PY
