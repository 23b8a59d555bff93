#!/usr/bin/env bash
# Sanitizer and fuzz hardening of dobibs-sim, one clang build in build-asan/ (ASan + UBSan, and
# libFuzzer's coverage instrumentation so that the fuzz target links the same libraries):
#   (a) the GoogleTest suite, the malformed-config corpus (tests/cli/run_malformed.py, which
#       also rejects any sanitizer text on stderr) and a few real CLI runs (run, a threaded
#       sweep with traces and its resume, merge, verify, validate, dump-config), with leak
#       detection on and every report fatal;
#   (b) the fuzz targets in tests/fuzz for SECONDS each: fuzz_config (the config loader, seeded
#       with every configs/**/*.yaml, tests/malformed/**/*.yaml and some --set strings, with
#       tests/fuzz/yaml.dict), fuzz_csv (the wind CSV, its string parser against its file reader,
#       and eval-controller's CSV of states) and fuzz_trace (the trace reader of eval-controller
#       --trace on valid HDF5 files of any content). Any crash, sanitizer report, leak, timeout or
#       OOM fails; the reproducer is kept in build-asan/artifacts/. One input may take at most
#       5 s, 1 GiB RSS and a 512 MiB single allocation: a reader that parses a 8 KiB input longer
#       or bigger than that has an unbounded expansion (alias bombs, nesting), a finding.
# (a)'s tests and (b)'s fuzzers run side by side (one process each: a core each on two cores).
#
# Usage: scripts/hardening.sh [SECONDS]   (fuzzing time per target; default $DOBIBS_FUZZ_SECONDS,
#                                          else 60; 0 skips fuzzing)
#        scripts/hardening.sh --packages-only   only install clang when missing
#        scripts/hardening.sh --build-only      only install clang and build (scripts/test.sh
#                                               builds beside ctest, then runs the rest)
# Environment: BUILD_ASAN (default build-asan), JOBS (build parallelism, default nproc).
# Installs clang and libclang-rt-dev when missing. Prints the figures; non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
only=""
case ${1:-} in --packages-only | --build-only) only=$1; shift ;; esac
secs=${1:-${DOBIBS_FUZZ_SECONDS:-60}}
asan_dir=${BUILD_ASAN:-build-asan}
jobs=${JOBS:-$(nproc)}
py=/usr/bin/python3

# Ninja builds the objects of dependent libraries in parallel (make waits for each library).
gen=()
if command -v ninja >/dev/null; then gen=(-G Ninja); fi
generator_args() {  # keep the generator an existing build directory was made with
  if [ -f "$1/CMakeCache.txt" ]; then return; fi
  printf '%s\n' "${gen[@]}"
}

t_all=$(date +%s)
now() { date +%s; }
log() { echo "hardening: $*" >&2; }
fail() { log "FAIL: $*"; exit 1; }

# Every sanitizer report is fatal; leaks are reported at exit.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
export LSAN_OPTIONS=report_objects=1

tests_run=0
malformed=0
cli_runs=0
fuzz_execs=0
t_asan_build=0
t_asan_tests=0
t_fuzz_build=0
t_fuzz_run=0

# ----------------------------------------------------------------------------------------------
# clang with libFuzzer (Debian: clang, libclang-rt-dev), installed when missing.
  probe=$(mktemp -d)
  echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }' >"$probe/p.cpp"
  if ! clang++ -fsanitize=fuzzer,address,undefined "$probe/p.cpp" -o "$probe/p" >/dev/null 2>&1; then
    SUDO=""
    [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    log "installing clang and libclang-rt-dev (libFuzzer)"
    $SUDO apt-get update -q >&2
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends \
      clang libclang-rt-dev >&2
    clang++ -fsanitize=fuzzer,address,undefined "$probe/p.cpp" -o "$probe/p" ||
      fail "clang++ cannot link a libFuzzer target"
  fi
  rm -rf "$probe"
[ "$only" != --packages-only ] || exit 0
san="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link -fno-omit-frame-pointer -O1 -g1"

# ----------------------------------------------------------------------------------------------
# (a) ASan + UBSan (clang)
{
  t0=$(now)
  log "configuring $asan_dir (clang, ASan+UBSan, libFuzzer instrumentation)"
  # One clang build serves both stages: ASan + UBSan everywhere, and libFuzzer's coverage
  # instrumentation (fuzzer-no-link) so the fuzz target links against the same libraries. One
  # build instead of a gcc one and a clang one halves the stage's cost on two cores.
  # -O1 -g1 (line tables): a third faster to build than -O2 -g, with file:line in every report.
  # The test programs (tests/: the GoogleTest sources, the test plug-ins) are compiled without
  # the coverage instrumentation, which only the fuzzed code needs (DOBIBS_TEST_COMPILE_OPTIONS
  # in tests/CMakeLists.txt): -15 % of their build time, the same sanitizer checks. (-O0 would
  # halve their build time but more than double the GoogleTest suite's time under ASan.)
  mapfile -t g < <(generator_args "$asan_dir")
  CC=clang CXX=clang++ cmake "${g[@]}" -S . -B "$asan_dir" -DCMAKE_BUILD_TYPE=None \
        -DCMAKE_C_FLAGS="$san" -DCMAKE_CXX_FLAGS="$san" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
        -DDOBIBS_TEST_COMPILE_OPTIONS="-fno-sanitize=fuzzer-no-link" \
        -DDOBIBS_FUZZ=ON -DDOBIBS_BUILD_BENCH=OFF -DDOBIBS_BUILD_TESTS=ON -DDOBIBS_WERROR=OFF >/dev/null
  log "building $asan_dir (clang, ASan+UBSan, -j $jobs)"
  if ! cmake --build "$asan_dir" -j "$jobs" --target dobibs-sim dobibs_tests dobibs_fuzz_config \
       dobibs_fuzz_csv dobibs_fuzz_trace \
       >"$asan_dir/hardening-build.log" 2>&1; then
    grep -E -A5 "error|Error" "$asan_dir/hardening-build.log" | head -n 60 >&2
    fail "the sanitizer build failed (log: $asan_dir/hardening-build.log)"
  fi
  t_asan_build=$(( $(now) - t0 ))
  log "sanitizer build: $t_asan_build s"
}
[ "$only" != --build-only ] || exit 0

# The tests under the sanitizers; run beside the fuzzing (below).
sanitizer_tests() {
  t0=$(now)
  log "GoogleTest suite under ASan+UBSan"
  gtest_log="$asan_dir/hardening-gtest.log"
  if ! "$asan_dir/tests/dobibs_tests" --gtest_brief=1 >"$gtest_log" 2>&1; then
    tail -n 60 "$gtest_log" >&2
    fail "dobibs_tests under sanitizers (log: $gtest_log)"
  fi
  if grep -qE "AddressSanitizer|LeakSanitizer|runtime error:" "$gtest_log"; then
    grep -nE -A20 "AddressSanitizer|LeakSanitizer|runtime error:" "$gtest_log" | head -n 60 >&2
    fail "sanitizer report in the GoogleTest run (log: $gtest_log)"
  fi
  tests_run=$(sed -n 's/^\[==========\] \([0-9]*\) tests\? from .* ran\..*/\1/p' "$gtest_log" | tail -n 1)
  [ -n "$tests_run" ] || fail "cannot read the test count from $gtest_log"
  log "$tests_run tests passed under ASan+UBSan"

  log "malformed corpus under ASan+UBSan"
  mal_log="$asan_dir/hardening-malformed.log"
  if ! "$py" tests/cli/run_malformed.py "$asan_dir/dobibs-sim" tests/malformed >"$mal_log" 2>&1; then
    grep -A8 '^FAIL' "$mal_log" | head -n 60 >&2
    fail "malformed corpus under sanitizers (log: $mal_log)"
  fi
  malformed=$(sed -n 's/^\([0-9]*\) passed, 0 failed$/\1/p' "$mal_log" | tail -n 1)
  [ -n "$malformed" ] || fail "cannot read the malformed count from $mal_log"
  log "$malformed malformed inputs rejected cleanly"

  # Real runs: the HDF5 writers, the sweep's worker threads, resume, verify.
  log "CLI runs under ASan+UBSan"
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  bin="$root/$asan_dir/dobibs-sim"
  case "$asan_dir" in /*) bin="$asan_dir/dobibs-sim" ;; esac
  cat >"$work/sweep.yaml" <<EOF
name: hardening
controllers: [bs, dob_bs, ibs, dob_ibs]
scenarios:
  - name: paper
    file: $root/configs/paper/scenario.yaml
    set: {duration: 1, metrics.window_start: 0.5}
seeds: 2
traces: all
EOF
  cli() {
    local want=$1
    shift
    local rc=0
    (cd "$work" && "$bin" "$@") >"$work/out.log" 2>&1 || rc=$?
    if [ "$rc" != "$want" ] || grep -qE "AddressSanitizer|LeakSanitizer|runtime error:" "$work/out.log"; then
      head -n 60 "$work/out.log" >&2
      fail "dobibs-sim $* under sanitizers: exit $rc (expected $want)"
    fi
    cli_runs=$((cli_runs + 1))
  }
  cli 0 run -q -o "$work/run.h5" --set duration=5 --set metrics.window_start=1
  cli 0 run -q -o "$work/cont.h5" --set duration=2 --set metrics.window_start=1 \
        --set controller.mode=continuous --set integrator.method=bdf
  cli 0 sweep "$work/sweep.yaml" -o "$work/sweep" -j 2 -q
  # Resume: the journal's last entry cut in half (a torn line, repaired), one record damaged.
  truncate -s -40 "$work/sweep/journal/0-of-1.journal"
  sed -i '3s/\t[0-9a-f]\{16\}$/\t0000000000000000/' "$work/sweep/journal/0-of-1.journal"
  rm -f "$work/sweep/summary.h5"
  cli 0 sweep "$work/sweep.yaml" -o "$work/sweep" -j 2 -q      # resume: re-runs, summaries
  cli 0 merge "$work/sweep"
  cli 0 verify --duration 2
  cli 0 dump-config
  cli 0 validate "$work/sweep.yaml"
  cli 0 dump-config "$work/sweep.yaml"
  cli 2 run -q --set duration=-1
  # The inputs added later: a wind CSV, the SITL replica with its take-off, eval-controller on a
  # CSV of states and on a trace, and refusals of each.
  printf 't,wn,we,wd\n0,0,-15,0\n0.5,1,-14,0.5\n2,0,-15,0\n' >"$work/wind.csv"
  cli 0 run -q -o "$work/wind.h5" --set duration=2 --set metrics.window_start=1 \
        --set wind.model=csv --set wind.csv.path="$work/wind.csv"
  cli 0 run -q --no-trace "$root/configs/sitl/2019.yaml" --set duration=1 \
        --set metrics.window_start=0.5 --set sitl.procedure.enabled=true \
        --set sitl.procedure.hover_duration=2
  cli 0 eval-controller --trace "$work/run.h5" --times 0,1.5,5 -o "$work/eval.json"
  cli 2 eval-controller "$root/tests/malformed/eval_zero_quaternion.csv"
  "$py" -c "import sys; sys.path.insert(0, '$root/python'); import dobibs
dobibs.load_trace('$work/run.h5').write_states_csv('$work/states.csv', [0.5, 1, 4])"
  cli 0 eval-controller "$work/states.csv" -o "$work/eval.csv"
  cli 2 eval-controller "$root/tests/malformed/eval_duplicate_column.csv"
  cli 2 run -q -o "$work/wind.csv" --set wind.model=csv --set wind.csv.path="$work/wind.csv"
  cli 2 validate "$root/tests/malformed/sitl_thrust_min_above_max.yaml"
  log "$cli_runs CLI runs clean"
  t_asan_tests=$(( $(now) - t0 ))
  log "tests under sanitizers: $t_asan_tests s"
}

# ----------------------------------------------------------------------------------------------
# (b) libFuzzer (clang)
fuzz_report=""
fuzz_all() {
  fuzz_dir=$asan_dir
  t0=$(now)
  for target in config csv trace; do
    fuzzer=$(find "$fuzz_dir" -name "dobibs_fuzz_$target" -type f -perm -u+x | head -n 1)
    [ -n "$fuzzer" ] || fail "no dobibs_fuzz_$target in $fuzz_dir"
    seeds="$fuzz_dir/corpus-seed-$target"
    found="$fuzz_dir/corpus-$target"   # new inputs found by the fuzzer; kept between runs
    [ "$target" = config ] && [ -d "$fuzz_dir/corpus" ] && [ ! -d "$found" ] && mv "$fuzz_dir/corpus" "$found"
    mkdir -p "$found" "$fuzz_dir/artifacts"
    bash tests/fuzz/build_corpus.sh "$root" "$seeds" "$target" >&2
    dict=()
    [ "$target" = config ] && dict=(-dict=tests/fuzz/yaml.dict)
    fuzz_log="$fuzz_dir/fuzz-$target.log"
    log "fuzzing $target for $secs s"
    rc=0
    # The CSV and trace targets write their inputs to files: a private scratch directory.
    scratch=$(mktemp -d)
    TMPDIR=$scratch ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
      "$fuzzer" -max_total_time="$secs" -timeout=5 -rss_limit_mb=1024 -malloc_limit_mb=512 \
                -max_len=8192 "${dict[@]}" -artifact_prefix="$fuzz_dir/artifacts/$target-" \
                -print_final_stats=1 "$found" "$seeds" >"$fuzz_log" 2>&1 || rc=$?
    rm -rf "$scratch"
    execs=$(sed -n 's/^Done \([0-9]*\) runs in .*/\1/p' "$fuzz_log" | tail -n 1)
    if [ "$rc" != 0 ] || [ -z "$execs" ] ||
       grep -qE "ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error:|FINDING:" "$fuzz_log"; then
      grep -nE -B2 -A40 "ERROR:|runtime error:|FINDING:|deadly signal|Test unit written" "$fuzz_log" | head -n 100 >&2
      ls -la "$fuzz_dir/artifacts" >&2 || true
      fail "fuzzer finding in $target (exit $rc; log: $fuzz_log; reproducer in $fuzz_dir/artifacts/)"
    fi
    fuzz_execs=$((fuzz_execs + execs))
    fuzz_report="$fuzz_report $target $execs,"
    log "$execs fuzz executions of $target, no finding"
  done
  t_fuzz_run=$(( $(now) - t0 ))
}

# ----------------------------------------------------------------------------------------------
# (a) and (b) side by side: each is one process at a time (the GoogleTest suite runs its tests
# in turn, the fuzzers one after the other), so on two cores each keeps a core, the fuzzers
# their full SECONDS each. Both run to the end; either failing fails the stage.
t0_run=$(now)
results=$asan_dir/hardening-results
rm -f "$results".*
( sanitizer_tests
  printf '%s=%q\n' tests_run "$tests_run" malformed "$malformed" cli_runs "$cli_runs" \
    t_asan_tests "$t_asan_tests" >"$results.tests" ) &
pid_tests=$!
pid_fuzz=""
if [ "$secs" != 0 ]; then
  ( fuzz_all
    printf '%s=%q\n' fuzz_execs "$fuzz_execs" fuzz_report "$fuzz_report" t_fuzz_run "$t_fuzz_run" \
      >"$results.fuzz" ) &
  pid_fuzz=$!
fi
rc_tests=0
wait "$pid_tests" || rc_tests=$?
rc_fuzz=0
[ -z "$pid_fuzz" ] || wait "$pid_fuzz" || rc_fuzz=$?
[ "$rc_tests" = 0 ] && [ -f "$results.tests" ] || fail "the tests under sanitizers (above)"
[ "$rc_fuzz" = 0 ] || fail "the fuzzing (above)"
# shellcheck disable=SC1090
source "$results.tests"
# shellcheck disable=SC1090
[ -z "$pid_fuzz" ] || source "$results.fuzz"
t_run=$(( $(now) - t0_run ))

# ----------------------------------------------------------------------------------------------
echo "hardening summary:"
echo "  tests run under ASan+UBSan:      ${tests_run} GoogleTest tests, ${cli_runs} CLI runs"
echo "  malformed inputs tried:          ${malformed} (all exit 2, no sanitizer text)"
echo "  fuzz executions:                 ${fuzz_execs} (${fuzz_report%,}; ${secs} s per target)"
echo "  time: sanitizer build ${t_asan_build} s, tests ${t_asan_tests} s, fuzzing ${t_fuzz_run} s" \
     "(side by side: ${t_run} s), total $(( $(now) - t_all )) s"
echo "hardening: PASS"
