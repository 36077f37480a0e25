#!/usr/bin/env bash
# Installs the build into a temporary prefix, then configures, builds and runs a separate
# project that uses find_package(asperity) and the installed binary.
#   check_install.sh BUILD CONSUMER [PYTHON]
set -eu
build=$1
consumer=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
test -x "$work/prefix/bin/asperity"
test -f "$work/prefix/include/asperity/field/field.h"
"$work/prefix/bin/asperity" --help >/dev/null
# The Python module, from the installed tree alone (its RPATH finds the installed libraries),
# when the build has it: the third argument is the interpreter it was built for.
if [ -n "${3:-}" ]; then
  module=$(find "$work/prefix" -name 'asperity.cpython-*.so' | head -1)
  test -n "$module"
  test -f "$work/prefix/share/asperity/asperity_blender.zip"
  (cd "$work" && PYTHONPATH=$(dirname "$module") "$3" -c \
    "import asperity; assert asperity.parse('[fields]\nsurface = \"sphere(radius = 1)\"\n').field('surface').values([0.0, 0.0, 0.0]) == -1")
fi
cmake -S "$consumer" -B "$work/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/consumer" >/dev/null
"$work/consumer/consumer"
