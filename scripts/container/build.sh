#!/bin/bash
# Build dobibs-sim from the source tree SRC and install it under PREFIX (bin/dobibs-sim, the
# bundled configs and the SLURM templates in share/dobibs-sim/): the build stage of the
# Containerfile, and of scripts/container/rootfs_test.sh --build. Tests, benchmarks and Python are
# not built. Needs the packages of build-packages.txt.
#
# Usage: scripts/container/build.sh SRC PREFIX [BUILD_DIR]
set -euo pipefail
if [[ $# -lt 2 || $# -gt 3 ]]; then
  echo "usage: $0 SRC PREFIX [BUILD_DIR]" >&2
  exit 2
fi
SRC=$1
PREFIX=$2
BUILD=${3:-$(mktemp -d /tmp/dobibs-build.XXXXXX)}
cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DDOBIBS_BUILD_TESTS=OFF \
  -DDOBIBS_BUILD_BENCH=OFF
cmake --build "$BUILD" -j "$(nproc)" --target dobibs-sim
cmake --install "$BUILD" --prefix "$PREFIX"
"$PREFIX/bin/dobibs-sim" --version
