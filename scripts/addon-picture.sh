#!/usr/bin/env bash
# Renders docs/images/blender-addon.png through the Blender add-on (scripts/addon_picture.py)
# from a build (default: build), with the add-on installed into a scratch folder.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
BLENDER_USER_SCRIPTS=$scratch/scripts BLENDER_USER_CONFIG=$scratch/config \
  blender -b --factory-startup --python-exit-code 1 --python scripts/addon_picture.py -- \
  "$build/python/asperity_blender.zip" scenes/hypertexture-sphere.toml docs/images/blender-addon.png |
  grep -E '^panel:|Error'
