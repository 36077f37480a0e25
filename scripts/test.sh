#!/usr/bin/env bash
# Checks the code's formatting (scripts/check-format.sh), builds asperity and runs every test
# (unit, CLI, install, POV-Ray, Blender), then the unit and CLI tests again in a second tree
# under AddressSanitizer and UndefinedBehaviorSanitizer (leaks included), then a short run of
# each libFuzzer target (scripts/fuzz.sh). Installs missing system packages first.
# Usage: scripts/test.sh [build-dir]
#   ASPERITY_SKIP_SANITIZERS=1 skips the second pass, ASPERITY_SKIP_FUZZ=1 the fuzzing.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
bash scripts/install-deps.sh
bash scripts/check-format.sh
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build"
ctest --test-dir "$build" --output-on-failure -j "$(nproc)" --timeout 600

if [ "${ASPERITY_SKIP_SANITIZERS:-0}" != 1 ]; then
  san="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  # No Python module here: an instrumented extension cannot load into an uninstrumented
  # python3 or Blender (ASan's runtime must come first); the first pass tests it.
  cmake -S . -B "$build-sanitizers" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DASPERITY_BUILD_BENCH=OFF \
    -DASPERITY_BUILD_PYTHON=OFF \
    -DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="$san" -DCMAKE_SHARED_LINKER_FLAGS="$san"
  cmake --build "$build-sanitizers"
  # The renderer comparisons repeat the same asperity code at larger sizes (and the install
  # test would link a consumer against the instrumented library): the first pass covers them.
  # So do the real-folder cases (their time is POV-Ray's and Blender's, not asperity's), the
  # mesh files' check (Blender, admesh) and the bundled scenes' meshes (the analytic shapes'
  # stay in).
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir "$build-sanitizers" --output-on-failure -j "$(nproc)" --timeout 900 \
      -E 'install|Pov|Blender|harness|slurm|Injection|real_folders|mesh\.formats|BundledMesh'
fi

if [ "${ASPERITY_SKIP_FUZZ:-0}" != 1 ]; then
  scripts/fuzz.sh --runs 1500
fi
