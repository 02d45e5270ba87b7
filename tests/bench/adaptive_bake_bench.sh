#!/usr/bin/env bash
# Adaptive bakes (cagebake bake --levels L) beside the uniform bake at the same finest voxel:
# unknowns, iterations, seconds per phase, wall/CPU seconds and peak RSS (/usr/bin/time -v),
# file size. docs/harmonic.md "Adaptive bake (opt-in, in progress)".
# Usage: tests/bench/adaptive_bake_bench.sh [BUILD_DIR] [OUT_DIR]   (env CAGES, RESOLUTIONS, LEVELS)
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build}"
out="${2:-$(mktemp -d)}"
data="${CAGEBAKE_SHARED_DATA:-../shared/data}/qmvc"
cages="${CAGES:-WireSphere Ogre}"
resolutions="${RESOLUTIONS:-128 256}"
levels="${LEVELS:-1 4 5 6}"
mkdir -p "$out"
for cage in $cages; do
  for n in $resolutions; do
    for l in $levels; do
      tag="${cage}_${n}_L${l}"
      /usr/bin/time -v "$build/bin/cagebake" bake "$data/${cage}_Cage.obj" -o "$out/$tag.vdb" --resolution "$n" \
        --levels "$l" --threads 2 --json >"$out/$tag.json" 2>"$out/$tag.time" || { echo "$tag: failed"; tail -3 "$out/$tag.time"; continue; }
      python3 - "$out/$tag.json" "$out/$tag.time" "$tag" <<'PY'
import json, re, sys
j = json.load(open(sys.argv[1])); t = open(sys.argv[2]).read(); s = j["solver"]
wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", t).group(1)
parts = [float(x) for x in wall.split(":")]; wall = sum(p * 60 ** i for i, p in enumerate(reversed(parts)))
cpu = float(re.search(r"User time \(seconds\): (\S+)", t).group(1)) + float(re.search(r"System time \(seconds\): (\S+)", t).group(1))
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
a = s.get("adaptive")
unk = f'{a["composite_unknowns"]} (uniform {a["uniform_unknowns"]}), stored/level {a["stored_per_level"]}' if a else f'{s["voxels"]["unknowns"]}'
sec = " ".join(f"{k} {v:.2f}" for k, v in s["seconds"].items() if v > 0.005)
print(f'{sys.argv[3]}: unknowns {unk}; iterations {s["iterations_max"]}; wall {wall:.1f} s, CPU {cpu:.1f} s, peak RSS {rss:.0f} MiB, '
      f'file {j["file_bytes"] / 2**20:.1f} MiB; lanes {j["block_lanes"]}; phases: {sec}')
PY
    done
  done
done
