#!/usr/bin/env bash
# Set up, build and run the whole test suite (unit, CLI, script and HDF5 read-back tests).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cd "${BUILD_DIR:-build}"
ctest --output-on-failure -j "$(nproc)" --timeout 600
