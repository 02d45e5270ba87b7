#!/usr/bin/env bash
# The merge's serial phases (docs/farm.md "Where a farm bake's time goes"): runs `cagebake merge
# PARTS... --json` RUNS times with BIN and prints, per phase, the minimum and maximum of its CPU
# and wall seconds, the total wall and the peak RSS. Parts: e.g. the Ogre at 256 in 2 parts,
#   for i in 0 1; do cagebake bake Ogre_Cage.obj --resolution 256 --vertices $i/2 --threads 1 -o p$i.vdb; done
# Usage: tests/bench/merge_phases.sh BIN RUNS OUT.vdb PART...
set -euo pipefail
bin="$1" runs="$2" out="$3"; shift 3
tmp=$(mktemp -d /tmp/cagebake-merge-phases.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq "$runs"); do
  /usr/bin/time -f "%e %M" -o "$tmp/time.$r" "$bin" merge "$@" -o "$out" --json > "$tmp/run.$r.json"
done
python3 - "$tmp" "$runs" <<'PY'
import json, sys
tmp, runs = sys.argv[1], int(sys.argv[2])
phases, totals = {}, []
for r in range(1, runs + 1):
    j = json.load(open("%s/run.%d.json" % (tmp, r)))
    for name, p in j["phases"].items():
        phases.setdefault(name, []).append((p["cpu"], p["wall"]))
    wall, rss = open("%s/time.%d" % (tmp, r)).read().split()
    totals.append((float(wall), int(rss) / 1024))
order = ["index", "check", "fold", "grids", "table", "seal"]
print("%-8s %16s %16s" % ("phase", "CPU s min-max", "wall s min-max"))
for name in order + sorted(set(phases) - set(order)):
    if name in phases:
        c = [x[0] for x in phases[name]]; w = [x[1] for x in phases[name]]
        print("%-8s %7.2f-%-8.2f %7.2f-%-8.2f" % (name, min(c), max(c), min(w), max(w)))
print("total wall %.2f-%.2f s, peak RSS %.0f-%.0f MiB over %d runs" % (
    min(t[0] for t in totals), max(t[0] for t in totals), min(t[1] for t in totals), max(t[1] for t in totals), runs))
PY
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
