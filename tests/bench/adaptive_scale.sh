#!/usr/bin/env bash
# Scale of the adaptive bake (issue 15's Scale and Growth bars): per cage and finest resolution N,
# the adaptive bake (--levels L) and, in the same run, the uniform bake at the same N where it fits
# (--levels 1; refused with exit 69 above --max-memory, reported as such). Prints unknowns (and
# stored nodes per level), iterations, seconds per phase, wall, CPU (user + system) and peak RSS
# (/usr/bin/time -v), the file size, and the machine's load before each run (the machine is
# shared: CPU seconds and RSS are the stable figures). docs/harmonic.md "Adaptive bake".
# Usage: tests/bench/adaptive_scale.sh [BUILD_DIR] [OUT_DIR]
#   env: CASES="WireSphere:256:u WireSphere:512 ManHead:1024 Ogre:512:u" (":u": also the uniform bake)
#        LEVELS=5 THREADS=2 UNIFORM=1 (0: no uniform bakes at all)
#        MAX_MEMORY=6G (--max-memory of every bake: the shared machine's cap per process)
#        EXTRA="--uniform-coverage 2" (more bake options, e.g. to force the adaptive bake)
#        BIN=/path/to/cagebake (default BUILD_DIR/bin/cagebake)
#        REF_BIN=/path/to/other/cagebake (also bake the adaptive case with it and compare the weight
#        grids bitwise with tests/bench/vdb_grids_equal.cpp, cage.sdf skipped)
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build}"
out="${2:-$(mktemp -d)}"
data="${CAGEBAKE_SHARED_DATA:-../shared/data}/qmvc"
cases="${CASES:-WireSphere:256:u WireSphere:512:u ManHead:256:u ManHead:512 ManHead:1024 Ogre:256:u Ogre:512:u}"
levels="${LEVELS:-5}"
threads="${THREADS:-2}"
uniform="${UNIFORM:-1}"
mkdir -p "$out"
report() {  # json time tag
  python3 - "$1" "$2" "$3" <<'PY'
import json, re, sys
t = open(sys.argv[2]).read()
wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", t).group(1)
parts = [float(x) for x in wall.split(":")]; wall = sum(p * 60 ** i for i, p in enumerate(reversed(parts)))
cpu = float(re.search(r"User time \(seconds\): (\S+)", t).group(1)) + float(re.search(r"System time \(seconds\): (\S+)", t).group(1))
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
status = int(re.search(r"Exit status: (\d+)", t).group(1))
if status != 0:
    last = [l for l in t.splitlines() if l.startswith("cagebake:")]
    print(f"{sys.argv[3]}: exit {status} ({last[-1] if last else ''}); wall {wall:.1f} s, CPU {cpu:.1f} s, peak RSS {rss:.0f} MiB")
    sys.exit(0)
j = json.load(open(sys.argv[1])); s = j["solver"]
a = s.get("adaptive")
unk = f'{a["composite_unknowns"]} (uniform {a["uniform_unknowns"]}), stored/level {a["stored_per_level"]}' if a else f'{s["voxels"]["unknowns"]}'
sec = " ".join(f"{k} {v:.2f}" for k, v in s["seconds"].items() if v > 0.005)
print(f'{sys.argv[3]}: unknowns {unk}; iterations {s["iterations_max"]}; wall {wall:.1f} s, CPU {cpu:.1f} s, '
      f'peak RSS {rss:.0f} MiB (estimate {j["estimated_bytes"] / 2**20:.0f} MiB), file {j["file_bytes"] / 2**20:.1f} MiB; '
      f'lanes {j["block_lanes"]}; phases: {sec}')
PY
}
run() {  # bin tag cage n levels
  local bin="$1" tag="$2" cage="$3" n="$4" l="$5"
  echo "load before $tag: $(cut -d' ' -f1-3 /proc/loadavg)"
  /usr/bin/time -v "$bin" bake "$data/${cage}_Cage.obj" -o "$out/$tag.vdb" --resolution "$n" --levels "$l" \
    --threads "$threads" --max-memory "${MAX_MEMORY:-6G}" ${EXTRA:-} --json >"$out/$tag.json" 2>"$out/$tag.time" || true
  report "$out/$tag.json" "$out/$tag.time" "$tag"
}
for c in $cases; do
  IFS=: read -r cage n flag <<<"$c"
  run "${BIN:-$build/bin/cagebake}" "${cage}_${n}_L${levels}" "$cage" "$n" "$levels"
  if [ -n "${REF_BIN:-}" ]; then
    run "$REF_BIN" "${cage}_${n}_L${levels}_ref" "$cage" "$n" "$levels"
    [ -x "$build/vdb_grids_equal" ] || g++ -O1 -std=c++17 tests/bench/vdb_grids_equal.cpp -o "$build/vdb_grids_equal" -lopenvdb -ltbb -lImath-3_1
    if [ -f "$out/${cage}_${n}_L${levels}_ref.vdb" ] && [ -f "$out/${cage}_${n}_L${levels}.vdb" ]; then
      "$build/vdb_grids_equal" "$out/${cage}_${n}_L${levels}.vdb" "$out/${cage}_${n}_L${levels}_ref.vdb" --skip cage.sdf || true
    fi
  fi
  if [ "$uniform" = 1 ] && [ "${flag:-}" = u ]; then run "${BIN:-$build/bin/cagebake}" "${cage}_${n}_uniform" "$cage" "$n" 1; fi
  rm -f "$out"/*.vdb
done
