#!/usr/bin/env bash
# Set up, build and run the main job: the Table 1 reproduction sweep (the paper's 4 controllers
# plus the SE(3) and PX4-style baselines, marked "not in the paper", x 20 paired seeds on the
# paper's Section 4 scenario), printing our table next to the paper's and the paired differences
# against DOB-IBS (e.g. "IBS − DOB-IBS = … ± … m (paired, 20 seeds)"), then
# rendering Table 1 (Markdown, LaTeX) and Figures 3-8 into the output directory.
# Re-running resumes: completed runs are kept. Works from any directory; see --help.
set -euo pipefail

usage() {
  cat <<EOF
usage: $(basename "$0") [--no-setup] [-o OUT_DIR | OUT_DIR] [SWEEP_OPTIONS...] [-- SWEEP_OPTIONS...]

Runs the Table 1 sweep with the two baselines (configs/paper/table1-baselines.yaml: the
paper's four rows are those of configs/paper/table1.yaml, same seeds), prints the table, and writes
OUT_DIR/table1.md and .tex, OUT_DIR/figures/ (Figures 3-8) and the sweep's own outputs
(runs.csv, summary.csv, summary.md, summary.h5). Re-running resumes.

  OUT_DIR      output directory, relative to the current directory (default: results/table1
               in the checkout, which must then be writable)
  --no-setup   do not install packages or build: use the existing build (BUILD_DIR)
  -h, --help   this help

Any other option, and everything after --, goes to \`dobibs-sim sweep\` (e.g. -j 4, -q,
--set duration=30).

Environment:
  BUILD_DIR    the CMake build directory holding dobibs-sim (default: build; a relative path
               is taken relative to the checkout, as scripts/setup.sh does)

Without --no-setup it first runs scripts/setup.sh --target dobibs-sim, which installs missing
Debian packages (as root or with sudo) and builds the CLI into BUILD_DIR; the tests and
benchmarks are built by scripts/test.sh (or scripts/setup.sh) into the same directory.

Exit status: that of the sweep (0 ok, 2 bad input, 3 runs that failed, ...), or 2 for a
bad option or an unusable output directory.
EOF
}

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
setup=1
out=""
sweep_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --no-setup) setup=0; shift ;;
    -o|--output)
      [ $# -ge 2 ] || { echo "reproduce.sh: error: $1 needs a directory" >&2; exit 2; }
      out=$2; shift 2 ;;
    --) shift; sweep_args+=("$@"); break ;;
    -*) sweep_args+=("$@"); break ;;
    *)
      [ -z "$out" ] || { echo "reproduce.sh: error: two output directories ('$out', '$1')" >&2; exit 2; }
      out=$1; shift ;;
  esac
done

# The output directory: absolute, relative to where the script was called from.
if [ -z "$out" ]; then
  out="$repo/results/table1"
  probe="$repo/results"
  [ -d "$probe" ] || probe="$repo"
  if [ ! -w "$probe" ]; then
    echo "reproduce.sh: error: $probe is not writable; give an output directory:" \
         "$(basename "$0") /path/to/out" >&2
    exit 2
  fi
fi
case "$out" in /*) ;; *) out="$PWD/$out" ;; esac

build_dir=${BUILD_DIR:-build}
case "$build_dir" in /*) ;; *) build_dir="$repo/$build_dir" ;; esac
if [ "$setup" -eq 1 ]; then
  # Only the CLI: the table and figures need nothing else. scripts/test.sh builds the tests and
  # benchmarks later into the same build directory (same configuration, nothing rebuilt).
  BUILD_DIR="$build_dir" "$repo/scripts/setup.sh" --target dobibs-sim
elif [ ! -x "$build_dir/dobibs-sim" ]; then
  echo "reproduce.sh: error: --no-setup, but there is no $build_dir/dobibs-sim" \
       "(build first, run without --no-setup, or set BUILD_DIR)" >&2
  exit 2
fi

"$build_dir/dobibs-sim" sweep "$repo/configs/paper/table1-baselines.yaml" -o "$out" "${sweep_args[@]}"
echo
/usr/bin/python3 "$repo/scripts/table1.py" "$out" -o "$out/table1"
/usr/bin/python3 "$repo/scripts/figures.py" "$out" -o "$out/figures" >/dev/null
echo "Table 1: $out/table1.md and .tex; Figures 3-8: $out/figures/; all runs: $out/runs.csv"
