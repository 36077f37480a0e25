#!/usr/bin/env bash
# The main job: builds asperity, then for every bundled scene prints what the field is
# (graph size, Lipschitz bound, range) and plots its slices into out/ (or the folder given).
# Usage: scripts/demo.sh [out-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out}
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build
mkdir -p "$out"
for scene in scenes/*.toml scenes/*/*.toml; do
  name=$(basename "$scene" .toml)
  echo
  build/harness/asperity info "$scene"
  build/harness/asperity plot "$scene" -o "$out/$name-plot.png"
done
echo
echo "demo: plots in $out/"
