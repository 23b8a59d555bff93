#!/bin/bash
# Stands in for `apptainer exec --bind LIST IMAGE CMD ARGS...` where IMAGE is a root file system
# directory (Apptainer's "sandbox" image form), on a machine without Apptainer: in a private mount
# namespace it mounts /proc and /dev and every LIST entry (SRC[:DST[:ro]], comma-separated) at the
# same place inside IMAGE, then runs CMD there with chroot as an unprivileged user
# (DOBIBS_CONTAINER_UID, default 1000), PATH and HOME set as in the image, the rest of the
# environment (SLURM_*) passed through as Apptainer does. Needs root (mount, chroot).
# Installed as `apptainer` on PATH by scripts/container/rootfs_test.sh.
set -euo pipefail
if [[ $# -lt 5 || $1 != exec || $2 != --bind ]]; then
  echo "apptainer (test stand-in): only 'exec --bind LIST IMAGE CMD ARGS...' is supported" >&2
  exit 2
fi
binds=$3
image=$4
shift 4
[[ -d $image ]] || { echo "apptainer (test stand-in): $image is not a root file system directory" >&2; exit 2; }
exec unshare --mount --propagation private bash -c '
  set -euo pipefail
  image=$1 binds=$2 uid=$3
  shift 3
  mount -t proc proc "$image/proc"
  mount --rbind /dev "$image/dev"
  IFS=, read -r -a list <<<"$binds"
  for b in "${list[@]}"; do
    IFS=: read -r src dst opt <<<"$b"
    dst=${dst:-$src}
    mkdir -p "$image$dst"
    mount --bind "$src" "$image$dst"
    if [[ ${opt:-} == ro ]]; then mount -o remount,bind,ro "$image$dst"; fi
  done
  exec chroot --userspec="$uid:$uid" "$image" /usr/bin/env PATH=/usr/local/bin:/usr/bin:/bin \
    HOME=/home/dobibs "$@"
' apptainer-stand-in "$image" "$binds" "${DOBIBS_CONTAINER_UID:-1000}" "$@"
