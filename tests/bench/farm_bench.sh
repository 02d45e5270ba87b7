#!/usr/bin/env bash
# The farm bar (docs/farm.md): wall time of `python3 -m cagebake.farm bake` on a local Dask cluster
# of 2 workers against 1 worker, one thread per worker and per part, the same parts; the merged
# file is compared (cmp) with a one-process bake. Prints one table and the load average.
# Usage: tests/bench/farm_bench.sh [BUILD] [CAGE] [RESOLUTION] [PARTS] [RUNS] [OUT]
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build}" cage="${2:-../shared/data/qmvc/Ogre_Cage.obj}" n="${3:-256}" parts="${4:-2}" runs="${5:-1}"
out="${6:-$(mktemp -d /tmp/cagebake-farm-bench.XXXXXX)}"
bin="$(cd "$build/bin" && pwd)/cagebake"
mkdir -p "$out"
export PYTHONPATH="$PWD/python${PYTHONPATH:+:$PYTHONPATH}"
# Wall seconds on stdout; the run's CPU seconds (user + sys of it and every process it waited for:
# the Dask workers and their cagebake runs) appended to $out/cpu, which a loaded machine inflates far less.
t() {
  local s; s=$(date +%s.%N)
  /usr/bin/time -f "%U %S" -o "$out/time" "$@" >/dev/null 2>"$out/last.err" || { cat "$out/last.err" >&2; exit 1; }
  echo "$(date +%s.%N) - $s" | bc
  awk '{print $1 + $2}' "$out/time" > "$out/cpu"
}
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
whole=$(t "$bin" bake "$cage" -o "$out/whole.vdb" --resolution "$n" --threads 1 --quiet)
printf "%-44s %8s %8s\n" "workload" "wall s" "CPU s"
printf "%-44s %8.1f %8.1f\n" "cagebake bake, 1 thread (baseline)" "$whole" "$(cat "$out/cpu")"
for r in $(seq "$runs"); do
  for w in 1 2; do
    s=$(t /usr/bin/python3 -m cagebake.farm bake "$cage" -o "$out/farm$w.vdb" --resolution "$n" --parts "$parts" \
          --workers "$w" --threads-per-worker 1 --part-threads 1 --cagebake "$bin" --work "$out/work$w")
    cmp "$out/farm$w.vdb" "$out/whole.vdb" || { echo "farm bake with $w workers differs from the whole bake" >&2; exit 1; }
    eval "w$w=$s"
    printf "%-44s %8.1f %8.1f\n" "farm bake, $parts parts, $w worker(s) (run $r)" "$s" "$(cat "$out/cpu")"
  done
  printf "%-44s %8.3f  (bar <= 0.65)\n" "ratio 2 workers / 1 worker (run $r)" "$(echo "$w2 / $w1" | bc -l)"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
rm -rf "$out"
