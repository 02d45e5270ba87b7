#!/usr/bin/env bash
# Unknowns per level and build seconds of the adaptive layout (docs/harmonic.md "Adaptive
# levels"): WireSphere and the Ogre at 64, 128, 256 with 6 levels and band 4, the Ogre also
# graded toward its re-entrant edges (c = 2, mu = 1/2). Usage: tests/bench/adaptive_counts.sh [BUILD]
set -euo pipefail
cd "$(dirname "$0")/../.."
bin="${1:-build}/bin/cagebake_bench_adaptive"
data=../shared/data/qmvc
"$bin" --levels 6 --band 4 "$data/WireSphere_Cage.obj" 64 128 256
"$bin" --levels 6 --band 4 "$data/Ogre_Cage.obj" 64 128 256
"$bin" --levels 6 --band 4 --grade 2 "$data/Ogre_Cage.obj" 64 128 256
