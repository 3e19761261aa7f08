#!/usr/bin/env bash
# Every figure of docs/PERFORMANCE.md, measured again: bench/measure.py with its arguments
# (`--write` replaces the doc's tables; sections by name, e.g. `sun interactive`; `--help`).
# Needs the release build (cmake --preset release && cmake --build --preset release), python3, and
# ../shared/scenes for the Sponza sections (skipped without); Debian's blender for `cycles`.
set -euo pipefail
exec python3 "$(dirname "$0")/measure.py" "$@"
