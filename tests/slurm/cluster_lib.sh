# A private single-node SLURM cluster on localhost, everything under one directory (munge key and
# socket, slurm.conf, controller state, spool, pid and log files); nothing goes to /etc and no
# system service is touched. Sourced by run_slurm_test.sh and cluster.sh (bash).
#
#   cluster_need_packages        installs slurmctld slurmd slurm-client munge hdf5-tools when
#                                missing (apt-get, as root); returns 77 with a reason on stdout
#                                when that is impossible
#   cluster_start DIR            starts munged, slurmctld and slurmd with their files under DIR
#                                (a free port pair in 16817-16999); exports SLURM_CONF; returns
#                                non-zero (with the daemons' last log lines) when the node does not
#                                come up within 30 s
#   cluster_stop DIR             stops the daemons cluster_start started, by their pid files,
#                                slurmd first (TERM, then KILL after 10 s)
#   cluster_left DIR             prints the daemons of DIR still running (zombies count as stopped)
#
# Settings for a machine without systemd or cgroups
# (ProctrackType=proctrack/linuxproc, TaskPlugin=task/none, MinJobAge=4 so that sbatch --wait
# polls every few seconds).

cluster_alive() {  # a pid is alive unless gone or a zombie (PID 1 may reap late)
  local st
  st=$(ps -o stat= -p "$1" 2>/dev/null) || return 1
  [[ -n $st && $st != Z* ]]
}

cluster_need_packages() {
  local need=() c
  for c in slurmctld:slurmctld slurmd:slurmd sbatch:slurm-client munged:munge h5diff:hdf5-tools; do
    command -v "${c%%:*}" >/dev/null 2>&1 || need+=("${c#*:}")
  done
  ((${#need[@]})) || return 0
  if [[ $(id -u) -ne 0 ]]; then
    echo "missing ${need[*]} and not root, cannot install them"
    return 77
  fi
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "missing ${need[*]} and no apt-get to install them"
    return 77
  fi
  echo "installing ${need[*]}" >&2
  local log
  log=$(mktemp /tmp/slurm-apt.XXXXXX)
  if ! DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${need[@]}" \
      >"$log" 2>&1; then
    echo "install failed; running apt-get update and retrying" >&2
    if ! { apt-get update && DEBIAN_FRONTEND=noninteractive \
        apt-get install -y --no-install-recommends "${need[@]}"; } >>"$log" 2>&1; then
      tail -n 5 "$log" | sed 's/^/  apt: /' >&2
      rm -f "$log"
      echo "cannot install ${need[*]} (no network or no package source?)"
      return 77
    fi
  fi
  rm -f "$log"
  for c in slurmctld slurmd sbatch srun sinfo munged h5diff; do
    if ! command -v "$c" >/dev/null 2>&1; then
      echo "$c still missing after installing ${need[*]}"
      return 77
    fi
  done
  return 0
}

# A free TCP port pair (p, p+1) in 16817-16999, from a random start, not listening on any address.
cluster_listening_ports() {
  local f sl local_addr rem st rest
  for f in /proc/net/tcp /proc/net/tcp6; do
    [[ -r $f ]] || continue
    while read -r sl local_addr rem st rest; do
      [[ $st == 0A ]] && echo "$((16#${local_addr##*:}))"  # 0A: LISTEN
    done < <(tail -n +2 "$f")
  done
  return 0
}
cluster_pick_ports() {
  local used p i span=182
  used=" $(cluster_listening_ports | sort -un | tr '\n' ' ') "
  for ((i = 0; i < span; i++)); do
    p=$((16817 + (RANDOM + i) % span))
    if [[ $used != *" $p "* && $used != *" $((p + 1)) "* ]]; then
      echo "$p"
      return 0
    fi
  done
  return 1
}

cluster_logs() {  # the daemons' last log lines, for diagnosis
  local f
  for f in "$1"/log/*.log; do
    [[ -f $f ]] || continue
    echo "---- last lines of $(basename "$f")"
    tail -n 15 "$f"
  done
}

cluster_start() {
  local T=$1 port n
  [[ $(id -u) -eq 0 ]] || { echo "cluster_start: must run as root (SlurmUser=root)" >&2; return 1; }
  chmod 755 "$T"  # munged wants a world-searchable path to its socket
  mkdir -p "$T"/{munge,state,spool,run,log,etc}
  chmod 755 "$T/munge"
  mkdir -p "$T/munge/sock"
  chmod 755 "$T/munge/sock"
  dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
  chmod 400 "$T/munge/munge.key"
  local sock=$T/munge/sock/munge.socket
  port=$(cluster_pick_ports) || { echo "cluster_start: no free port pair in 16817-16999" >&2; return 1; }
  local node_line node host
  host=$(hostname -s)
  node_line=$(slurmd -C | head -n 1)
  [[ $node_line == NodeName=* ]] || { echo "cluster_start: slurmd -C printed $node_line" >&2; return 1; }
  node=$(sed 's/^NodeName=\([^ ]*\).*/\1/' <<<"$node_line")
  export SLURM_CONF=$T/etc/slurm.conf
  cat >"$SLURM_CONF" <<EOF
# Private single-node cluster (tests/slurm/cluster_lib.sh)
ClusterName=dobibs-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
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
MaxArraySize=${CLUSTER_MAX_ARRAY_SIZE:-1001}
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/run/slurmctld.pid
SlurmdPidFile=$T/run/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
$node_line NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
  CLUSTER_NODE=$node
  CLUSTER_PORT=$port
  munged --key-file="$T/munge/munge.key" --socket="$sock" --pid-file="$T/run/munged.pid" \
    --log-file="$T/log/munged.log" --seed-file="$T/munge/munge.seed" \
    || { echo "cluster_start: munged did not start" >&2; cluster_logs "$T" >&2; return 1; }
  slurmctld -c -i -f "$SLURM_CONF" \
    || { echo "cluster_start: slurmctld did not start" >&2; cluster_logs "$T" >&2; return 1; }
  slurmd -f "$SLURM_CONF" \
    || { echo "cluster_start: slurmd did not start" >&2; cluster_logs "$T" >&2; return 1; }
  for ((n = 0; n < 300; n++)); do  # at most ~30 s
    if [[ $(sinfo -h -N -o '%T' 2>/dev/null | head -n 1) == idle ]] && timeout 20 srun -n1 true; then
      return 0
    fi
    sleep 0.1
  done
  echo "cluster_start: the node did not come up within 30 s" \
    "(sinfo: $(sinfo -h -N -o '%N %T' 2>&1 | head -n 1))" >&2
  cluster_logs "$T" >&2
  return 1
}

cluster_stop() {
  local T=$1 d pf pid n
  for d in slurmd slurmctld munged; do
    pf=$T/run/$d.pid
    [[ -s $pf ]] || continue
    pid=$(tr -dc 0-9 <"$pf")
    [[ -n $pid ]] || continue
    cluster_alive "$pid" || continue
    kill -TERM "$pid" 2>/dev/null || true
    for ((n = 0; n < 100; n++)); do cluster_alive "$pid" || break; sleep 0.1; done
    if cluster_alive "$pid"; then
      echo "cluster_stop: $d (pid $pid) did not stop on TERM; sending KILL" >&2
      kill -KILL "$pid" 2>/dev/null || true
      for ((n = 0; n < 50; n++)); do cluster_alive "$pid" || break; sleep 0.1; done
    fi
  done
  return 0
}

cluster_left() {
  local T=$1 d pf pid
  for d in slurmd slurmctld munged; do
    pf=$T/run/$d.pid
    [[ -s $pf ]] || continue
    pid=$(tr -dc 0-9 <"$pf")
    if [[ -n $pid ]] && cluster_alive "$pid"; then echo "$d($pid)"; fi
  done
  return 0
}
