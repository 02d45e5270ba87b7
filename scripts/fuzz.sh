#!/usr/bin/env bash
# Builds the libFuzzer harnesses with clang (ASan + UBSan) and runs each for SECONDS (default
# 600). Usage: scripts/fuzz.sh [SECONDS] [harness...]; docs/robustness.md. Crashes are written
# to build-fuzz/crashes/<harness>/ and make the script exit non-zero.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
shift || true
harnesses=("$@")
[ ${#harnesses[@]} -eq 0 ] && harnesses=(fuzz_mesh_reader fuzz_weights_reader fuzz_bake_metadata)
command -v clang++ >/dev/null || { echo "fuzz.sh: needs clang++ (apt-get install clang)" >&2; exit 1; }
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAGEBAKE_FUZZ=ON \
  -DCAGEBAKE_BUILD_TESTS=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target "${harnesses[@]}"
status=0
for h in "${harnesses[@]}"; do
  corpus="build-fuzz/corpus/$h" crashes="build-fuzz/crashes/$h"
  mkdir -p "$corpus" "$crashes"
  # Seeds: the bad-input corpus and the bundled example (valid files of every kind).
  cp -n tests/data/bad/* examples/bar/* "$corpus"/ 2>/dev/null || true
  echo "== $h for ${seconds}s"
  if ! TMPDIR="$(mktemp -d)" "build-fuzz/bin/$h" "$corpus" -max_total_time="$seconds" -max_len=65536 \
       -artifact_prefix="$crashes/" -print_final_stats=1 2>&1 | tail -n 12; then
    status=1
  fi
  if ls "$crashes"/crash-* "$crashes"/leak-* "$crashes"/timeout-* >/dev/null 2>&1; then
    echo "fuzz.sh: $h found problems: $(ls "$crashes")" >&2
    status=1
  fi
done
exit $status
