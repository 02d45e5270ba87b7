#!/usr/bin/env bash
# Sets up, builds and runs the tests (everything but the nightly label).
#   scripts/test.sh             Release build in build/, all tests
#   scripts/test.sh --sanitize  ASan + UBSan build in build-asan/, unit (incl. the adaptive and composite solver tests) and CLI tests
#                               (cagebake_prism_fem: the FEM reference adaptive_reentrant_patch compares with)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if [ "${1:-}" = "--sanitize" ]; then
  CAGEBAKE_TARGETS="cagebake cagebake_unit_tests cagebake_cli_tests cagebake_adaptive_tests cagebake_composite_tests cagebake_prism_fem" bash scripts/build.sh build-asan -DCAGEBAKE_SANITIZE=ON
  ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-asan -L "unit|cli" -LE nightly --output-on-failure -j2
else
  bash scripts/build.sh build
  ctest --test-dir build -LE nightly --output-on-failure -j2
fi
