#!/usr/bin/env bash
# Set up, build and run the whole test suite: unit and closed-loop tests, CLI and script tests,
# HDF5 read-back, kill/resume and disk faults, a real single-node SLURM cluster, the container
# recipe in a Debian 12 root file system, then the hardening stage (ASan+UBSan build running the
# tests and the malformed corpus; a bounded libFuzzer run of each fuzz target).
# DOBIBS_FUZZ_SECONDS (default 60) bounds the fuzzing; DOBIBS_SKIP_HARDENING=1 skips that stage.
#
# The container test (ctest container_rootfs, scripts/container/rootfs_test.sh) needs a Debian 12
# root file system holding only the run-time packages. scripts/container/rootfs.sh makes it with
# debootstrap from Debian's archive (~2 min, mostly download and unpacking) in the background
# while the build runs, into $DOBIBS_ROOTFS_CACHE/runtime (default /var/tmp/dobibs-rootfs, kept
# for later runs: seconds then); the container test waits for it. Where it cannot be made (not
# root, the archive unreachable) the test is skipped and says why. DOBIBS_CONTAINER_TEST=0 makes
# no root file system (the test then runs only when one is cached).
# The sanitizer build runs beside ctest at the lowest priority (nice 19: it takes the cores
# ctest leaves idle, in its serial tests and waits) and at full priority once ctest is done;
# then scripts/hardening.sh runs the rest. Prints the time of each stage.
set -euo pipefail
cd "$(dirname "$0")/.."
t_all=$(date +%s)
stage() { echo "test.sh: $1: $(($(date +%s) - $2)) s" >&2; }
build_dir=${BUILD_DIR:-build}

hardening=1
[ "${DOBIBS_SKIP_HARDENING:-0}" != 1 ] || hardening=0

# The packages first: the root file system's debootstrap (installed by rootfs.sh when missing)
# must not run apt-get beside setup.sh's, nor clang's beside the SLURM test's.
scripts/setup.sh --packages-only
[ "$hardening" = 0 ] || scripts/hardening.sh --packages-only
rootfs_pid=""
if [ "${DOBIBS_CONTAINER_TEST:-}" != 0 ]; then
  mkdir -p "$build_dir"
  rootfs_log=$build_dir/container-rootfs.log
  scripts/container/rootfs.sh runtime "${DOBIBS_ROOTFS_CACHE:-/var/tmp/dobibs-rootfs}/runtime" \
    >"$rootfs_log" 2>&1 &
  rootfs_pid=$!
fi
t0=$(date +%s)
scripts/setup.sh
stage "build" "$t0"

t0=$(date +%s)
if [ -n "$rootfs_pid" ]; then
  rc=0
  wait "$rootfs_pid" || rc=$?
  sed 's/^/  /' "$rootfs_log" >&2
  case $rc in
    0) ;;
    77) DOBIBS_CONTAINER_SKIP=$(tail -n 1 "$rootfs_log" | sed 's/^rootfs: //')
        export DOBIBS_CONTAINER_SKIP
        echo "test.sh: the container test is skipped: $DOBIBS_CONTAINER_SKIP" >&2 ;;
    *) export DOBIBS_CONTAINER_TEST=1 ;;  # the test makes it again and fails, saying why
  esac
  stage "container root file system (after the build)" "$t0"
fi

asan_pid=""
if [ "$hardening" = 1 ]; then
  t_asan=$(date +%s)
  asan_log=$build_dir/hardening-build-beside-ctest.log
  # Its own process group (setsid), so that it can be reniced and stopped as a whole.
  setsid -w nice -n 19 scripts/hardening.sh --build-only >"$asan_log" 2>&1 &
  asan_pid=$!
  trap 'kill -- -"$asan_pid" 2>/dev/null || true' EXIT
fi
t0=$(date +%s)
(cd "$build_dir" && ctest --output-on-failure -j "$(nproc)" --timeout 600)
stage "ctest" "$t0"
if [ "$hardening" = 1 ]; then
  t0=$(date +%s)
  renice -n 0 -g "$asan_pid" >/dev/null 2>&1 || true  # lowering the nice value needs root
  rc=0
  wait "$asan_pid" || rc=$?
  trap - EXIT
  stage "sanitizer build beside ctest (exit $rc; log $asan_log), after ctest" "$t0"
  stage "sanitizer build beside ctest, in all" "$t_asan"
  t0=$(date +%s)
  scripts/hardening.sh "${DOBIBS_FUZZ_SECONDS:-60}"  # builds what is left (all, if it failed)
  stage "hardening" "$t0"
fi
stage "total" "$t_all"
