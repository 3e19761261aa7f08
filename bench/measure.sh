#!/usr/bin/env bash
# The figures of docs/PERFORMANCE.md for the foundation and the octree: path tracer throughput,
# Sponza load time and peak memory, octree build figures. Needs ../shared/scenes (skips without).
# Usage: bench/measure-foundation.sh [path/to/vct]   (default build/release/src/apps/vct)
set -euo pipefail
cd "$(dirname "$0")/.."
vct=${1:-build/release/src/apps/vct}
sponza=../shared/scenes/crytek-sponza/sponza.obj
out=$(mktemp -d)
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), commit $(git rev-parse --short HEAD), $(date -u +%F)"
echo "== reference path tracer, Cornell box (built-in), 1280x720, 16 spp, bounces 1"
$vct render --mode reference --width 1280 --height 720 --spp 16 --bounces 1 -o "$out/c.exr"
if [ ! -f "$sponza" ]; then echo "shared scenes absent: skipping Sponza"; exit 0; fi
echo "== load Sponza (vct info), wall time and peak memory"
/usr/bin/time -f "load: %e s wall, peak RSS %M KiB" $vct info "$sponza" > /dev/null
echo "== reference path tracer, Sponza + sun + sky, 1280x720, 4 spp, bounces 1"
/usr/bin/time -f "peak RSS %M KiB" $vct render bench/sponza-sun.json --mode reference --spp 4 --bounces 1 -o "$out/s.exr"
for r in 256 512 1024; do
  for a in false true; do
    echo "== octree, Sponza, R=$r anisotropic=$a"
    /usr/bin/time -f "peak RSS %M KiB" $vct info bench/sponza-sun.json --octree --voxel-res $r --anisotropic $a \
      | python3 -c 'import json,sys; o=json.load(sys.stdin)["octree"]; b=o["bytes"]; print(json.dumps({k:o[k] for k in ("resolution","anisotropic","fragments","nodes","bricks","ms")}), "node_pool MiB %.1f brick_pool MiB %.1f total MiB %.1f dense MiB %.1f ratio %.3f" % (b["node_pool"]/2**20, b["brick_pool"]/2**20, b["total"]/2**20, o["dense_bytes"]/2**20, b["total"]/o["dense_bytes"]))'
  done
done
for r in 64 128 256; do
  echo "== octree, Cornell box (CornellBox-Original.obj), R=$r anisotropic=true"
  $vct info ../shared/scenes/cornell-box/CornellBox-Original.obj --octree --voxel-res $r \
    | python3 -c 'import json,sys; o=json.load(sys.stdin)["octree"]; b=o["bytes"]; print(json.dumps({k:o[k] for k in ("resolution","fragments","nodes","bricks","ms")}), "total MiB %.2f dense MiB %.1f ratio %.4f" % (b["total"]/2**20, o["dense_bytes"]/2**20, b["total"]/o["dense_bytes"]))'
done
echo "== vct (cone tracing), built-in Cornell box, 1280x720, R=256, bounces 1"
$vct render --width 1280 --height 720 --voxel-res 256 --stats -o "$out/cv.png"
echo "== vct, Sponza + sun (no sky), 1280x720, R=512, bounces 1"
/usr/bin/time -f "peak RSS %M KiB" $vct render bench/sponza-sun-nosky.json --voxel-res 512 --stats -o "$out/sv.png"
echo "== vct, Sponza + sun + sky, 1280x720, R=256, bounces 1"
/usr/bin/time -f "peak RSS %M KiB" $vct render bench/sponza-sun.json --voxel-res 256 --stats -o "$out/sv2.png"
echo "== equal error, Cornell box 128x128, 1 bounce: vct vs the path tracer at increasing spp, against 4096 spp"
$vct render --width 128 --height 128 --mode reference --bounces 1 --spp 4096 -o "$out/truth.exr"
for r in 128 64; do
  $vct render --width 128 --height 128 --voxel-res $r -o "$out/v.exr"
  $vct compare "$out/v.exr" "$out/truth.exr"
done
for spp in 8 16 32 64 128 256 512; do
  $vct render --width 128 --height 128 --mode reference --bounces 1 --spp $spp --seed 77 -o "$out/r.exr"
  $vct compare "$out/r.exr" "$out/truth.exr"
done
