#!/bin/bash
# The Ogre's default bake (issue 15's bar: <= 4 s wall on 2 threads, <= 1 GB), RUNS times, beside
# the uniform bake (--levels 1) as the baseline, measured in the same run: wall, user+sys CPU,
# peak RSS, and whether the default was routed to the uniform bake (cmp against --levels 1).
#   tests/bench/ogre_default_bake.sh [BUILD] [RUNS] [OUT]
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build}"; runs="${2:-5}"; out="${3:-$(mktemp -d /tmp/cagebake-ogre-default.XXXXXX)}"
B="$build/bin/cagebake" cage=../shared/data/qmvc/Ogre_Cage.obj
mkdir -p "$out"
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
printf "%-10s %4s %8s %8s %8s\n" variant run wall_s cpu_s peak_MiB
for r in $(seq 1 "$runs"); do
  for v in default uniform; do
    extra=(); [ "$v" = uniform ] && extra=(--levels 1)
    /usr/bin/time -f "%e %U %S %M" -o "$out/time" "$B" bake "$cage" -o "$out/$v.vdb" --quiet "${extra[@]}"
    read -r wall user sys rss < "$out/time"
    printf "%-10s %4d %8.2f %8.2f %8.0f\n" "$v" "$r" "$wall" "$(echo "$user + $sys" | bc)" "$(echo "$rss / 1024" | bc)"
  done
done
cmp -s "$out/default.vdb" "$out/uniform.vdb" && echo "default bake: routed to the uniform bake (cmp-identical to --levels 1)" \
  || echo "default bake: adaptive (differs from --levels 1)"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
