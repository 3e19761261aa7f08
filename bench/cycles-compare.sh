#!/usr/bin/env bash
# vct frame time vs Blender Cycles at 1 and 4 samples per pixel on the same scene JSON: one table.
# vct: `vct bench SCENE --frames 3 --json` (median of 3 frames after a warm-up; the BVH and the
# octree are untimed setup). Cycles: bench/cycles_scene.py renders the scene REPEAT times with
# persistent data; "frame ms" is the median of the calls after the first (sampling, as the scene's
# BVH and textures are kept), "first ms" the first call (scene sync + BVH build + textures +
# sampling), "setup ms" the Python scene import. Both use every core. Cycles at N spp is a noisy
# image, not vct's quality: this compares costs, not errors (see the head of cycles_scene.py for
# how the scene is mapped and how closely the images agree).
# Needs `blender` on PATH (Debian: apt-get install blender) and the scene's mesh files (the
# Sponza scene of ../shared/scenes); skips with exit 0 without either.
# Usage: bench/cycles-compare.sh [path/to/vct] [scene.json]
#   (default build/dev/src/apps/vct, bench/sponza-glossy.json at 1280x720, R = 512, 1 bounce;
#   WIDTH, HEIGHT, RES, BOUNCES, SPPS="1 4", REPEAT=3 override the settings; VCT_ARGS adds options
#   to vct bench, e.g. VCT_ARGS="--sky-light cones")
set -euo pipefail
cd "$(dirname "$0")/.."
vct=${1:-build/dev/src/apps/vct}
scene=${2:-bench/sponza-glossy.json}
width=${WIDTH:-1280}
height=${HEIGHT:-720}
res=${RES:-512}
bounces=${BOUNCES:-1}
spps=${SPPS:-1 4}
read -r -a vctArgs <<<"${VCT_ARGS:-}"
repeat=${REPEAT:-3}

if ! command -v blender >/dev/null 2>&1; then
  echo "cycles-compare.sh: blender is not on PATH; skipping (Debian: apt-get install blender)"
  exit 0
fi
missing=$(python3 - "$scene" <<'PY'
import json, os, sys
path = sys.argv[1]
if not os.path.isfile(path):
    print(path)
    sys.exit()
base = os.path.dirname(path)
for m in json.load(open(path)).get("meshes", []):
    f = m["file"] if os.path.isabs(m["file"]) else os.path.join(base, m["file"])
    if not os.path.isfile(f):
        print(os.path.normpath(f))
        break
PY
)
if [[ -n "$missing" ]]; then
  echo "cycles-compare.sh: $missing is absent; skipping (the shared scenes are not in the repo)"
  exit 0
fi
if ! "$vct" bench --help 2>/dev/null | grep -q -- '--json'; then
  echo "cycles-compare.sh: $vct is missing or has no 'bench --json'; build it first" >&2
  exit 1
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

"$vct" bench "$scene" --width "$width" --height "$height" --voxel-res "$res" --bounces "$bounces" \
  --frames 3 "${vctArgs[@]}" --json >"$out/vct.json" 2>"$out/vct.log" || { cat "$out/vct.log" >&2; exit 1; }
for spp in $spps; do
  blender -b --factory-startup --python bench/cycles_scene.py -- "$scene" --out "$out/cycles_$spp.png" \
    --spp "$spp" --bounces "$bounces" --width "$width" --height "$height" --repeat "$repeat" \
    --json "$out/cycles_$spp.json" >"$out/blender_$spp.log" 2>&1 || { tail -20 "$out/blender_$spp.log" >&2; exit 1; }
done

commit=${COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
# shellcheck disable=SC2086  # $spps is a list: one argument per sample count
python3 - "$out" "$scene" "$commit" $spps <<'PY'
import datetime, json, os, sys
out, scene, commit, spps = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
v = json.load(open(os.path.join(out, "vct.json")))
cy = {s: json.load(open(os.path.join(out, f"cycles_{s}.json"))) for s in spps}
cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
first = next(iter(cy.values()))
print(f"machine: {os.cpu_count()} cores, {cpu}, commit {commit}, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d}, "
      f"Blender {first['blender']}")
print(f"scene: {scene}, {v['width']}x{v['height']}, {v['bounces']} bounce(s), {first['triangles']:,} triangles")
print(f"{'renderer':28s} {'frame ms':>10s} {'ms/spp':>9s} {'x vct':>7s} {'first ms':>10s} {'setup ms':>10s} {'threads':>7s}")
vf = v["frame_ms"]
setup = sum(v["setup"].values())
print(f"{'vct (R=' + str(v['voxel_res']) + ', sky ' + v.get('sky_light', 'rays') + ')':28s} {vf:10.1f} {'':>9s} {1.0:7.2f} {'':>10s} "
      f"{setup:10.1f} {v['threads']:7d}")
for s, c in cy.items():
    warm = c["warm_render_s"] if c["warm_render_s"] is not None else c["first_render_s"]
    ms = 1e3 * warm
    print(f"{'Cycles ' + s + ' spp':28s} {ms:10.1f} {ms / int(s):9.1f} {ms / vf:7.2f} "
          f"{1e3 * c['first_render_s']:10.1f} {1e3 * c['import_s']:10.1f} {c['threads']:7d}")
print("vct setup = " + ", ".join(f"{k} {ms:.0f}" for k, ms in v["setup"].items()) + " ms (untimed per frame);"
      " Cycles 'first ms' adds sync + BVH + texture loading to the sampling; x vct = frame ms / vct's")
PY
