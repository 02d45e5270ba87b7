#!/usr/bin/env bash
# Configures and builds cagebake. Usage: scripts/build.sh [BUILD_DIR] [extra cmake args...]
# CAGEBAKE_TARGETS="a b" limits the build to those targets.
set -euo pipefail
cd "$(dirname "$0")/.."
# ccache hits across checkouts in different folders (CI clones anew each time).
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
build="${1:-build}"
shift || true
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j"$(nproc)" ${CAGEBAKE_TARGETS:+--target $CAGEBAKE_TARGETS}
