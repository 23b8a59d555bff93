#!/usr/bin/env bash
# Build the seed corpus of a fuzz target (tests/fuzz/fuzz_*.cpp).
#   config (default): every configs/**/*.yaml and tests/malformed/**/*.yaml, plus a few --set
#                     override strings (fuzz_config tries every input both as a file and as an
#                     override)
#   csv:              wind CSVs and CSVs of states (valid ones and tests/malformed/*.csv)
#   trace:            a few byte patterns (fuzz_trace reads its input as choices, not as HDF5)
# Usage: tests/fuzz/build_corpus.sh REPO_ROOT CORPUS_DIR [config|csv|trace]   (CORPUS_DIR is emptied)
set -euo pipefail
root=${1:?usage: build_corpus.sh REPO_ROOT CORPUS_DIR [config|csv|trace]}
out=${2:?usage: build_corpus.sh REPO_ROOT CORPUS_DIR [config|csv|trace]}
kind=${3:-config}
rm -rf "$out"
mkdir -p "$out"
n=0
copy_all() {  # copy_all FIND_ARGS...: every matching file, named by its path
  while IFS= read -r -d '' f; do
    rel=${f#"$root"/}
    cp "$f" "$out/${rel//\//__}"
    n=$((n + 1))
  done < <(find "$@" -type f -print0 | sort -z)
}
case "$kind" in
config)
  copy_all "$root/configs" "$root/tests/malformed" -name '*.yaml'
  # Overrides as the CLI's --set receives them.
  overrides=(
    'duration=3'
    'controller.gains.k1=5'
    'controller.type=bs'
    'controller.mode=continuous'
    'trajectory={type: circle, radius: 1, period: 10, center: [0, 0, -1]}'
    'trajectory.type=hover'
    'wind.mean=[0, -5, 0]'
    'sensors.position={noise_std: [0.1, 0.1, 0.1], rate: 50, delay: 0.04}'
    'metrics.window_start=1'
    'metrics.window_end=30'
    'integrator.method=bdf'
    'vehicle.mass=1.2'
    'initial.position=[0, 0, -1]'
    'output.path=out/x.h5'
    'wind.mean=&a [*a]'
    'controller.gains={k1: &k 4, k2: *k}'
    'trajectory=[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]'
    'sitl={enabled: true, preset: "2019"}'
    'sitl.output_clock={mean: 0.0005, spread: 0, quantum: 0.001, min_period: 0}'
    'wind={model: dryden, turbulence: {scale_length: [1e5, 1e5, 1e5], airspeed: 0.1}}'
  )
  # Alias and nesting shapes, small enough to be mutated into bombs.
  printf 'a: &a [*a]\n' > "$out/alias_self"
  printf 'l0: &l0 [x, x, x]\nl1: &l1 [*l0, *l0, *l0]\nl2: &l2 [*l1, *l1, *l1]\n' > "$out/alias_laughs"
  printf 'sensors:\n  position: &s {noise_std: [0.01, 0.01, 0.01], rate: 50, delay: 0.04}\n  velocity: *s\n' > "$out/alias_reuse"
  printf 'a: {a: {a: {a: {a: [[[[1]]]]}}}}\n' > "$out/nesting"
  printf 'duration: 3\n---\nduration: 5\n' > "$out/two_documents"
  printf '\xef\xbb\xbfduration: 3\n\xef\xbb\xbfseed: 1\n' > "$out/bom_keys"
  n=$((n + 6))
  for i in "${!overrides[@]}"; do
    printf '%s' "${overrides[$i]}" > "$out/override_$i"
    n=$((n + 1))
  done
  ;;
csv)
  copy_all "$root/tests/malformed" -name '*.csv'
  h='t,p_x,p_y,p_z,v_x,v_y,v_z,q_w,q_x,q_y,q_z,omega_x,omega_y,omega_z,delta1_x,delta1_y,delta1_z,z_x,z_y,z_z,u'
  r='1,1,0,-1,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0,10'
  printf '%s\n%s\n%s\n' "$h" "$r" "$r" > "$out/states"
  printf '\xef\xbb\xbf%s\r\n%s\r\n' "$h" "$r" > "$out/states_bom_crlf"
  printf '# comment\n\n%s\n%s\n# end\n' "$h" "$r" > "$out/states_comments"
  printf 't,wn,we,wd\n0,1,2,3\n0.5,-1,2.5,0\n10,0,0,1e3\n' > "$out/wind"
  printf '# measured\n t , wn , we , wd\n0, 1, 2, 3\n\n2,3,2,-1\n' > "$out/wind_padded"
  printf '\xef\xbb\xbft,wn,we,wd\r\n0,1,2,3\r\n' > "$out/wind_bom_crlf"
  n=$((n + 6))
  ;;
trace)
  for i in 1 2 3 4 5 6 7 8; do  # deterministic byte patterns of different strides
    seq -s ' ' "$i" "$((i * 3))" 900 | head -c 256 > "$out/pattern_$i"
  done
  printf '\x20\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff' > "$out/valid_ish"
  head -c 512 /dev/zero | tr '\0' '\377' > "$out/all_ones"
  n=$((n + 10))
  ;;
*)
  echo "build_corpus.sh: unknown kind '$kind' (config, csv or trace)" >&2
  exit 2
  ;;
esac
echo "$n seed inputs in $out"
