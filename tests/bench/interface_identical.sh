#!/bin/bash
# Bakes without the interface options are byte-identical to another build's (docs/harmonic.md
# "Adaptive bake: accuracy near the cage"): L and U prisms, Ogre and ManHead at 48 with --levels
# 1, 3 and 4 (--uniform-coverage 2: never routed), cmp'd file by file. EXTRA (one word list) is
# added to this build's bakes only: which bakes an option changes (branch uslot: --thin-cells K).
#   tests/bench/interface_identical.sh OTHER_CAGEBAKE [THIS_CAGEBAKE] [OUT] [EXTRA]
set -euo pipefail
cd "$(dirname "$0")/../.."
other="$1"; this="${2:-build/bin/cagebake}"; out="${3:-/tmp/cagebake_interface_identical}"; extra="${4:-}"
mkdir -p "$out"
/usr/bin/python3 tests/bench/write_prism_cages.py "$out"
diffs=0
for c in "$out/l_prism.obj" "$out/u_prism.obj" ../shared/data/qmvc/Ogre_Cage.obj ../shared/data/qmvc/ManHead_Cage.obj; do
  b=$(basename "$c" .obj)
  for lv in 1 3 4; do
    "$other" bake "$c" -o "$out/o.vdb" --resolution 48 --levels $lv --uniform-coverage 2 --quiet
    "$this" bake "$c" -o "$out/t.vdb" --resolution 48 --levels $lv --uniform-coverage 2 --quiet $extra
    if cmp -s "$out/o.vdb" "$out/t.vdb"; then echo "$b levels $lv SAME"; else echo "$b levels $lv DIFF"; diffs=$((diffs + 1)); fi
  done
done
rm -f "$out/o.vdb" "$out/t.vdb"
echo "$diffs differences"
[ "$diffs" = 0 ]
