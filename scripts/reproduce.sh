#!/usr/bin/env bash
# Set up, build and run the main job: the Table 1 reproduction sweep (4 controllers x 20 seeds
# on the paper's scenario), printing our table next to the paper's.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
"${BUILD_DIR:-build}"/dobibs-sim sweep configs/paper/table1.yaml -o results/table1 "$@"
