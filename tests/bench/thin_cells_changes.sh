#!/bin/bash
# Which adaptive layouts --thin-cells K changes (docs/harmonic.md "U prism: the slot"): L and U
# prisms, Ogre and ManHead at N with --levels 3 and 4 (--uniform-coverage 2), baked without and
# with the rule; compares the layout's leaves per level and composite unknowns from --json (the
# files themselves always differ: their solver JSON records thin_cells).
#   tests/bench/thin_cells_changes.sh [K] [N] [CAGEBAKE] [OUT]
set -euo pipefail
cd "$(dirname "$0")/../.."
k="${1:-3}"; n="${2:-48}"; exe="${3:-build/bin/cagebake}"; out="${4:-/tmp/cagebake_thin_cells}"
mkdir -p "$out"
/usr/bin/python3 tests/bench/write_prism_cages.py "$out"
layout() { /usr/bin/python3 -c 'import json,sys; a=json.load(open(sys.argv[1]))["solver"]["adaptive"]; print(a["leaves_per_level"], a["composite_unknowns"])' "$1"; }
changed=0
for c in "$out/l_prism.obj" "$out/u_prism.obj" ../shared/data/qmvc/Ogre_Cage.obj ../shared/data/qmvc/ManHead_Cage.obj; do
  b=$(basename "$c" .obj)
  for lv in 3 4; do
    "$exe" bake "$c" -o "$out/o.vdb" --resolution "$n" --levels $lv --uniform-coverage 2 --quiet --json > "$out/o.json"
    "$exe" bake "$c" -o "$out/t.vdb" --resolution "$n" --levels $lv --uniform-coverage 2 --quiet --json --thin-cells "$k" > "$out/t.json"
    o=$(layout "$out/o.json"); t=$(layout "$out/t.json")
    if [ "$o" = "$t" ]; then echo "$b levels $lv same layout: $o"; else echo "$b levels $lv CHANGED: $o -> $t"; changed=$((changed + 1)); fi
  done
done
rm -f "$out/o.vdb" "$out/t.vdb"
echo "$changed layouts changed by --thin-cells $k at $n"
