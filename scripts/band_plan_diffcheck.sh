#!/usr/bin/env bash
# Differential check of the band planner: BandPlanner (this checkout's build) against the
# single-function planValuedSamples of an older commit (default b028669, before the split), on
# the same systems, every array and counter compared exactly. Usage, after building `build`:
#   scripts/band_plan_diffcheck.sh [COMMIT] -- CAGE RES [CAGE RES...]
# Prints SAME/DIFF per cage and variant (as the bake calls it; width 1 with every 97th sample
# also valued, which leaves unresolved samples: the compaction path; width 3 without walls).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
commit=b028669
if [ "${1:-}" != "--" ] && [ $# -gt 0 ]; then commit="$1"; shift; fi
[ "${1:-}" = "--" ] && shift
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
git -C "$here" show "$commit:bake/src/exterior_band.cpp" | python3 -c "
import sys
s = sys.stdin.read()
i = s.index('std::size_t ValuedSamples::bytes()'); j = s.index('ValuedSamples planValuedSamples('); k = s.index('void ValuedSamples::evaluate(')
s = s[:i] + s[j:k] + '}  // namespace cagebake::harmonic\n'
s = s.replace('ValuedSamples planValuedSamples(', 'ValuedSamples planValuedSamplesOld(')
a = s.index('// out[c - firstColumn]'); b = s.index('// Calls f(dx, dy, dz)')
sys.stdout.write(s[:a] + s[b:])" > "$tmp/old_band.cpp"
b="$here/build"
g++ -O2 -std=c++17 -I"$here/bake/include" -I"$here/grids/include" "$here/scripts/band_plan_diffcheck.cpp" "$tmp/old_band.cpp" -o "$tmp/diffcheck" \
  -L"$b/bake" -L"$b/grids" -lcagebake_bake -lcagebake_mesh_io -lcagebake_grids -ltbb -Wl,-rpath,"$b/bake:$b/grids"
"$tmp/diffcheck" "$@"
