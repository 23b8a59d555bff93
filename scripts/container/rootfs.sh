#!/bin/bash
# Debian 12 root file systems for testing the container recipe without a container engine:
#
#   scripts/container/rootfs.sh runtime DIR   minbase Debian 12 + runtime-packages.txt only
#   scripts/container/rootfs.sh build DIR     minbase Debian 12 + build-packages.txt
#
# Made with debootstrap from Debian's archive (as root; installs debootstrap when missing), then
# the packages with apt-get inside a chroot, exactly the lists the Containerfile installs. DIR is
# replaced only when complete (built beside it, then renamed); DIR/.dobibs-rootfs records the
# package list it holds, so an existing DIR with the same list is kept (a cache: debootstrap takes
# minutes). Calls for the same DIR at the same time do not both make it: each holds DIR.lock
# (flock) while it checks and makes DIR, so a later one waits for the first (at most
# $DOBIBS_ROOTFS_WAIT s, default 1200) and then finds DIR up to date. debootstrap and the package
# installation are each bounded by $DOBIBS_ROOTFS_TIMEOUT s (default 900): an archive that
# does not answer is a failure to make DIR here, not a hang. Exit 0 ready, 77 cannot be made
# here (not root, no network, another call still making it), 1 failed.
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [[ $# -ne 2 || ( $1 != runtime && $1 != build ) ]]; then
  echo "usage: $0 runtime|build DIR" >&2
  exit 2
fi
KIND=$1
DEST=$2
LIST=$HERE/$KIND-packages.txt
MIRROR=${DOBIBS_DEBIAN_MIRROR:-http://deb.debian.org/debian}
mapfile -t PKGS < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' "$LIST")
STAMP="bookworm $KIND ${PKGS[*]}"

WAIT=${DOBIBS_ROOTFS_WAIT:-1200}
LIMIT=${DOBIBS_ROOTFS_TIMEOUT:-900}
up_to_date() { [[ -f $DEST/.dobibs-rootfs && $(cat "$DEST/.dobibs-rootfs") == "$STAMP" ]]; }

if up_to_date; then
  echo "rootfs: $DEST is up to date ($KIND)"
  exit 0
fi
if [[ $(id -u) -ne 0 ]]; then
  echo "rootfs: must run as root (debootstrap, chroot)"
  exit 77
fi
mkdir -p "$(dirname "$DEST")"
exec 9>"$DEST.lock"
if ! flock -n 9; then
  echo "rootfs: another rootfs.sh is making $DEST; waiting for it (at most $WAIT s)"
  flock -w "$WAIT" 9 || { echo "rootfs: $DEST.lock still held after $WAIT s"; exit 77; }
fi
if up_to_date; then  # made by the call we waited for
  echo "rootfs: $DEST is up to date ($KIND)"
  exit 0
fi
if ! command -v debootstrap >/dev/null 2>&1; then
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends debootstrap \
    >/dev/null 2>&1 || { apt-get update >/dev/null 2>&1 &&
      DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends debootstrap \
        >/dev/null 2>&1; } || { echo "rootfs: cannot install debootstrap"; exit 77; }
fi

NEW=$(mktemp -d "$DEST.new.XXXXXX")
cleanup() {
  [[ -n ${NEW:-} && -d $NEW ]] || return 0
  # A debootstrap stopped by the time limit can leave its /proc, /sys mounted in NEW.
  awk -v d="$NEW/" 'index($2, d) == 1 { print $2 }' /proc/mounts | sort -r |
    while read -r m; do umount -l "$m" 2>/dev/null || true; done
  rm -rf --one-file-system "$NEW" "$NEW.log"
  return 0
}
trap cleanup EXIT
t0=$SECONDS
echo "rootfs: debootstrap --variant=minbase bookworm $NEW ($MIRROR)"
if ! timeout "$LIMIT" debootstrap --variant=minbase bookworm "$NEW" "$MIRROR" >"$NEW.log" 2>&1; then
  tail -n 5 "$NEW.log" | sed 's/^/  debootstrap: /'
  rm -f "$NEW.log"
  echo "rootfs: debootstrap failed or took over $LIMIT s (no network, or $MIRROR unreachable?)"
  exit 77
fi
rm -f "$NEW.log"
chmod 755 "$NEW"  # mktemp made it 0700: the image's / must be searchable by every user
echo "rootfs: installing ${PKGS[*]}"
cp /etc/resolv.conf "$NEW/etc/resolv.conf" 2>/dev/null || true
timeout "$LIMIT" chroot "$NEW" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q \
  --no-install-recommends "${PKGS[@]}" >/dev/null
chroot "$NEW" apt-get clean
rm -rf "$NEW"/var/lib/apt/lists/*
echo "$STAMP" >"$NEW/.dobibs-rootfs"
rm -rf --one-file-system "$DEST"
mv "$NEW" "$DEST"
NEW=""
echo "rootfs: $DEST ready in $((SECONDS - t0)) s ($(du -sh "$DEST" | cut -f1))"
