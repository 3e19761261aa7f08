#!/usr/bin/env bash
# Builds the release preset and runs the whole CTest suite. Installs missing packages first.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release
ctest --preset release -j"$(nproc)"
