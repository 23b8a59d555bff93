#!/usr/bin/env bash
# Install what is missing (Debian 12 / Ubuntu packages) and build dobibs-sim into build/.
# Usage: scripts/setup.sh [--target NAME]... [--packages-only] [extra cmake args]
#        (as root, or with sudo available)
#   --target NAME  build only NAME and what it needs (repeatable); default: every target (the CLI,
#                  the tests, the benchmarks). The configuration is the same either way, so a later
#                  call without --target builds the rest in the same build directory.
#   --packages-only  install what is missing and stop (no configure, no build)
set -euo pipefail
cd "$(dirname "$0")/.."

targets=()
packages_only=0
while [ $# -gt 0 ]; do
  case $1 in
    --target)
      [ $# -ge 2 ] || { echo "setup.sh: error: --target needs a target name" >&2; exit 2; }
      targets+=(--target "$2"); shift 2 ;;
    --packages-only) packages_only=1; shift ;;
    *) break ;;
  esac
done

PACKAGES=(build-essential cmake pkg-config git
          libeigen3-dev libsundials-dev libyaml-cpp-dev libcli11-dev libhdf5-dev hdf5-tools
          libgtest-dev libbenchmark-dev nlohmann-json3-dev clang-format
          python3-numpy python3-h5py python3-matplotlib python3-scipy
          python3-yaml python3-pip python3-setuptools  # dobibs Python package: config(), pip install
          python3-dev pybind11-dev python3-pybind11  # the extension module dobibs._core
          python3-pil ffmpeg)                        # dobibs.animate: GIF (Pillow), MP4 (ffmpeg)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing ${missing[*]}" >&2
  $SUDO apt-get update -q >&2
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}" >&2
fi

[ "$packages_only" = 0 ] || exit 0

BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release "$@" >&2
cmake --build "$BUILD_DIR" -j "$(nproc)" "${targets[@]}" >&2
