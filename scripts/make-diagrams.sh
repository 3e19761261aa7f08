#!/usr/bin/env bash
# Renders the diagrams of docs/images/ from their Graphviz sources: each docs/images/NAME.dot
# becomes docs/images/NAME.svg (the file the docs show; commit it with its source).
#
# Needs Debian's graphviz (`apt-get install graphviz`: the `dot` program). It is a tool for the docs
# only, not a build dependency, so scripts/install-deps.sh does not install it. The layout depends a
# little on the graphviz version and the fonts (fontconfig maps Helvetica to DejaVu Sans on Debian).
#
#   bash scripts/make-diagrams.sh              # every docs/images/*.dot → .svg
#   bash scripts/make-diagrams.sh --png DIR    # also NAME.png in DIR, to look at (not committed)
set -euo pipefail
cd "$(dirname "$0")/.."

png_dir=""
if [ "${1:-}" = "--png" ]; then
  png_dir="${2:?--png needs a directory}"
  mkdir -p "$png_dir"
elif [ $# -gt 0 ]; then
  echo "usage: $0 [--png DIR]" >&2
  exit 1
fi

if ! command -v dot >/dev/null 2>&1; then
  echo "make-diagrams: 'dot' is missing: apt-get install graphviz (Debian's package)" >&2
  exit 2
fi

shopt -s nullglob
sources=(docs/images/*.dot)
if ((${#sources[@]} == 0)); then
  echo "make-diagrams: no docs/images/*.dot" >&2
  exit 2
fi
for src in "${sources[@]}"; do
  name="$(basename "$src" .dot)"
  out="docs/images/$name.svg"
  dot -Tsvg "$src" -o "$out.tmp"
  mv "$out.tmp" "$out"
  echo "make-diagrams: $src → $out ($(wc -c <"$out") bytes)"
  if [ -n "$png_dir" ]; then
    dot -Tpng -Gdpi=96 "$src" -o "$png_dir/$name.png"
    echo "make-diagrams: $src → $png_dir/$name.png"
  fi
done
