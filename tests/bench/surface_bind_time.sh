#!/usr/bin/env bash
# Bind time of a model from a bake, before/after: `cagebake bind BAKE MODEL --json` with two
# binaries (e.g. a main build's and this one's), alternating, N runs each; prints the min and
# max of `seconds` (the bind itself, without opening the bake) and `points_near_surface`.
# Usage: tests/bench/surface_bind_time.sh BEFORE_BIN AFTER_BIN BAKE MODEL [N] [extra bind args]
set -euo pipefail
before="$1" after="$2" bake="$3" model="$4" n="${5:-5}"
shift 4; [ $# -gt 0 ] && shift
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for bin in "$before" "$after"; do : > "$out/$(echo "$bin" | md5sum | cut -c1-8)"; done
for ((i = 0; i < n; ++i)); do
  for bin in "$before" "$after"; do
    "$bin" bind "$bake" "$model" -o "$out/w.cbw" --json --quiet "$@" |
      python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["seconds"], j["points_near_surface"])' \
      >> "$out/$(echo "$bin" | md5sum | cut -c1-8)"
  done
done
for bin in "$before" "$after"; do
  sort -n "$out/$(echo "$bin" | md5sum | cut -c1-8)" |
    awk -v b="$bin" 'NR == 1 {lo = $1; near = $2} {hi = $1} END {printf "%s: seconds %.4f .. %.4f (%d runs), points_near_surface %d\n", b, lo, hi, NR, near}'
done
