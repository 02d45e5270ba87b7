#!/usr/bin/env bash
# Peak RSS, CPU seconds and the memory estimate of the same adaptive bakes with several cagebake
# binaries (before/after a memory change), and whether their files are cmp-identical (sha256).
# docs/harmonic.md "Adaptive bake: memory and scale".
# Usage: tests/bench/scale_rss.sh OUT_DIR LABEL=BIN [LABEL=BIN ...]
#   env: CASES="WireSphere:256 ManHead:256" OPTIONS="--levels 4" THREADS=2 MAX_MEMORY=5G
#        (a bake over MAX_MEMORY is refused with exit 69, reported with its estimate)
set -euo pipefail
cd "$(dirname "$0")/../.."
out="$1"
shift
data="${CAGEBAKE_SHARED_DATA:-../shared/data}/qmvc"
mkdir -p "$out"
for c in ${CASES:-WireSphere:256}; do
  IFS=: read -r cage n <<<"$c"
  for lb in "$@"; do
    label="${lb%%=*}" bin="${lb#*=}" tag="${cage}_${n}_${lb%%=*}"
    echo "load before $tag: $(cut -d' ' -f1-3 /proc/loadavg)"
    /usr/bin/time -v "$bin" bake "$data/${cage}_Cage.obj" -o "$out/$tag.vdb" --resolution "$n" --threads "${THREADS:-2}" \
      --max-memory "${MAX_MEMORY:-5G}" ${OPTIONS:---levels 4} --json >"$out/$tag.json" 2>"$out/$tag.time" || true
    python3 - "$out/$tag.json" "$out/$tag.time" "$tag" "$out/$tag.vdb" <<'PY'
import hashlib, json, os, re, sys
t = open(sys.argv[2]).read()
cpu = float(re.search(r"User time \(seconds\): (\S+)", t).group(1)) + float(re.search(r"System time \(seconds\): (\S+)", t).group(1))
rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024
wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", t).group(1)
status = int(re.search(r"Exit status: (\d+)", t).group(1))
if status != 0:
    last = [l for l in t.splitlines() if l.startswith("cagebake:")]
    print(f"{sys.argv[3]}: exit {status} ({last[-1] if last else ''}); CPU {cpu:.1f} s, peak RSS {rss:.0f} MiB")
    sys.exit(0)
j = json.load(open(sys.argv[1]))
a = j["solver"].get("adaptive", {})
sha = hashlib.sha256(open(sys.argv[4], "rb").read()).hexdigest()[:16]
print(f"{sys.argv[3]}: unknowns {a.get('composite_unknowns')}; wall {wall}, CPU {cpu:.1f} s, peak RSS {rss:.0f} MiB, "
      f"estimate {j['estimated_bytes'] / 2**20:.0f} MiB, lanes {j['block_lanes']}, sha256 {sha}")
PY
    rm -f "$out/$tag.vdb"
  done
done
