#!/bin/bash
# A private single-node SLURM cluster on localhost for trying the generated scripts by hand (as
# root; see cluster_lib.sh for what it writes where).
#
#   tests/slurm/cluster.sh start DIR    start it; prints the SLURM_CONF line to export
#   tests/slurm/cluster.sh stop DIR     stop the daemons it started (by their pid files)
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# shellcheck source=cluster_lib.sh
. "$HERE/cluster_lib.sh"
if [[ $# -ne 2 || ( $1 != start && $1 != stop ) ]]; then
  echo "usage: $0 start|stop DIR" >&2
  exit 2
fi
case $1 in
  start)
    if ! why=$(cluster_need_packages); then
      echo "$0: $why" >&2
      exit 77
    fi
    mkdir -p "$2"
    T=$(cd "$2" && pwd)
    cluster_start "$T"
    echo "export SLURM_CONF=$T/etc/slurm.conf"
    ;;
  stop)
    T=$(cd "$2" && pwd)
    cluster_stop "$T"
    left=$(cluster_left "$T")
    [[ -z $left ]] || { echo "$0: still running: $left" >&2; exit 1; }
    ;;
esac
