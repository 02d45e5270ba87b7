#!/usr/bin/env bash
# A/B solve speed of two cagebake_bench_harmonic binaries, run alternately (the machine is
# shared and noisy: compare ranges, not single runs). Usage:
#   scripts/solve_speed_ab.sh BASE_BENCH NEW_BENCH [RUNS]
# Each run is `--no-bakes --ours-only` (Ogre at 64 and 128, reference at 256, ~15 s quiet); prints
# the setup and solve seconds of the "ours MGPCG, blocks of 16" rows at 64 and 128 per run, and
# min / max per binary at the end.
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: $0 BASE_BENCH NEW_BENCH [RUNS]" >&2
  exit 2
fi
base="$1" new="$2" runs="${3:-3}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for ((k = 1; k <= runs; ++k)); do
  for side in base new; do
    bin="$base"
    [ "$side" = new ] && bin="$new"
    "$bin" --no-bakes --ours-only >"$tmp/out" 2>&1
    # workload ... N unknowns verts iterations setup solve
    awk -v side="$side" -v run="$k" '/^ours MGPCG, blocks of 16/ {
        n = $6; printf "%s run %d: N=%s iterations %s setup %s s solve %s s\n", side, run, n, $(NF-6), $(NF-5), $(NF-4) }' "$tmp/out" |
      tee -a "$tmp/all"
  done
done
for side in base new; do
  for n in 64 128; do
    grep "^$side run .*N=$n " "$tmp/all" | awk -v side="$side" -v n="$n" '{
        s = $(NF-1); if (min == "" || s < min) min = s; if (max == "" || s > max) max = s }
        END { printf "%s N=%s solve: min %s s, max %s s over %d runs\n", side, n, min, max, NR }'
  done
done
