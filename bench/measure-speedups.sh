#!/usr/bin/env bash
# Before/after figures of a change, for its commit message: the same vct bench runs and Google
# Benchmark stages with two builds, one after the other (run it on a quiet machine: every figure is
# a wall-clock median on all cores). Needs ../shared/scenes for the Sponza rows (skips them without).
# Usage: [ROUNDS=N] bench/measure-speedups.sh OLD_BUILD_DIR NEW_BUILD_DIR
#   each dir holds src/apps/vct and (optionally) bench/vct_benchmarks, e.g. build/dev
#   ROUNDS (default 3): each row runs old, new, old, new, … and reports the median over the rounds
#   of each run's medians (this VM's speed drifts by 10–20 % over minutes; alternating shares it).
set -euo pipefail
cd "$(dirname "$0")/.."
old=${1:?usage: bench/measure-speedups.sh OLD_BUILD_DIR NEW_BUILD_DIR}
new=${2:?usage: bench/measure-speedups.sh OLD_BUILD_DIR NEW_BUILD_DIR}
sponza="$PWD/../shared/scenes/crytek-sponza/sponza.obj"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), date $(date -u +%F)"

# name | vct bench arguments
runs=("cornell-720p-R256-moving|cornell --width 1280 --height 720 --voxel-res 256 --frames 5")
if [[ -f "$sponza" ]]; then
  runs+=("sponza-180p-R512-moving-sun|bench/sponza-sun-nosky.json --width 320 --height 180 --voxel-res 512 --frames 3"
         "sponza-360p-R256-camera|bench/sponza-sun-nosky.json --width 640 --height 360 --voxel-res 256 --frames 5 --static-light"
         "sponza-360p-R512-camera-half|bench/sponza-sun-nosky.json --width 640 --height 360 --voxel-res 512 --frames 5 --static-light --gather-scale 2"
         "sponza-glossy-720p-R512-moving-sun|bench/sponza-glossy.json --width 1280 --height 720 --voxel-res 512 --frames 3")
else
  echo "measure-speedups.sh: $sponza is absent; only the Cornell rows (the shared scenes are not in the repo)"
fi

rounds=${ROUNDS:-3}
for run in "${runs[@]}"; do
  name=${run%%|*}
  read -r -a args <<<"${run#*|}"
  for ((k = 0; k < rounds; ++k)); do
    for side in old new; do
      dir=$old; [[ $side == new ]] && dir=$new
      "$dir/src/apps/vct" bench "${args[@]}" --json >"$out/$name.$side.$k.json" 2>/dev/null
    done
  done
done
for side in old new; do
  dir=$old; [[ $side == new ]] && dir=$new
  if [[ -x "$dir/bench/vct_benchmarks" ]]; then
    # Before 2026-12-12's fix, SecondBounce did not forget the light between iterations: no bounce
    # was gathered, its manual time was ~0 and it ran for many minutes. Leave it to the new build.
    filter=.; [[ $side == old ]] && filter=-SecondBounce
    "$dir/bench/vct_benchmarks" --benchmark_format=json --benchmark_filter="$filter" >"$out/gbench.$side.json" \
      2>/dev/null || true
  fi
done

python3 - "$out" "$rounds" "${runs[@]}" <<'PY'
import json, os, statistics, sys
out, rounds, runs = sys.argv[1], int(sys.argv[2]), [r.split("|")[0] for r in sys.argv[3:]]

def merged(name, side):
    # The median over the rounds of every figure (frame, stages, setup); counts from round 0.
    js = [json.load(open(os.path.join(out, f"{name}.{side}.{k}.json"))) for k in range(rounds)]
    j = dict(js[0])
    j["frame_ms"] = statistics.median(x["frame_ms"] for x in js)
    for key in ("stages", "setup"):
        j[key] = {s: statistics.median(x.get(key, {}).get(s, 0.0) for x in js) for s in js[0].get(key, {})}
    return j

cols = ["frame", "gbuffer", "inject", "filter", "direct", "gather_diffuse", "gather_glossy", "setup voxelize",
        "setup build"]
print("| run | build | " + " | ".join(cols) + " | lookups/sample |")
print("| --- | --- | " + " | ".join("---" for _ in cols) + " | --- |")
for name in runs:
    for side in ("old", "new"):
        j = merged(name, side)
        st, setup = j["stages"], j.get("setup", {})
        vals = [j["frame_ms"]] + [setup.get(c[6:], 0.0) if c.startswith("setup ") else st.get(c, 0.0) for c in cols[1:]]
        look = j.get("cone_lookups", 0) / max(1, j.get("gathered_samples", 0)) if "cone_lookups" in j else None
        cells = " | ".join(f"{v:,.0f}" for v in vals)
        print(f"| {name} | {side} | {cells} | {'' if look is None else f'{look:.1f}'} |")
g = {}
for side in ("old", "new"):
    p = os.path.join(out, f"gbench.{side}.json")
    if os.path.exists(p) and os.path.getsize(p) > 0:
        g[side] = {b["name"]: b["real_time"] for b in json.load(open(p))["benchmarks"]}
if len(g) == 2:
    print("\n| Google Benchmark stage | old ms | new ms | new / old |")
    print("| --- | --- | --- | --- |")
    for name, t in g["old"].items():
        if name in g["new"]:
            print(f"| {name.replace('/real_time', '')} | {t:.2f} | {g['new'][name]:.2f} | {g['new'][name] / t:.2f} |")
PY
