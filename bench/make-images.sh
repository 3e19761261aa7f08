#!/usr/bin/env bash
# The README's images (docs/images/): vct, the reference path tracer and their difference, on the
# built-in Cornell box (320x320) and on Crytek Sponza with sun and sky (480x270; skipped without
# ../shared/scenes).
# Usage: bench/make-images.sh [path/to/vct]   (default build/release/src/apps/vct)
set -euo pipefail
cd "$(dirname "$0")/.."
vct=${1:-build/release/src/apps/vct}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
img=docs/images
"$vct" render --width 320 --height 320 --voxel-res 128 --aa 4 -o "$out/cv.exr"
"$vct" render --width 320 --height 320 --mode reference --spp 1024 --bounces 1 -o "$out/cr.exr"
"$vct" compare "$out/cv.exr" "$out/cr.exr" --diff-image "$img/cornell-difference.png"
"$vct" render --width 320 --height 320 --voxel-res 128 --aa 4 -o "$img/cornell-vct.png"
"$vct" render --width 320 --height 320 --mode reference --spp 1024 --bounces 1 -o "$img/cornell-reference.png"
if [ ! -f ../shared/scenes/crytek-sponza/sponza.obj ]; then echo "shared scenes absent: skipping Sponza"; exit 0; fi
s=(bench/sponza-sun.json --width 480 --height 270)
"$vct" render "${s[@]}" --voxel-res 256 --aa 4 -o "$out/sv.exr"
"$vct" render "${s[@]}" --mode reference --spp 512 --bounces 1 -o "$out/sr.exr"
"$vct" compare "$out/sv.exr" "$out/sr.exr" --diff-image "$img/sponza-difference.png"
"$vct" render "${s[@]}" --voxel-res 256 --aa 4 -o "$img/sponza-vct.png"
"$vct" render "${s[@]}" --mode reference --spp 512 --bounces 1 -o "$img/sponza-reference.png"
