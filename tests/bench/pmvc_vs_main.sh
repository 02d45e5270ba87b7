#!/usr/bin/env bash
# CPU seconds (user+sys) and wall of `bind --method pmvc` on the Ogre, this build beside another
# (e.g. main's), alternating, so that both see the same load on a shared machine.
#   tests/bench/pmvc_vs_main.sh THIS_CAGEBAKE OTHER_CAGEBAKE [RUNS] [THREADS]
set -euo pipefail
cd "$(dirname "$0")/../.."
a="$1" b="$2" runs="${3:-3}" threads="${4:-2}" D=../shared/data/qmvc out=$(mktemp -d /tmp/cagebake-pmvc.XXXXXX)
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
for r in $(seq "$runs"); do
  for bin in "$a" "$b"; do
    /usr/bin/time -f "$bin run $r: %e s wall, %U user + %S sys" "$bin" bind "$D/Ogre_Cage.obj" "$D/Ogre.obj" \
      -o "$out/w.cbw" --method pmvc --threads "$threads" --quiet
  done
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
rm -rf "$out"
