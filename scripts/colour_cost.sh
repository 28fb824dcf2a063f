#!/bin/bash
# The cost of a colour render against the V-band render (README, "Cost"; docs/bench/colour-cost.md):
# `render` and `render --colour` of the default scene and of docs/colour/far-150km-K2.toml with the
# fast method at its default tolerance on the CPU, each the best of N runs (N=5), back to back,
# with the load average after each pair. Run from the repository root after
# `cargo build --release -p skyglow-cli`; SIZE (512x512) and N are read from the environment.
set -euo pipefail
skyglow=${SKYGLOW:-target/release/skyglow}
size=${SIZE:-512x512}
runs=${N:-5}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
best_of() {
  local best=""
  for _ in $(seq "$runs"); do
    /usr/bin/time -o "$out/time" -f "%e" "$skyglow" render "$@" --size "$size" --backend cpu \
      -o "$out/sky.exr" >/dev/null 2>&1
    best=$(awk -v a="${best:-1e9}" -v b="$(cat "$out/time")" 'BEGIN { print (b < a) ? b : a }')
  done
  echo "$best"
}
for scene in default docs/colour/far-150km-K2.toml; do
  args=()
  [ "$scene" != default ] && args=("$scene")
  v=$(best_of "${args[@]}")
  c=$(best_of "${args[@]}" --colour)
  awk -v s="$scene" -v z="$size" -v v="$v" -v c="$c" -v l="$(cut -d' ' -f1 /proc/loadavg)" \
    'BEGIN { printf "%s %s: V %.2f s, colour %.2f s, ratio %.2f (load %s)\n", s, z, v, c, c / v, l }'
done
