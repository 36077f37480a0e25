#!/usr/bin/env bash
# The main job: builds asperity, then runs the comparison harness over every bundled scene:
# asperity's own tracer, POV-Ray (from the POV-Ray export) and Blender (from the VDB export)
# in the shaded, normal and depth modes at 96 px on the longer side, compared pairwise and checked against each
# scene's [expect.*] lines. Open report/index.html (or the folder given) in a browser;
# report/summary.json has every number. About 4½ minutes on 2 cores; a second run reuses every
# job whose inputs have not changed.
# Usage: scripts/demo.sh [report-dir] [more harness options, e.g. --size 128]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-report}
shift || true
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build
build/cli/asperity harness scenes -o "$out" "$@"
