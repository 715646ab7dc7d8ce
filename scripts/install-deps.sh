#!/usr/bin/env bash
# Installs every package machtex needs to build and test, from Debian 12's archive.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libglm-dev libembree-dev libtbb-dev libeigen3-dev
  libopenmesh-dev libosd-dev libopenvdb-dev libboost-iostreams-dev
  libopenimageio-dev openimageio-tools zlib1g-dev
  libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  slurm-wlm munge  # the cluster tests start a one-node Slurm (tests/cluster/)
  pybind11-dev python3-dev python3-numpy python3-pytest
  python3-pip python3-venv python3-setuptools python3-wheel  # pip install --no-build-isolation ./python
  chromium
  clang-14 libclang-rt-14-dev llvm-14  # the fuzz targets: libFuzzer, its sanitizers, llvm-symbolizer
)
# The browser tests (label web) also need node and npm: Debian's, unless the machine already has
# them (from another source whose nodejs package conflicts with Debian's npm).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  packages+=(nodejs npm)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
as_root=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to run apt-get" >&2; exit 1; }
  as_root=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
