#!/bin/bash
# The L- and U-prism tables of docs/harmonic.md "Adaptive bake: accuracy near the cage" (issue 15,
# branch interface): max weight error at 2000 points >= 2% of the diagonal from the surface against
# the FEM reference, per layout variant and N, through tests/bench/adaptive_accuracy.py (cached in
# OUT: delete a file to redo it). A measurement (10-20 CPU minutes in all), not a test.
#   tests/bench/interface_variants.sh [OUT] [BUILD]
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-/tmp/cagebake_interface}"
build="${2:-build}"
acc() { /usr/bin/python3 tests/bench/adaptive_accuracy.py --out "$out" --build "$build" "$@"; }
base="--levels 4 --uniform-coverage 2"  # not routed to the uniform bake at any N
# L prism: today's layout, level growth alone, fixed bands 8 and 10 with growth, and the edge grading.
acc --cages l_prism --resolutions 64,96,128,192,256 \
  --variant "patch=$base --edge-grade 0 --level-growth 0" \
  --variant "g4=$base --edge-grade 0 --level-growth 4" \
  --variant "e25=$base --edge-grade 2.5 --level-growth 4"
acc --cages l_prism --resolutions 128,192,256 \
  --variant "b8g4=$base --edge-grade 0 --level-growth 4 --band 8" \
  --variant "b10g4=$base --edge-grade 0 --level-growth 4 --band 10" \
  --variant "g4d2=$base --edge-grade 0 --level-growth 4 --band-diagonal 0.02"
# U prism: where the slot falls between sample rows (--align-edges), and the edge grading.
acc --cages u_prism --resolutions 64,96,128,192 \
  --variant "patch=$base --edge-grade 0 --level-growth 0" \
  --variant "al75=$base --edge-grade 0 --level-growth 0 --align-edges 0.75" \
  --variant "e25=$base --edge-grade 2.5 --level-growth 4"
