#!/usr/bin/env bash
# Set up, build and run the whole test suite: unit and closed-loop tests, CLI and script tests,
# HDF5 read-back, kill/resume and disk faults, a real single-node SLURM cluster, then the
# hardening stage (ASan+UBSan build running the tests and the malformed corpus; a bounded
# libFuzzer run on the config loader). DOBIBS_FUZZ_SECONDS (default 60) bounds the fuzzing;
# DOBIBS_SKIP_HARDENING=1 skips that stage.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
( cd "${BUILD_DIR:-build}" && ctest --output-on-failure -j "$(nproc)" --timeout 600 )
if [ "${DOBIBS_SKIP_HARDENING:-0}" != 1 ]; then
  scripts/hardening.sh "${DOBIBS_FUZZ_SECONDS:-60}"
fi
