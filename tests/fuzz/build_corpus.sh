#!/usr/bin/env bash
# Build the seed corpus of tests/fuzz/fuzz_config.cpp: every configs/**/*.yaml and
# tests/malformed/**/*.yaml, plus a few --set override strings (the target tries every input
# both as a file and as an override).
# Usage: tests/fuzz/build_corpus.sh REPO_ROOT CORPUS_DIR   (CORPUS_DIR is emptied first)
set -euo pipefail
root=${1:?usage: build_corpus.sh REPO_ROOT CORPUS_DIR}
out=${2:?usage: build_corpus.sh REPO_ROOT CORPUS_DIR}
rm -rf "$out"
mkdir -p "$out"
n=0
while IFS= read -r -d '' f; do
  rel=${f#"$root"/}
  cp "$f" "$out/${rel//\//__}"
  n=$((n + 1))
done < <(find "$root/configs" "$root/tests/malformed" -name '*.yaml' -type f -print0 | sort -z)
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
)
# Alias and nesting shapes, small enough to be mutated into bombs.
printf 'a: &a [*a]\n' > "$out/alias_self"
printf 'l0: &l0 [x, x, x]\nl1: &l1 [*l0, *l0, *l0]\nl2: &l2 [*l1, *l1, *l1]\n' > "$out/alias_laughs"
printf 'sensors:\n  position: &s {noise_std: [0.01, 0.01, 0.01], rate: 50, delay: 0.04}\n  velocity: *s\n' > "$out/alias_reuse"
printf 'a: {a: {a: {a: {a: [[[[1]]]]}}}}\n' > "$out/nesting"
printf 'duration: 3\n---\nduration: 5\n' > "$out/two_documents"
n=$((n + 5))
for i in "${!overrides[@]}"; do
  printf '%s' "${overrides[$i]}" > "$out/override_$i"
  n=$((n + 1))
done
echo "$n seed inputs in $out"
