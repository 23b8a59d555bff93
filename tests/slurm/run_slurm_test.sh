#!/bin/bash
# End-to-end test of sharded sweeps on a real SLURM cluster: starts a private single-node SLURM
# cluster (munged, slurmctld, slurmd) on localhost, everything under a temporary directory, and
# checks that tests/slurm/small_sweep.yaml, planned into several array jobs (--max-array 2) with
# the merge and report jobs and submitted with the generated submit.sh, gives exactly what a local
# run gives; that a failed shard cancels the merge job, the report job names it and the command
# the report gives completes the sweep.
#
# Usage: run_slurm_test.sh DOBIBS_SIM_BINARY     (as root; see tests/slurm/README.md)
# Exit: 0 all checks passed, 1 a check failed, 77 skipped (SLURM cannot be installed), 2 usage.
set -euo pipefail

if [[ $# -ne 1 ]]; then
  echo "usage: $0 DOBIBS_SIM_BINARY" >&2
  exit 2
fi
if [[ ! -x $1 ]]; then
  echo "$0: $1: not an executable" >&2
  exit 2
fi
BIN=$(realpath "$1")
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
SWEEP=$HERE/small_sweep.yaml
T0=$SECONDS

say() { printf '[slurm-test %3ds] %s\n' "$((SECONDS - T0))" "$*"; }

# The test may itself run inside a SLURM job (CI on a cluster): do not let that job's
# variables reach the local reference run or our private cluster.
while read -r v; do unset "$v"; done < <(compgen -e | grep -E '^(SLURM_|SBATCH_|SRUN_|SALLOC_)' || true)

# ---------------------------------------------------------------------------------------------
# 1. Packages, checks, cleanup
# ---------------------------------------------------------------------------------------------
# shellcheck source=cluster_lib.sh
. "$HERE/cluster_lib.sh"
skip() {
  echo "SKIP: $*"
  echo "SKIP: the SLURM cluster test did not run (exit 77)"
  exit 77
}
why=$(cluster_need_packages) || skip "$why"
[[ $(id -u) -eq 0 ]] || skip "must run as root (SlurmUser=root; slurmd needs root)"

PASSED=0
FAILED=0
SUMMARY_DONE=0
pass() { PASSED=$((PASSED + 1)); say "PASS: $*"; }
fail() { FAILED=$((FAILED + 1)); say "FAIL: $*"; }
summary() {
  SUMMARY_DONE=1
  echo "$PASSED passed, $FAILED failed"
}

T=$(mktemp -d /tmp/dobibs-slurm-test.XXXXXX)
STARTED=0

LAST_CMD=""
LAST_LINE=0
trap 'LAST_CMD=$BASH_COMMAND; LAST_LINE=$LINENO' ERR
on_exit() {
  local rc=$?
  set +e
  ((STARTED)) && cluster_stop "$T"
  if ((SUMMARY_DONE == 0)) && ((rc != 77)); then
    if ((rc != 0)) && [[ -n $LAST_CMD ]]; then  # a command failed outside a check (set -e)
      FAILED=$((FAILED + 1))
      say "FAIL: unexpected error (exit $rc) at line $LAST_LINE: $LAST_CMD"
    fi
    summary
  fi
  [[ -n ${KEEP_TMP:-} ]] && echo "kept $T" || rm -rf "$T"
  if ((rc == 0 && FAILED > 0)); then rc=1; fi
  exit "$rc"
}
trap on_exit EXIT
trap 'exit 130' INT TERM

# ---------------------------------------------------------------------------------------------
# 2. A private cluster under $T
# ---------------------------------------------------------------------------------------------
STARTED=1
if cluster_start "$T"; then
  pass "cluster up: node $CLUSTER_NODE idle and srun -n1 true works (slurmctld port $CLUSTER_PORT)"
else
  fail "cluster did not come up"
  exit 1
fi

# ---------------------------------------------------------------------------------------------
# Helpers for the sweeps
# ---------------------------------------------------------------------------------------------
same_file() {  # same_file WHAT A B
  if cmp -s "$2" "$3"; then
    pass "$1 identical to the local run"
  else
    fail "$1 differs from the local run ($2 vs $3)"
    diff "$2" "$3" | head -n 10 || true
  fi
}
same_h5() {  # same_h5 A B : the whole file (datasets and attributes), and /runs explicitly
  local out
  if out=$(h5diff "$1" "$2" 2>&1); then
    pass "summary.h5 identical to the local run (h5diff, nothing excluded)"
  else
    fail "summary.h5 differs from the local run: h5diff: $(head -n 5 <<<"$out")"
  fi
  if out=$(h5diff "$1" "$2" /runs /runs 2>&1); then
    pass "summary.h5 /runs datasets identical to the local run"
  else
    fail "summary.h5 /runs differs from the local run: h5diff: $(head -n 5 <<<"$out")"
  fi
}
submit() {  # submit LABEL SBATCH-ARGS... ; sets RC and JOBOUT
  local t=$SECONDS
  set +e
  JOBOUT=$(timeout 120 sbatch --wait "${@:2}" 2>&1)
  RC=$?
  set -e
  say "$1: sbatch --wait returned $RC after $((SECONDS - t)) s ($(head -n 1 <<<"$JOBOUT"))"
}
job_logs() {  # the job's stderr files, for diagnosis
  local f
  for f in "$1"/slurm/*.err "$1"/slurm/*.out; do
    [[ -s $f ]] || continue
    echo "---- $(basename "$f")"
    tail -n 10 "$f"
  done
}
# slurmd opens the job's --output/--error files before the script runs, so their directory must
# exist at submission; a missing one makes every task fail with WTERMSIG 53 and no log at all.
check_log_dir() {  # check_log_dir DIR
  if [[ -d $1/slurm ]]; then
    pass "the job log directory of $(basename "$1") exists"
  else
    fail "--plan left $1/slurm uncreated (slurmd cannot open the job logs); creating it to go on"
    mkdir -p "$1/slurm"
  fi
}
submit_all() {  # submit_all LABEL DIR ; DIR/submit.sh --wait, sets RC and JOBOUT
  local t=$SECONDS
  set +e
  JOBOUT=$(timeout 180 "$2/submit.sh" --wait 2>&1)
  RC=$?
  set -e
  say "$1: submit.sh --wait returned $RC after $((SECONDS - t)) s"
  sed 's/^/    /' <<<"$JOBOUT"
}
merge() {  # merge DIR ; sets RC and MERGE_ERR
  set +e
  "$BIN" merge "$1" >"$T/merge.out" 2>"$T/merge.err"
  RC=$?
  set -e
  MERGE_ERR=$(cat "$T/merge.err")
}

# ---------------------------------------------------------------------------------------------
# 3. Local reference
# ---------------------------------------------------------------------------------------------
say "local reference: dobibs-sim sweep small_sweep.yaml -o \$T/local -j 2 -q"
t=$SECONDS
if "$BIN" sweep "$SWEEP" -o "$T/local" -j 2 -q && [[ -s $T/local/runs.csv ]]; then
  nruns=$(($(wc -l <"$T/local/runs.csv") - 1))
  if ((nruns == 12)); then
    pass "local sweep: 12 runs in $((SECONDS - t)) s"
  else
    fail "local sweep: $nruns runs, expected 12"
  fi
else
  fail "local sweep failed"
  exit 1
fi

# ---------------------------------------------------------------------------------------------
# 4. The same sweep as 5 tasks in 3 arrays of at most 2, merge and report jobs. The output
#    directory holds a space and a '%' (quoted and escaped in #SBATCH --output); the preamble
#    reads an unset variable (it runs before set -u) and sets one the tasks see.
# ---------------------------------------------------------------------------------------------
C="$T/clu ster %x"
printf '%s\n' 'echo "preamble ran: [${DOBIBS_NEVER_SET_ANYWHERE}]" >&2' \
  'export DOBIBS_FROM_PREAMBLE=yes' >"$T/preamble.sh"
say "cluster: --plan --tasks 5 --max-array 2 into '$C'"
if "$BIN" sweep "$SWEEP" -o "$C" --plan --tasks 5 --max-array 2 --preamble-file "$T/preamble.sh" \
    --preamble 'echo "preamble line: $DOBIBS_FROM_PREAMBLE" >&2' >"$T/plan.out" 2>"$T/plan.err" \
    && [[ -s $C/sweep.sbatch && -s $C/merge.sbatch && -x $C/submit.sh ]]; then
  pass "--plan wrote sweep.sbatch, merge.sbatch and an executable submit.sh"
else
  fail "--plan did not write the scripts"
  cat "$T/plan.out" "$T/plan.err" || true
  exit 1
fi
if grep -q '^#SBATCH --array=0-1$' "$C/sweep.sbatch" \
    && grep -q '^for chunk in 0:0-1 2:0-1 4:0-0; do' "$C/submit.sh" \
    && grep -q '^arrays       3 of at most 2 tasks' "$T/plan.out"; then
  pass "5 tasks planned as 3 arrays (0-1 at offsets 0 and 2, 0-0 at offset 4)"
else
  fail "the plan's arrays are not 3 chunks of at most 2: $(grep -E '^(tasks|arrays)' "$T/plan.out" | tr '\n' ' ')"
fi
check_log_dir "$C"
submit_all "cluster" "$C"
if ((RC == 0)); then
  pass "submit.sh --wait: the 3 arrays, the merge and the report job succeeded"
else
  fail "submit.sh --wait returned $RC"
  job_logs "$C"
fi
nstatus=$({ find "$C/shards" -name '*-of-5.status' 2>/dev/null || true; } | wc -l)
if ((nstatus == 5)); then
  pass "5 array tasks each wrote shards/K-of-5.status"
else
  fail "$nstatus shards/K-of-5.status files, expected 5: $(ls "$C/shards" 2>&1 | tr '\n' ' ')"
fi
nlogs=$({ find "$C/slurm" -name '*_[0-9].err' 2>/dev/null || true; } | wc -l)
if ((nlogs == 5)); then
  pass "5 task logs <array>_<task>.err in the directory with the space and '%'"
else
  fail "$nlogs task logs in $C/slurm, expected 5: $(ls "$C/slurm" 2>&1 | tr '\n' ' ')"
fi
first_err=$(find "$C/slurm" -name '*_0.err' | head -n 1)
if [[ -n $first_err ]] && grep -qx 'preamble ran: \[\]' "$first_err" \
    && grep -qx 'preamble line: yes' "$first_err"; then
  pass "the preamble ran before strict mode (an unset variable read) and its export reached the next line"
else
  fail "the preamble's output is missing from the task logs: $(head -n 5 "$first_err" 2>&1)"
fi
if ls "$C"/slurm/merged-* >/dev/null 2>&1 \
    && cat "$C"/slurm/merge-*.out | grep -q 'all 5 shards complete, merged by job'; then
  pass "the merge job merged (marker written) and the report job said so"
else
  fail "no merge marker or report: $(cat "$C"/slurm/merge-*.out 2>&1 | tail -n 5)"
fi
same_file "runs.csv" "$T/local/runs.csv" "$C/runs.csv"
same_file "summary.csv" "$T/local/summary.csv" "$C/summary.csv"
same_file "summary.md" "$T/local/summary.md" "$C/summary.md"
same_h5 "$T/local/summary.h5" "$C/summary.h5"

# ---------------------------------------------------------------------------------------------
# 5. A failing shard: the merge job is cancelled, the report job names the shard and the
#    command that resubmits it; that command and the merge job complete the sweep.
# ---------------------------------------------------------------------------------------------
F=$T/fail
say "failing shard: plan \$T/fail (5 tasks, arrays of 2), shard 3 exits 1"
"$BIN" sweep "$SWEEP" -o "$F" --plan --tasks 5 --max-array 2 >/dev/null 2>&1
cp "$F/sweep.sbatch" "$T/sweep.sbatch.orig"
nexec=$(grep -c '^exec ' "$F/sweep.sbatch" || true)
if ((nexec != 1)); then
  fail "generated sweep.sbatch has $nexec exec lines, expected 1"
  exit 1
fi
sed -i 's|^exec |if ((shard == 3)); then echo "shard 3: failing on purpose" >\&2; exit 1; fi\nexec |' \
  "$F/sweep.sbatch"
submit_all "fail" "$F"
if ((RC != 0)); then
  pass "submit.sh --wait returned non-zero ($RC) when shard 3 fails"
else
  fail "submit.sh --wait returned 0 although shard 3 failed"
fi
if ! ls "$F"/slurm/merged-* >/dev/null 2>&1; then
  pass "no merge happened (the afterok merge job was cancelled)"
else
  fail "a merge marker exists although shard 3 failed"
fi
if grep -q '^Incomplete shards: 3$' "$F/slurm/report.txt" 2>/dev/null; then
  pass "slurm/report.txt names shard 3 (and no other)"
else
  fail "slurm/report.txt does not name exactly shard 3: $(head -n 12 "$F/slurm/report.txt" 2>&1)"
fi
resub=$(grep -E '^  sbatch --array=' "$F/slurm/report.txt" 2>/dev/null || true)
if [[ $resub == "  sbatch --array=1 $F/sweep.sbatch 2" ]]; then
  pass "the report's resubmit command is array task 1 at offset 2:$resub"
else
  fail "the report's resubmit command is '$resub', expected 'sbatch --array=1 $F/sweep.sbatch 2'"
fi
cp "$T/sweep.sbatch.orig" "$F/sweep.sbatch"
say "resubmitting as the report says, then the merge job"
set +e
read -r -a words <<<"$resub"
out=$(timeout 120 sbatch --wait "${words[@]:1}" 2>&1) \
  && timeout 120 sbatch --wait "$F/merge.sbatch" >/dev/null 2>&1
RC=$?
set -e
if ((RC == 0)) && [[ -f $F/shards/3-of-5.status ]]; then
  pass "the resubmitted task ran as shard 3 of 5 and the merge job succeeded"
else
  fail "resubmission or merge failed ($RC): $out"
  job_logs "$F"
fi
same_file "runs.csv after the resubmission" "$T/local/runs.csv" "$F/runs.csv"
same_file "summary.csv after the resubmission" "$T/local/summary.csv" "$F/summary.csv"

# ---------------------------------------------------------------------------------------------
# 5b. Plug-ins on the cluster: two named laws of the test PD plug-in (one library, two parameter
#     sets) beside DOB-IBS, planned as 2 tasks with the merge job, equal to the local sweep.
# ---------------------------------------------------------------------------------------------
PLUG="$(cd "$(dirname "$BIN")" && pwd)/tests/plugins/libplugin_pd.so"
if [[ -f $PLUG ]]; then
  cat >"$T/plugin_sweep.yaml" <<EOF
name: slurm_plugin
controllers: [dob_ibs, pd, pd_soft]
laws:
  pd: {type: plugin, label: PD, plugin: {library: "$PLUG"}}
  pd_soft: {type: plugin, label: PD k_p=3, plugin: {library: "$PLUG", params: {k_p: 3}}}
scenarios:
  - {name: paper, file: "$HERE/../../configs/paper/scenario.yaml", set: {duration: 4, metrics.window_start: 2}}
seeds: 2
EOF
  P="$T/plugin_cluster"
  if "$BIN" sweep "$T/plugin_sweep.yaml" -o "$T/plugin_local" -j 2 -q \
      && "$BIN" sweep "$T/plugin_sweep.yaml" -o "$P" --plan --tasks 2 >"$T/plugin_plan.out" 2>&1; then
    submit_all "plug-ins" "$P"
    if ((RC == 0)) && grep -q '| paper | - | PD k_p=3 | 2 | 0 |' "$P/summary.md" \
        && grep -q 'PD − DOB-IBS | 2 |' "$P/summary.md"; then
      pass "plug-in laws: 2 tasks and the merge job flew PD and PD k_p=3 beside DOB-IBS, paired"
    else
      fail "plug-in sweep on the cluster: submit.sh returned $RC; $(head -c 600 "$P/summary.md" 2>&1)"
      job_logs "$P"
    fi
    same_file "plug-in runs.csv" "$T/plugin_local/runs.csv" "$P/runs.csv"
    same_file "plug-in summary.csv" "$T/plugin_local/summary.csv" "$P/summary.csv"
  else
    fail "plug-in sweep: local run or --plan failed: $(tail -n 5 "$T/plugin_plan.out" 2>&1)"
  fi
else
  fail "no test plug-in next to the binary ($PLUG)"
fi

# ---------------------------------------------------------------------------------------------
# 6. Stop the cluster (the EXIT trap would too) and check nothing of ours is left running
# ---------------------------------------------------------------------------------------------
cluster_stop "$T"
STARTED=0
left=$(cluster_left "$T")
if [[ -z $left ]]; then
  pass "all daemons started by this test stopped"
else
  fail "daemons still running: $left"
fi

say "done in $((SECONDS - T0)) s"
summary
((FAILED == 0))
