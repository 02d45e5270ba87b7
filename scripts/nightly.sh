#!/usr/bin/env bash
# Nightly bake tests (docs/nightly.md): bakes, verifies, binds and deforms every entry of a
# manifest (default: the qmvc cages, the bar example and the synthetic cages) at resolution 128
# and compares the figures with tests/nightly/reference.json.
# Usage: scripts/nightly.sh [MANIFEST] [extra run_nightly.py options, e.g. --out DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
manifest="${1:-tests/nightly/manifest.txt}"
shift || true
[ -x build/bin/cagebake ] || bash scripts/build.sh build
extra=()
[ "$manifest" = "tests/nightly/manifest.txt" ] && extra+=(--synthetic)
exec /usr/bin/python3 tests/nightly/run_nightly.py --cagebake build/bin/cagebake --manifest "$manifest" \
  --out out/nightly "${extra[@]}" "$@"
