#!/bin/bash
# End-to-end test of sharded sweeps on a real SLURM cluster: starts a private single-node SLURM
# cluster (munged, slurmctld, slurmd) on localhost, everything under a temporary directory, and
# checks that tests/slurm/small_sweep.yaml submitted as an array job (plan, sbatch --wait, merge)
# gives exactly what a local run gives, also after a failed array task is resubmitted.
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
# 1. Packages
# ---------------------------------------------------------------------------------------------
skip() {
  echo "SKIP: $*"
  echo "SKIP: the SLURM cluster test did not run (exit 77)"
  exit 77
}

need=()
for c in slurmctld:slurmctld slurmd:slurmd sbatch:slurm-client munged:munge h5diff:hdf5-tools; do
  command -v "${c%%:*}" >/dev/null 2>&1 || need+=("${c#*:}")
done
if ((${#need[@]})); then
  [[ $(id -u) -eq 0 ]] || skip "missing ${need[*]} and not root, cannot install them"
  command -v apt-get >/dev/null 2>&1 || skip "missing ${need[*]} and no apt-get to install them"
  say "installing ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  if ! apt-get install -y --no-install-recommends "${need[@]}" >/tmp/slurm-test-apt.$$.log 2>&1; then
    say "install failed; running apt-get update and retrying"
    if ! { apt-get update && apt-get install -y --no-install-recommends "${need[@]}"; } \
        >>/tmp/slurm-test-apt.$$.log 2>&1; then
      tail -n 5 /tmp/slurm-test-apt.$$.log | sed 's/^/  apt: /'
      rm -f /tmp/slurm-test-apt.$$.log
      skip "cannot install ${need[*]} (no network or no package source?)"
    fi
  fi
  rm -f /tmp/slurm-test-apt.$$.log
  for c in slurmctld slurmd sbatch srun sinfo munged h5diff; do
    command -v "$c" >/dev/null 2>&1 || skip "$c still missing after installing ${need[*]}"
  done
fi
[[ $(id -u) -eq 0 ]] || skip "must run as root (SlurmUser=root; slurmd needs root)"
MUNGED=$(command -v munged)
SLURMCTLD=$(command -v slurmctld)
SLURMD=$(command -v slurmd)

# ---------------------------------------------------------------------------------------------
# Checks, cleanup
# ---------------------------------------------------------------------------------------------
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
chmod 755 "$T"   # munged wants a world-searchable path to its socket
STARTED=()       # pid files of the daemons this script started

alive() {  # a pid is alive unless gone or a zombie (PID 1 may reap late)
  local st
  st=$(ps -o stat= -p "$1" 2>/dev/null) || return 1
  [[ -n $st && $st != Z* ]]
}

stop_daemons() {
  local i pf pid n
  for ((i = ${#STARTED[@]} - 1; i >= 0; i--)); do  # reverse order: slurmd, slurmctld, munged
    pf=${STARTED[i]}
    [[ -s $pf ]] || continue
    pid=$(tr -dc 0-9 <"$pf")
    [[ -n $pid ]] || continue
    alive "$pid" || continue
    kill -TERM "$pid" 2>/dev/null || true
    for ((n = 0; n < 100; n++)); do alive "$pid" || break; sleep 0.1; done
    if alive "$pid"; then
      echo "cleanup: $(basename "$pf" .pid) (pid $pid) did not stop on TERM; sending KILL"
      kill -KILL "$pid" 2>/dev/null || true
      for ((n = 0; n < 50; n++)); do alive "$pid" || break; sleep 0.1; done
    fi
  done
}

LAST_CMD=""
LAST_LINE=0
trap 'LAST_CMD=$BASH_COMMAND; LAST_LINE=$LINENO' ERR
on_exit() {
  local rc=$?
  set +e
  stop_daemons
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

show_logs() {
  local f
  for f in "$T"/log/*.log; do
    [[ -f $f ]] || continue
    echo "---- last lines of $(basename "$f")"
    tail -n 15 "$f"
  done
}

# A free TCP port pair (p, p+1) in 16817-16999, from a random start, not listening on any address.
listening_ports() {
  local f sl local_addr rem st rest
  for f in /proc/net/tcp /proc/net/tcp6; do
    [[ -r $f ]] || continue
    while read -r sl local_addr rem st rest; do
      [[ $st == 0A ]] && echo "$((16#${local_addr##*:}))"  # 0A: LISTEN
    done < <(tail -n +2 "$f")
  done
  return 0
}
pick_ports() {
  local used p i span=182
  used=" $(listening_ports | sort -un | tr '\n' ' ') "
  for ((i = 0; i < span; i++)); do
    p=$((16817 + (RANDOM + i) % span))
    if [[ $used != *" $p "* && $used != *" $((p + 1)) "* ]]; then
      echo "$p"
      return 0
    fi
  done
  return 1
}

# ---------------------------------------------------------------------------------------------
# 2. A private cluster under $T
# ---------------------------------------------------------------------------------------------
mkdir -p "$T"/{munge,state,spool,run,log,etc}
chmod 755 "$T/munge"   # munged refuses a socket directory that is not world-executable
mkdir -p "$T/munge/sock"
chmod 755 "$T/munge/sock"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
MUNGE_SOCKET=$T/munge/sock/munge.socket

CTLD_PORT=$(pick_ports) || { fail "no free port pair in 16817-16999"; exit 1; }
SLURMD_PORT=$((CTLD_PORT + 1))
HOST=$(hostname -s)
NODE_LINE=$("$SLURMD" -C | head -n 1)
[[ $NODE_LINE == NodeName=* ]] || { fail "slurmd -C printed no NodeName line: $NODE_LINE"; exit 1; }
NODE_NAME=$(sed 's/^NodeName=\([^ ]*\).*/\1/' <<<"$NODE_LINE")

export SLURM_CONF=$T/etc/slurm.conf
cat >"$SLURM_CONF" <<EOF
# Private single-node cluster of tests/slurm/run_slurm_test.sh
ClusterName=dobibs-test
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
SchedulerParameters=batch_sched_delay=0
MailProg=/bin/true
ReturnToService=2
MinJobAge=4
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/run/slurmctld.pid
SlurmdPidFile=$T/run/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
$NODE_LINE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$NODE_NAME Default=YES MaxTime=INFINITE State=UP
EOF
say "cluster in $T: node $NODE_NAME, slurmctld port $CTLD_PORT, slurmd port $SLURMD_PORT"

STARTED+=("$T/run/munged.pid")
"$MUNGED" --key-file="$T/munge/munge.key" --socket="$MUNGE_SOCKET" \
  --pid-file="$T/run/munged.pid" --log-file="$T/log/munged.log" --seed-file="$T/munge/munge.seed" \
  || { fail "munged did not start"; show_logs; exit 1; }
STARTED+=("$T/run/slurmctld.pid")
"$SLURMCTLD" -c -i -f "$SLURM_CONF" || { fail "slurmctld did not start"; show_logs; exit 1; }
STARTED+=("$T/run/slurmd.pid")
"$SLURMD" -f "$SLURM_CONF" || { fail "slurmd did not start"; show_logs; exit 1; }

ready=0
for ((n = 0; n < 300; n++)); do  # at most ~30 s
  if [[ $(sinfo -h -N -o '%T' 2>/dev/null | head -n 1) == idle ]]; then ready=1; break; fi
  sleep 0.1
done
if ((ready)) && timeout 20 srun -n1 true; then
  pass "cluster up: node $NODE_NAME idle and srun -n1 true works"
else
  fail "cluster did not come up within 30 s (sinfo: $(sinfo -h -N -o '%N %T' 2>&1 | head -n 1))"
  show_logs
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
check_log_dir() {  # check_log_dir SBATCH-SCRIPT
  local d missing=""
  for d in $(sed -n 's/^#SBATCH --\(output\|error\)=\(.*\)\/[^/]*$/\2/p' "$1" | sort -u); do
    [[ -d $d ]] || missing+=" $d"
  done
  if [[ -z $missing ]]; then
    pass "the --output/--error directory of $(basename "$(dirname "$1")")/sweep.sbatch exists"
  else
    fail "--plan left the --output/--error directory of $1 uncreated:$missing" \
      "(slurmd cannot open the job logs; every task would fail); creating it to go on"
    for d in $missing; do mkdir -p "$d"; done
  fi
}
merge() {  # merge DIR ; sets RC and MERGE_ERR
  set +e
  "$BIN" merge "$1" >"$T/merge.out" 2>"$T/merge.err"
  RC=$?
  set -e
  MERGE_ERR=$(cat "$T/merge.err")
}

# ---------------------------------------------------------------------------------------------
# 4. Local reference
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
# 5. The same sweep as a 4-task array job
# ---------------------------------------------------------------------------------------------
say "cluster: dobibs-sim sweep small_sweep.yaml -o \$T/cluster --plan --tasks 4"
if "$BIN" sweep "$SWEEP" -o "$T/cluster" --plan --tasks 4 >"$T/plan.out" && [[ -s $T/cluster/sweep.sbatch ]] \
    && grep -q '^#SBATCH --array=0-3$' "$T/cluster/sweep.sbatch"; then
  pass "--plan wrote sweep.sbatch with --array=0-3"
else
  fail "--plan did not write a sweep.sbatch with --array=0-3"
  cat "$T/plan.out" "$T/cluster/sweep.sbatch" 2>/dev/null || true
  exit 1
fi

check_log_dir "$T/cluster/sweep.sbatch"
submit "cluster" "$T/cluster/sweep.sbatch"
if ((RC == 0)); then
  pass "sbatch --wait of the 4-task array succeeded"
else
  fail "sbatch --wait of the 4-task array returned $RC: $JOBOUT"
  job_logs "$T/cluster"
fi
nstatus=$({ find "$T/cluster/shards" -name '*-of-4.status' 2>/dev/null || true; } | wc -l)
if ((nstatus == 4)); then
  pass "4 array tasks each wrote shards/K-of-4.status"
else
  fail "$nstatus shards/K-of-4.status files, expected 4: $(ls "$T/cluster/shards" 2>&1 | tr '\n' ' ')"
fi

merge "$T/cluster"
if ((RC == 0)); then
  pass "merge \$T/cluster exit 0 ($(tail -n 1 <<<"$MERGE_ERR"))"
else
  fail "merge \$T/cluster exit $RC: $MERGE_ERR"
fi
same_file "runs.csv" "$T/local/runs.csv" "$T/cluster/runs.csv"
same_file "summary.csv" "$T/local/summary.csv" "$T/cluster/summary.csv"
same_file "summary.md" "$T/local/summary.md" "$T/cluster/summary.md"
same_h5 "$T/local/summary.h5" "$T/cluster/summary.h5"

# ---------------------------------------------------------------------------------------------
# 6. A failing array task, merge reports it, resubmitting that task alone completes the sweep
# ---------------------------------------------------------------------------------------------
say "failing task: plan \$T/fail, submit a copy of its sweep.sbatch in which task 2 exits 1"
"$BIN" sweep "$SWEEP" -o "$T/fail" --plan --tasks 4 >/dev/null
nexec=$(grep -c '^exec ' "$T/fail/sweep.sbatch" || true)
if ((nexec != 1)); then
  fail "generated sweep.sbatch has $nexec exec lines, expected 1"
  exit 1
fi
# The wrapper: the generated #SBATCH header, then task 2 fails, the others exec the same line.
{
  grep -E '^(#!|#SBATCH )' "$T/fail/sweep.sbatch"
  echo 'set -euo pipefail'
  grep -E '^mkdir ' "$T/fail/sweep.sbatch" || true
  echo 'if [[ ${SLURM_ARRAY_TASK_ID:-} == 2 ]]; then'
  echo '  echo "array task 2: failing on purpose (run_slurm_test.sh)" >&2'
  echo '  exit 1'
  echo 'fi'
  grep -E '^exec ' "$T/fail/sweep.sbatch"
} >"$T/fail_task2.sbatch"

check_log_dir "$T/fail/sweep.sbatch"
submit "fail" "$T/fail_task2.sbatch"
if ((RC != 0)); then
  pass "sbatch --wait returned non-zero ($RC) when task 2 fails"
else
  fail "sbatch --wait returned 0 although task 2 failed"
fi
merge "$T/fail"
if ((RC == 3)); then
  pass "merge with task 2 failed: exit 3"
else
  fail "merge with task 2 failed: exit $RC, expected 3"
fi
if grep -q 'shard 2 of 4' <<<"$MERGE_ERR"; then
  pass "merge stderr names shard 2 of 4: $(grep 'shard 2 of 4' <<<"$MERGE_ERR" | head -n 1)"
else
  fail "merge stderr does not name shard 2 of 4: $MERGE_ERR"
fi
if [[ $(grep -c 'is incomplete' <<<"$MERGE_ERR" || true) == 1 ]]; then
  pass "merge reports exactly one incomplete shard"
else
  fail "merge reports other incomplete shards too: $MERGE_ERR"
fi

say "resubmitting task 2 alone: sbatch --wait --array=2 \$T/fail/sweep.sbatch"
submit "resubmit" --array=2 "$T/fail/sweep.sbatch"
if ((RC == 0)); then
  pass "resubmitted task 2 succeeded"
else
  fail "resubmitted task 2: sbatch --wait returned $RC: $JOBOUT"
  job_logs "$T/fail"
fi
if [[ -f $T/fail/shards/2-of-4.status ]]; then
  say "note: the resubmitted task ran as shard 2 of 4"
else
  # With --array=2 SLURM sets SLURM_ARRAY_TASK_COUNT=1 and _MIN=2, so the task sees itself as
  # shard 0 of 1 (the whole sweep; completed runs skipped). The result is still complete.
  say "note: the resubmitted task did not run as shard 2 of 4; status files now:" \
    "$(cd "$T/fail/shards" && ls | tr '\n' ' ')"
fi
merge "$T/fail"
if ((RC == 0)); then
  pass "merge after the resubmission: exit 0 ($(tail -n 1 <<<"$MERGE_ERR"))"
else
  fail "merge after the resubmission: exit $RC: $MERGE_ERR"
fi
same_file "runs.csv after the resubmission" "$T/local/runs.csv" "$T/fail/runs.csv"
same_file "summary.csv after the resubmission" "$T/local/summary.csv" "$T/fail/summary.csv"

# ---------------------------------------------------------------------------------------------
# 7. Stop the cluster (the EXIT trap would too) and check nothing of ours is left running
# ---------------------------------------------------------------------------------------------
stop_daemons
left=""
for pf in "${STARTED[@]}"; do
  [[ -s $pf ]] || continue
  pid=$(tr -dc 0-9 <"$pf")
  if [[ -n $pid ]] && alive "$pid"; then left+=" $(basename "$pf" .pid)($pid)"; fi
done
if [[ -z $left ]]; then
  pass "all daemons started by this test stopped"
else
  fail "daemons still running:$left"
fi

say "done in $((SECONDS - T0)) s"
summary
((FAILED == 0))
