#!/usr/bin/env bash
# The quality report of docs/quality.md: vct against the path tracer per scene (bench/quality/),
# with the path tracer's images cached. bench/quality.py with its arguments; see its head for the
# definitions, the cache and the expected time (a first full run about 25 minutes on 2 cores).
# Usage: bench/quality.sh [--write] [--refresh] [--scenes a,b] [path/to/vct]
#   (default build/release/src/apps/vct; QUICK=1: a smoke test at 64 pixels wide, 32 spp;
#   VCT_QUALITY_CACHE: the cache, default ~/.cache/vct-quality)
set -euo pipefail
exec python3 "$(dirname "$0")/quality.py" "$@"
