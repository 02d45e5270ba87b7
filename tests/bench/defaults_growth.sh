#!/bin/bash
# Unknowns of the default layout (--edge-grade 2.5 --level-growth 4, band 4, grade 4) on WireSphere
# and ManHead at 256 and 512 with 4 and 5 levels (docs/harmonic.md "Adaptive bake: the default"):
# the issue's growth bar (256 -> 512 <= 4.5x) and whether a fifth level changes anything. Layout
# and composite system only (--no-mg). The 512 rows peak at ~3.5 GB (ManHead) and ~5 GB
# (WireSphere): WireSphere 512 runs only with WIRESPHERE_512=1.
#   tests/bench/defaults_growth.sh [BENCH] [DATA]
set -euo pipefail
cd "$(dirname "$0")/../.."
bench="${1:-build/bin/cagebake_bench_adaptive}"
data="${2:-../shared/data/qmvc}"
layout="--band 4 --level-growth 4 --edge-grade 2.5 --grade 4 --no-mg"
for L in 4 5; do
  for c in WireSphere ManHead; do
    /usr/bin/time -f "# $c levels $L: %e s wall, %U+%S s CPU, %M KiB peak" "$bench" --levels $L $layout "$data/${c}_Cage.obj" 256
  done
done
/usr/bin/time -f "# ManHead levels 4: %e s wall, %U+%S s CPU, %M KiB peak" "$bench" --levels 4 $layout "$data/ManHead_Cage.obj" 256 512
if [ "${WIRESPHERE_512:-0}" = 1 ]; then
  /usr/bin/time -f "# WireSphere levels 4: %e s wall, %U+%S s CPU, %M KiB peak" "$bench" --levels 4 $layout "$data/WireSphere_Cage.obj" 256 512
fi
