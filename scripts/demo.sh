#!/usr/bin/env bash
# Renders the built-in Cornell box to out/demo.png. Installs missing packages and builds first.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release --target vct
./build/release/src/apps/vct render -o out/demo.png "$@"
