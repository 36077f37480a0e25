#!/usr/bin/env bash
# Installs every system dependency of asperity from Debian packages.
# Idempotent and non-interactive: packages already present are skipped, so a second run
# costs one dpkg query. Run as root (or with sudo available).
set -euo pipefail

packages=(
  # build (clang: the libFuzzer targets)
  cmake ninja-build g++ pkg-config clang-14 libclang-rt-14-dev clang-format
  # libraries (docs/renderers.md: OpenVDB's headers need Boost, find_package(OpenVDB) needs iostreams)
  libopenimageio-dev openimageio-tools
  libopenvdb-dev libboost-dev libboost-iostreams-dev
  libtbb-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev python3
  # meshes: the QEF solver (Eigen), the five mesh formats (Assimp), STL checks in the tests (admesh)
  libeigen3-dev libassimp-dev admesh
  # the Python module (pybind11; numpy arrays; its tests under pytest)
  pybind11-dev python3-dev python3-numpy python3-pytest
  # the renderers under comparison
  povray blender python3-openvdb
  # the harness report's screenshot test: headless Chromium
  chromium fonts-dejavu-core
  # sweeps in the report: plots (gnuplot), an animation's videos (ffmpeg)
  gnuplot-nox ffmpeg
  # the Slurm executor's test: a one-node cluster on this machine
  slurm-wlm munge
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
