#!/usr/bin/env bash
# The wall-time bars of issues 16, 17 and 19 on the Ogre, measured together on one machine
# (run it on a quiet one: `uptime` is printed first and last). 2 threads unless a bar says 1.
#   tests/bench/quiet_bars.sh [BUILD] [RUNS] [OUT]
# Prints per run: bind from the 128 bake (wall, seconds_open from --json; bars 0.35 s / 0.15 s),
# export of its weights (bar 0.5 s), bind --method pmvc (bar 5 s), and bind --method mvc as the baseline.
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build}" runs="${2:-5}" out="${3:-$(mktemp -d /tmp/cagebake-quiet.XXXXXX)}"
B="$build/bin/cagebake" D=../shared/data/qmvc
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
[ -f "$out/ogre128.vdb" ] || "$B" bake "$D/Ogre_Cage.obj" -o "$out/ogre128.vdb" --quiet
wall() { /usr/bin/time -f %e "$@" 2>&1 >/dev/null | tail -1; }
printf "%-4s %10s %12s %10s %10s %10s\n" run bind_s open_s export_s pmvc_s mvc_s
for r in $(seq "$runs"); do
  b=$(wall "$B" bind "$out/ogre128.vdb" "$D/Ogre.obj" -o "$out/o.cbw" --threads 2 --quiet)
  o=$("$B" bind "$out/ogre128.vdb" "$D/Ogre.obj" -o "$out/o2.cbw" --threads 2 --quiet --json |
      python3 -c 'import json,sys; j=json.load(sys.stdin); print(j["seconds_open"])')
  e=$(wall "$B" export "$out/o.cbw" "$D/Ogre.obj" -o "$out/o.glb" --threads 2 --quiet)
  p=$(wall "$B" bind "$D/Ogre_Cage.obj" "$D/Ogre.obj" -o "$out/p.cbw" --method pmvc --threads 2 --quiet)
  m=$(wall "$B" bind "$D/Ogre_Cage.obj" "$D/Ogre.obj" -o "$out/m.cbw" --method mvc --threads 2 --quiet)
  printf "%-4s %10s %12s %10s %10s %10s\n" "$r" "$b" "$o" "$e" "$p" "$m"
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
