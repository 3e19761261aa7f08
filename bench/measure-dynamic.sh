#!/usr/bin/env bash
# The dynamic-scene figures of docs/PERFORMANCE.md: per-frame cost of the octree update for a
# moving object in Crytek Sponza (a UV sphere of 5K, 20K, 50K triangles crossing the atrium) vs
# the full build of the first frame, and the per-frame light cost with 4 spot lights of which 0, 1,
# 2 or 4 move (static geometry; a point light's six views cost 10 s each at R = 512). Needs ../shared/scenes (skips without).
# Usage: bench/measure-dynamic.sh [path/to/vct] [R]   (default build/release/src/apps/vct, 512)
set -euo pipefail
cd "$(dirname "$0")/.."
vct=${1:-build/release/src/apps/vct}
res=${2:-512}
sponza="$PWD/../shared/scenes/crytek-sponza/sponza.obj"
if [[ ! -f "$sponza" ]]; then
  echo "measure-dynamic.sh: $sponza is absent; skipping (the shared scenes are not in the repo)"
  exit 0
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), commit $(git rev-parse --short HEAD), $(date -u +%F), R=$res"

summary() {  # frame 0 (full build) vs the median of the later frames, per stage
  python3 - "$1" <<'PY'
import json, statistics, sys
frames = json.load(open(sys.argv[1]))["frames"]
first, rest = frames[0]["ms"], [f["ms"] for f in frames[1:]]
stages = ["octree", "voxelize", "build", "inject", "filter", "rays", "gbuffer", "direct", "gather"]
med = {s: statistics.median(r.get(s, 0.0) for r in rest) for s in stages}
print("  stage      frame0_ms  later_median_ms")
for s in stages:
    print(f"  {s:10s} {first.get(s, 0.0):9.1f}  {med[s]:9.1f}")
print(f"  total      {frames[0]['total_ms']:9.1f}  {statistics.median(f['total_ms'] for f in frames[1:]):9.1f}")
PY
}

for tris in 5000 20000 50000; do
  n=$(python3 bench/make-sphere.py "$tris" "$out/sphere.obj")
  cat >"$out/scene.json" <<JSON
{
  "camera": {"position": [-11, 2.0, -0.4], "target": [0, 3.5, 0.3], "up": [0, 1, 0], "fov_y_deg": 60},
  "lights": [{"type": "directional", "direction": [0.25, -1, 0.15], "irradiance": [20, 19, 17]}],
  "meshes": [
    {"file": "$sponza", "scale": 0.01},
    {"file": "$out/sphere.obj", "dynamic": true, "material": {"albedo": [0.8, 0.3, 0.2]},
     "animation": {"keys": [{"t": 0, "translate": [-6, 1.5, 0]}, {"t": 4, "translate": [6, 1.5, 0]}]}}
  ]
}
JSON
  echo "== moving sphere, $n triangles, 320x180, R=$res, frames 0..5 at 24 fps"
  "$vct" render "$out/scene.json" --voxel-res "$res" --width 320 --height 180 --frames 0:5 --fps 24 \
    -o "$out/f_%02d.png" --stats-json "$out/stats.json" >/dev/null 2>&1
  summary "$out/stats.json"
done

for moving in 0 1 2 4; do
  python3 - "$sponza" "$moving" >"$out/lights.json" <<'PY'
import json, sys
sponza, moving = sys.argv[1], int(sys.argv[2])
lights = []
for k in range(4):  # four spot lights along the atrium, the first `moving` of them animated
    x = -8 + 16 * k / 3
    light = {"type": "spot", "position": [x, 8, 0], "direction": [0, -1, 0], "intensity": [300, 280, 250],
             "inner_deg": 25, "outer_deg": 35}
    if k < moving:
        light["animation"] = {"keys": [{"t": 0, "position": [x, 8, -1.5]}, {"t": 4, "position": [x, 8, 1.5]}]}
    lights.append(light)
print(json.dumps({"camera": {"position": [-11, 2.0, -0.4], "target": [0, 3.5, 0.3], "up": [0, 1, 0], "fov_y_deg": 60},
                  "lights": lights, "meshes": [{"file": sponza, "scale": 0.01}]}))
PY
  echo "== 4 spot lights, $moving of them moving, static Sponza, 320x180, R=$res, frames 0..3 at 24 fps"
  "$vct" render "$out/lights.json" --voxel-res "$res" --width 320 --height 180 --frames 0:3 --fps 24 \
    -o "$out/l_%02d.png" --stats-json "$out/stats.json" >/dev/null 2>&1
  summary "$out/stats.json"
done
