#!/usr/bin/env bash
# Set up, build and run the main job: the Table 1 reproduction sweep (4 controllers x 20 paired
# seeds on the paper's Section 4 scenario), printing our table next to the paper's, then
# rendering Table 1 (Markdown, LaTeX) and Figures 3-8 into results/table1/.
# Re-running resumes: completed runs are kept. Extra arguments go to `dobibs-sim sweep`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
out=results/table1
"${BUILD_DIR:-build}"/dobibs-sim sweep configs/paper/table1.yaml -o "$out" "$@"
echo
/usr/bin/python3 scripts/table1.py "$out" -o "$out/table1"
/usr/bin/python3 scripts/figures.py "$out" -o "$out/figures" >/dev/null
echo "Table 1: $out/table1.md and .tex; Figures 3-8: $out/figures/; all runs: $out/runs.csv"
