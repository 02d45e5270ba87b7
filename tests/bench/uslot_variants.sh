#!/bin/bash
# The U-prism slot measurements of docs/harmonic.md "U prism: the slot" (issue 15, branch uslot):
# max weight error at 2000 points >= 2% of the diagonal from the surface against the FEM
# reference, for --align-edges combined with the edge grading, the 2x patch on/off and its
# radius, on both prisms, through tests/bench/adaptive_accuracy.py (cached in OUT: delete a file
# to redo it; copy an earlier OUT's *_points2000.xyz and *_fem_* files in to skip the FEM, which
# takes ~15 CPU minutes on the U prism). A measurement (10-30 CPU minutes), not a test.
#   tests/bench/uslot_variants.sh [OUT] [BUILD] [STEP]
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-/tmp/cagebake_uslot}"
build="${2:-build}"
step="${3:-all}"
acc() { /usr/bin/python3 tests/bench/adaptive_accuracy.py --out "$out" --build "$build" "$@"; }
base="--levels 4 --uniform-coverage 2"  # never routed to the uniform bake
grade="--edge-grade 2.5 --level-growth 4"
if [[ $step == all || $step == combo ]]; then
  acc --cages u_prism,l_prism --resolutions 64,96,128,192 \
    --variant "al75e25=$base $grade --align-edges 0.75"
fi
if [[ $step == all || $step == patch ]]; then
  acc --cages u_prism --resolutions 64,96,128,192 \
    --variant "al75e25np=$base $grade --align-edges 0.75 --no-reentrant-patch" \
    --variant "al75e25r12=$base $grade --align-edges 0.75 --edge-radius 12"
  acc --cages u_prism --resolutions 64,96,128 \
    --variant "al75e25r24=$base $grade --align-edges 0.75 --edge-radius 24"
fi
if [[ $step == all || $step == uniform ]]; then
  acc --cages u_prism --resolutions 64,96,128,192 --variant "uniform=--levels 1"
fi
# Where the slot falls: --align-edges fractions, with the 2x patch (its grid puts the edge at 2F mod 1)
# and without it.
if [[ $step == all || $step == fractions ]]; then
  for f in 0.125 0.25 0.375 0.5 0.625 0.875; do
    acc --cages u_prism --resolutions 96,128 --variant "al${f#0.}=$base --align-edges $f"
  done
  for f in 0.25 0.5; do
    acc --cages u_prism --resolutions 96,128 --variant "al${f#0.}np=$base --align-edges $f --no-reentrant-patch"
  done
fi
# A smaller 2x patch: is the error made within a few voxels of the slot's corners?
if [[ $step == all || $step == radius ]]; then
  acc --cages u_prism --resolutions 96,128 --variant "al75r3=$base --align-edges 0.75 --edge-radius 3"
fi
# 256 where it fits in 5 GB: the L prism with the combination (3.6 GB).
if [[ $step == all || $step == l256 ]]; then
  acc --cages l_prism --resolutions 256 --variant "al75e25=$base $grade --align-edges 0.75"
fi
# The U prism at 256, aligned, without the edge grading (with it: over 5 GB). Peaks at 4.7 GiB; on
# a shared machine run the bake under tests/bench/rss_capped.sh 4800 first (as measured), then
# this step binds and scores it.
if [[ $step == all || $step == u256 ]]; then
  acc --cages u_prism --resolutions 256 --variant "al75=$base --align-edges 0.75"
fi
# The L prism with the 2x patch off and at radius 12 (the combination).
if [[ $step == all || $step == lpatch ]]; then
  acc --cages l_prism --resolutions 128 \
    --variant "al75e25np=$base $grade --align-edges 0.75 --no-reentrant-patch" \
    --variant "al75e25r12=$base $grade --align-edges 0.75 --edge-radius 12"
  acc --cages l_prism --resolutions 64,96,192,256 \
    --variant "al75e25np=$base $grade --align-edges 0.75 --no-reentrant-patch"
fi
