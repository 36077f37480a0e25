#!/usr/bin/env bash
# The main job: builds asperity, then for every bundled scene prints what the field is
# (graph size, Lipschitz bound, range), plots its slices and renders its surface (256², EXR
# with every AOV plus a PNG) into out/ (or the folder given).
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
  if grep -q '^surface *=' "$scene"; then
    build/harness/asperity render "$scene" --size 256 256 -q -o "$out/$name.exr"
    oiiotool "$out/$name.exr" --ch R,G,B,A -d uint16 -o "$out/$name.png"  # the picture alone
  fi
done
echo
echo "demo: plots (*-plot.png) and renders (*.exr with every AOV, *.png) in $out/"
