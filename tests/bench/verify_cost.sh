#!/usr/bin/env bash
# Wall time, CPU time (user + system: less noisy on a shared machine) and peak RSS of `cagebake verify BAKE` (docs/verify.md "Cost"), RUNS times each for
# one or more binaries (e.g. this build and a reference build; for a copied build set
# LD_LIBRARY_PATH to its libraries). Prints each run, then min and max per binary.
#   tests/bench/verify_cost.sh BAKE RUNS BINARY [BINARY...]
# Example (the Ogre at 128): build/bin/cagebake bake ../shared/data/qmvc/Ogre_Cage.obj -o /tmp/o128.vdb
#   tests/bench/verify_cost.sh /tmp/o128.vdb 5 build/bin/cagebake
set -euo pipefail
bake="$1" runs="$2"
shift 2
for bin in "$@"; do
  walls=() rss=() cpus=()
  for ((i = 0; i < runs; ++i)); do
    out="$( { /usr/bin/time -v "$bin" verify "$bake" --quiet >/dev/null; } 2>&1 || true)"
    w="$(sed -n 's/.*Elapsed (wall clock) time (h:mm:ss or m:ss): //p' <<<"$out" | awk -F: '{ print ($1 * 60) + $2 }')"
    r="$(sed -n 's/.*Maximum resident set size (kbytes): //p' <<<"$out")"
    c="$(awk -F': ' '/User time \(seconds\)|System time \(seconds\)/ { s += $2 } END { print s }' <<<"$out")"
    echo "$bin run $i: ${w} s wall, ${c} s CPU, $((r / 1024)) MB"
    walls+=("$w") rss+=("$r") cpus+=("$c")
  done
  printf '%s\n' "${walls[@]}" | sort -g | awk -v b="$bin" 'NR == 1 { lo = $1 } { hi = $1 } END { printf "%s wall: min %.2f s, max %.2f s\n", b, lo, hi }'
  printf '%s\n' "${cpus[@]}" | sort -g | awk -v b="$bin" 'NR == 1 { lo = $1 } { hi = $1 } END { printf "%s CPU: min %.2f s, max %.2f s\n", b, lo, hi }'
  printf '%s\n' "${rss[@]}" | sort -g | awk -v b="$bin" 'NR == 1 { lo = $1 } { hi = $1 } END { printf "%s peak RSS: min %d MB, max %d MB\n", b, lo / 1024, hi / 1024 }'
done
