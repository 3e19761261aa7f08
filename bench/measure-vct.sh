#!/usr/bin/env bash
# The figures of docs/PERFORMANCE.md for voxel cone tracing (--mode vct, --mode ao): per-stage
# milliseconds at 1280x720 on the built-in Cornell box and on Crytek Sponza (sun + sky, and with
# a glossy floor), isotropic vs anisotropic, 1 vs 2 bounces; the error against the path tracer
# beside each setting; and the equal-error comparison (how long the path tracer needs to reach
# the cone tracer's error). Needs ../shared/scenes for the Sponza part (skips it without).
# Usage: bench/measure-vct.sh [path/to/vct]   (default build/release/src/apps/vct)
set -euo pipefail
cd "$(dirname "$0")/.."
vct=${1:-build/release/src/apps/vct}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), commit $(git rev-parse --short HEAD), $(date -u +%F)"

stats() {  # render with --stats, print the stage lines and the total
  "$vct" render "$@" --stats 2>&1 | grep -E '^vct: ([a-z_]+ +[0-9.]+ ms|wrote)'
}
compare() {  # vct compare A B [--direct DA DB] [--block N], one JSON line
  "$vct" compare "$@" | python3 -c 'import json,sys; print(json.dumps(json.load(sys.stdin)))'
}

echo "== Cornell box (built-in), 1280x720"
"$vct" render --width 1280 --height 720 --mode reference --spp 256 --bounces 1 -o "$out/c_ref1.exr"
"$vct" render --width 1280 --height 720 --mode reference --spp 256 --bounces 0 --seed 3 -o "$out/c_ref0.exr"
"$vct" render --width 1280 --height 720 --mode reference --spp 256 --bounces 2 -o "$out/c_ref2.exr"
"$vct" render --width 1280 --height 720 --mode direct -o "$out/c_direct.exr"
for aniso in true false; do
  for b in 1 2; do
    echo "-- vct R=256 anisotropic=$aniso bounces=$b"
    stats --width 1280 --height 720 --voxel-res 256 --anisotropic $aniso --bounces $b -o "$out/c_v.exr"
    compare "$out/c_v.exr" "$out/c_ref$b.exr" --direct "$out/c_direct.exr" "$out/c_ref0.exr" --block 4
  done
done
echo "-- ao R=256"
stats --width 1280 --height 720 --voxel-res 256 --mode ao -o "$out/c_ao.png"

sponza=../shared/scenes/crytek-sponza/sponza.obj
if [ ! -f "$sponza" ]; then echo "shared scenes absent: skipping Sponza"; exit 0; fi
echo "== Sponza + sun + sky + glossy floor (bench/sponza-glossy.json), 1280x720"
for r in 256 512; do
  for aniso in true false; do
    echo "-- vct R=$r anisotropic=$aniso bounces=1"
    /usr/bin/time -f "peak RSS %M KiB" "$vct" render bench/sponza-glossy.json --voxel-res $r --anisotropic $aniso \
      --stats -o "$out/s_v.png" 2>&1 | grep -E '^vct: ([a-z_]+ +[0-9.]+ ms|wrote)|peak RSS'
  done
done
echo "-- vct R=256 bounces=2"
stats bench/sponza-glossy.json --voxel-res 256 --bounces 2 -o "$out/s_v2.png"
echo "-- ao R=256"
stats bench/sponza-glossy.json --voxel-res 256 --mode ao -o "$out/s_ao.png"

echo "== Sponza errors and equal error at 320x180 (aa 4; ground truth: the path tracer, 1024 spp)"
small=(--width 320 --height 180)
"$vct" render bench/sponza-sun.json "${small[@]}" --mode reference --spp 1024 --bounces 1 -o "$out/s_truth.exr"
"$vct" render bench/sponza-sun.json "${small[@]}" --mode reference --spp 1024 --bounces 0 --seed 3 -o "$out/s_truth0.exr"
"$vct" render bench/sponza-sun.json "${small[@]}" --mode direct --aa 4 -o "$out/s_direct.exr"
for r in 256 512; do
  for aniso in true false; do
    echo "-- vct R=$r anisotropic=$aniso"
    stats bench/sponza-sun.json "${small[@]}" --aa 4 --voxel-res $r --anisotropic $aniso -o "$out/s_v.exr"
    compare "$out/s_v.exr" "$out/s_truth.exr" --direct "$out/s_direct.exr" "$out/s_truth0.exr" --block 4
  done
done
echo "-- vct R=256 bounces=2 against the path tracer's bounces=2 (512 spp)"
"$vct" render bench/sponza-sun.json "${small[@]}" --mode reference --spp 512 --bounces 2 -o "$out/s_truth2.exr"
stats bench/sponza-sun.json "${small[@]}" --aa 4 --voxel-res 256 --bounces 2 -o "$out/s_v2.exr"
compare "$out/s_v2.exr" "$out/s_truth2.exr" --direct "$out/s_direct.exr" "$out/s_truth0.exr" --block 4
for spp in 1 2 4 8 16 32 64; do
  echo "-- reference $spp spp"
  "$vct" render bench/sponza-sun.json "${small[@]}" --mode reference --spp $spp --bounces 1 --seed 77 -o "$out/s_r.exr" 2>&1 | grep wrote
  compare "$out/s_r.exr" "$out/s_truth.exr" --direct "$out/s_direct.exr" "$out/s_truth0.exr" --block 4
done
