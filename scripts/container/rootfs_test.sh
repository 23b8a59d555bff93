#!/bin/bash
# The container recipe tested without a container engine: a Debian 12 root file system made by
# debootstrap with only runtime-packages.txt installed (what the Containerfile's final stage
# installs), dobibs-sim installed into it, then, inside it (chroot, private mount namespace) as
# an unprivileged user (uid 1000) with no compiler, CMake or -dev package present:
#   - dobibs-sim --version, its shared libraries all found, `validate` of the bundled table1.yaml;
#   - a sweep run as two shards and merged, identical (cmp) to the same sweep run on the host;
#   - `sweep --plan --container IMAGE` on the host, then the generated sweep.sbatch (both array
#     tasks) and merge.sbatch run with `apptainer` on PATH being tests/container/apptainer_chroot.sh
#     (the image as a sandbox directory, the plan's --bind list mounted), identical to the host.
#
# Usage: scripts/container/rootfs_test.sh [--build] [--cache DIR] [--if-cached] [BUILD_DIR]
#   default   install the host's build (cmake --install BUILD_DIR, default build/)
#   --build   build the committed source (a clone of HEAD) inside a Debian 12 root file system
#             holding build-packages.txt, with scripts/container/build.sh: the Containerfile's
#             build stage, minutes on two cores
#   --cache   where the root file systems are kept (default /var/tmp/dobibs-rootfs; made by
#             scripts/container/rootfs.sh on first use: debootstrap takes minutes)
#   --if-cached  skip (exit 77) unless the runtime root file system is already in the cache or
#             DOBIBS_CONTAINER_TEST=1 (what ctest's container_rootfs runs: seconds when cached).
#             scripts/test.sh makes the cache in the background while it builds, then runs ctest
#             with DOBIBS_CONTAINER_SKIP set to the reason when it could not be made here (the
#             skip message says it)
# As root. Exit 0 passed, 1 failed, 77 skipped (not root, no Debian archive reachable).
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
REPO=$(cd "$HERE/../.." && pwd)
BUILD_IN_ROOTFS=0
CACHE=${DOBIBS_ROOTFS_CACHE:-/var/tmp/dobibs-rootfs}
BUILD_DIR=$REPO/build
IF_CACHED=0
while (($#)); do
  case $1 in
    --build) BUILD_IN_ROOTFS=1 ;;
    --cache) CACHE=$2; shift ;;
    --if-cached) IF_CACHED=1 ;;
    -*) echo "usage: $0 [--build] [--cache DIR] [--if-cached] [BUILD_DIR]" >&2; exit 2 ;;
    *) BUILD_DIR=$1 ;;
  esac
  shift
done
T0=$SECONDS
say() { printf '[container-test %3ds] %s\n' "$((SECONDS - T0))" "$*"; }
PASSED=0
FAILED=0
pass() { PASSED=$((PASSED + 1)); say "PASS: $*"; }
fail() { FAILED=$((FAILED + 1)); say "FAIL: $*"; }
[[ $(id -u) -eq 0 ]] || { echo "SKIP: must run as root (debootstrap, mount, chroot)"; exit 77; }
if ((IF_CACHED)) && [[ ! -f $CACHE/runtime/.dobibs-rootfs && ${DOBIBS_CONTAINER_TEST:-} != 1 ]]; then
  if [[ -n ${DOBIBS_CONTAINER_SKIP:-} ]]; then
    echo "SKIP: no Debian 12 root file system in $CACHE: $DOBIBS_CONTAINER_SKIP"
  else
    echo "SKIP: no cached Debian 12 root file system in $CACHE (make it once with"
    echo "      scripts/container/rootfs_test.sh, ~2 min, or set DOBIBS_CONTAINER_TEST=1)"
  fi
  exit 77
fi

for kind in runtime $( ((BUILD_IN_ROOTFS)) && echo build); do
  set +e
  out=$("$HERE/rootfs.sh" "$kind" "$CACHE/$kind" 2>&1)
  rc=$?
  set -e
  printf '%s\n' "$out" | sed 's/^/  /'
  if ((rc == 77)); then echo "SKIP: no $kind root file system"; exit 77; fi
  ((rc == 0)) || { echo "FAIL: $kind root file system"; exit 1; }
done

W=$(mktemp -d /tmp/dobibs-container-test.XXXXXX)
chmod 755 "$W"
cleanup() { rm -rf --one-file-system "$W"; }
trap cleanup EXIT
IMG=$W/image
cp -a "$CACHE/runtime" "$IMG"
chmod 755 "$IMG"
say "image: a copy of $CACHE/runtime ($(du -sh "$IMG" | cut -f1))"

# --- dobibs-sim into the image ---------------------------------------------------------------
if ((BUILD_IN_ROOTFS)); then
  BR=$CACHE/build
  git clone --quiet "$REPO" "$W/src"
  mkdir -p "$W/opt" "$W/tmp"
  say "building $(git -C "$W/src" describe --always --dirty) inside $BR with scripts/container/build.sh"
  if unshare --mount --propagation private bash -c '
      set -euo pipefail
      BR=$1 W=$2
      mkdir -p "$BR/src" "$BR/opt/dobibs" "$BR/tmp"
      mount --bind "$W/src" "$BR/src"
      mount --bind "$W/opt" "$BR/opt/dobibs"
      mount --bind "$W/tmp" "$BR/tmp"
      mount -t proc proc "$BR/proc"
      chroot "$BR" /src/scripts/container/build.sh /src /opt/dobibs /tmp/build
    ' build "$BR" "$W" >"$W/build.log" 2>&1; then
    pass "built in Debian 12 with build-packages.txt ($(tail -n 1 "$W/build.log"))"
  else
    tail -n 20 "$W/build.log"
    fail "the build inside the build root file system failed"
    exit 1
  fi
  cp -a "$W/opt/." "$IMG/usr/local/"
else
  [[ -x $BUILD_DIR/dobibs-sim ]] || { echo "FAIL: no $BUILD_DIR/dobibs-sim (build it, or --build)"; exit 1; }
  cmake --install "$BUILD_DIR" --prefix "$IMG/usr/local" >/dev/null
  say "installed the host build $BUILD_DIR into the image's /usr/local"
fi
chroot "$IMG" useradd --create-home --uid 1000 dobibs

# In the image as uid 1000, /proc mounted, a private mount namespace.
inside() {
  unshare --mount --propagation private bash -c '
    img=$1; shift
    mount -t proc proc "$img/proc"
    exec chroot --userspec=1000:1000 "$img" /usr/bin/env -i PATH=/usr/local/bin:/usr/bin:/bin \
      HOME=/home/dobibs bash -c "cd /home/dobibs && $1"
  ' inside "$IMG" "$1"
}

# --- what the image holds ----------------------------------------------------------------------
if v=$(inside 'dobibs-sim --version') && [[ $v == dobibs-sim* ]]; then
  pass "dobibs-sim --version in the image: $v"
else
  fail "dobibs-sim does not run in the image: $v"
fi
if [[ $(inside 'id -u') == 1000 ]] && ! inside 'touch /usr/local/x' 2>/dev/null; then
  pass "inside the image the commands run as uid 1000 (not root: /usr/local is not writable)"
else
  fail "the commands in the image do not run as an unprivileged user"
fi
libs=$(inside 'ldd /usr/local/bin/dobibs-sim' 2>&1 || true)
missing=$(grep 'not found' <<<"$libs" || true)
if [[ -z $missing && $libs == *libhdf5* && $libs == *libsundials_cvode* ]]; then
  pass "every shared library of dobibs-sim is found in the image"
else
  fail "libraries missing in the image: $missing $(head -n 3 <<<"$libs")"
fi
devs=$(chroot "$IMG" dpkg-query -W -f='${Package}\n' | grep -E -- '-dev$|^(gcc|g\+\+|cpp|cmake|make|build-essential|clang)(-[0-9]+)?$' || true)
tools=$(inside 'for c in cc gcc g++ c++ cmake make; do command -v $c; done' || true)
if [[ -z $devs && -z $tools ]]; then
  pass "no compiler, CMake, make or -dev package in the image ($(chroot "$IMG" dpkg-query -W | wc -l) packages)"
else
  fail "build dependencies in the image: $devs $tools"
fi
if inside 'dobibs-sim validate /usr/local/share/dobibs-sim/configs/paper/table1.yaml' >"$W/validate.out" 2>&1; then
  pass "validate of the bundled configs/paper/table1.yaml: $(tail -n 1 "$W/validate.out")"
else
  fail "validate in the image: $(cat "$W/validate.out")"
fi

# --- a sharded sweep and merge inside, against the host ---------------------------------------
sweep_text() {  # sweep_text SCENARIO_FILE
  printf '%s\n' "name: container_small" "controllers: [bs, dob_ibs]" "scenarios:" \
    "  - name: paper" "    file: $1" "    set: {duration: 3, metrics.window_start: 1.5}" \
    "seeds: 3" "base_seed: 2020" "traces: none"
}
sweep_text /usr/local/share/dobibs-sim/configs/paper/scenario.yaml >"$IMG/home/dobibs/small.yaml"
chown 1000:1000 "$IMG/home/dobibs/small.yaml"
mkdir -p "$W/host"
sweep_text "$REPO/configs/paper/scenario.yaml" >"$W/host/small.yaml"
"$BUILD_DIR/dobibs-sim" sweep "$W/host/small.yaml" -o "$W/host/out" -j 2 -q
if inside 'dobibs-sim sweep small.yaml -o out --shard 0/2 -q -j 1 && dobibs-sim sweep small.yaml -o out --shard 1/2 -q -j 2 && dobibs-sim merge out' \
    >"$W/sweep.out" 2>&1; then
  pass "in the image: sweep --shard 0/2, --shard 1/2, merge ($(grep -c . "$IMG/home/dobibs/out/runs.csv") lines in runs.csv)"
else
  fail "sharded sweep in the image: $(tail -n 5 "$W/sweep.out")"
fi
for f in runs.csv summary.csv summary.md; do
  if cmp -s "$W/host/out/$f" "$IMG/home/dobibs/out/$f"; then
    pass "$f of the sharded sweep in the image identical to the host's"
  else
    fail "$f differs between the image and the host"
    diff "$W/host/out/$f" "$IMG/home/dobibs/out/$f" | head -n 6 || true
  fi
done

# --- sweep --plan --container: the generated scripts, apptainer stood in for -----------------
mkdir -p "$W/plan/bin"
cp "$REPO/tests/container/apptainer_chroot.sh" "$W/plan/bin/apptainer"
chmod 755 "$W/plan/bin/apptainer"
"$BUILD_DIR/dobibs-sim" sweep "$W/host/small.yaml" -o "$W/plan/out" --plan --tasks 2 --container "$IMG" \
  >"$W/plan.out" 2>"$W/plan.err"
chown -R 1000:1000 "$W/plan/out"
if grep -q '^exec "$container" exec --bind ' "$W/plan/out/sweep.sbatch"; then
  pass "--plan --container wrote the apptainer exec line: $(grep '^exec ' "$W/plan/out/sweep.sbatch" | cut -c1-150)..."
else
  fail "no apptainer exec line in sweep.sbatch"
fi
set +e
for k in 0 1; do
  PATH=$W/plan/bin:$PATH SLURM_ARRAY_TASK_ID=$k SLURM_CPUS_PER_TASK=1 bash "$W/plan/out/sweep.sbatch" \
    >>"$W/tasks.out" 2>&1 || echo "STEP-FAILED: task $k" >>"$W/tasks.out"
done
PATH=$W/plan/bin:$PATH SLURM_JOB_ID=1 bash "$W/plan/out/merge.sbatch" >>"$W/tasks.out" 2>&1 \
  || echo "STEP-FAILED: merge" >>"$W/tasks.out"
set -e
if ! grep -q STEP-FAILED "$W/tasks.out" && [[ -f $W/plan/out/summary.csv ]]; then
  pass "the generated sweep.sbatch (tasks 0 and 1) and merge.sbatch ran in the image as uid 1000"
else
  fail "the generated container scripts failed: $(tail -n 8 "$W/tasks.out")"
fi
owner=$(stat -c %u "$W/plan/out/summary.csv" 2>/dev/null || echo none)
[[ $owner == 1000 ]] && pass "their outputs belong to uid 1000" || fail "summary.csv owned by $owner, expected 1000"
for f in runs.csv summary.csv; do
  if cmp -s "$W/host/out/$f" "$W/plan/out/$f"; then
    pass "$f of the --container scripts identical to the host's"
  else
    fail "$f of the --container scripts differs from the host's"
  fi
done

say "done in $((SECONDS - T0)) s: $PASSED passed, $FAILED failed"
echo "$PASSED passed, $FAILED failed"
((FAILED == 0))
