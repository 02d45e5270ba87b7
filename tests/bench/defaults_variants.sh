#!/bin/bash
# The measurement behind the adaptive bake's layout defaults (docs/harmonic.md "Adaptive bake:
# the default (issue 15, branch `defaults`)"): the L prism's max weight error at 2000 points >= 2%
# of the diagonal from the surface against the FEM reference, per --edge-grade / --level-growth
# around the interface branch's 2.5 / 4, through tests/bench/adaptive_accuracy.py (cached in OUT:
# delete a file to redo it; the e25 rows are tests/bench/interface_variants.sh's). Every variant
# names its options, so the defaults do not move it. A measurement (5-10 CPU minutes), not a test.
#   tests/bench/defaults_variants.sh [OUT] [BUILD] [RESOLUTIONS]
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-/tmp/cagebake_defaults}"
build="${2:-build}"
res="${3:-96,128,192}"
acc() { /usr/bin/python3 tests/bench/adaptive_accuracy.py --out "$out" --build "$build" "$@"; }
base="--levels 4 --uniform-coverage 2"  # not routed to the uniform bake at any N
acc --cages l_prism --resolutions "$res" \
  --variant "e25=$base --edge-grade 2.5 --level-growth 4" \
  --variant "e2=$base --edge-grade 2 --level-growth 4" \
  --variant "e3=$base --edge-grade 3 --level-growth 4" \
  --variant "e25g3=$base --edge-grade 2.5 --level-growth 3"
# Around the best of those (C = 2): a smaller C, and C = 2 without the level growth.
acc --cages l_prism --resolutions "$res" \
  --variant "e15=$base --edge-grade 1.5 --level-growth 4" \
  --variant "e2g0=$base --edge-grade 2 --level-growth 0"
# The chosen setting over the bar's whole range.
acc --cages l_prism --resolutions 64,96,128,192,256 \
  --variant "e2=$base --edge-grade 2 --level-growth 4"
