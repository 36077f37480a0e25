#!/usr/bin/env bash
# The main job: builds asperity, then runs the comparison harness over every bundled scene
# (a scene with a [sweep] at each of its points): asperity's own tracer, POV-Ray (from the
# POV-Ray export), Blender (Volume to Mesh of the VDB) and Blender rendering asperity's mesh,
# in the shaded, normal and depth modes (and the volume mode for scenes with a medium) at 96 px
# on the longer side, compared pairwise and checked against each scene's [expect.*] lines.
# Open report/index.html (or the folder given) in a browser; report/summary.json has every
# number. 11 min 6 s on 2 cores (2026-12-18, 358 jobs); a second run reuses every job whose
# inputs have not changed.
# Usage: scripts/demo.sh [report-dir] [more harness options, e.g. --size 128]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-report}
shift || true
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build
build/cli/asperity harness scenes -o "$out" "$@"
