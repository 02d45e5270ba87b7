#!/usr/bin/env bash
# Bitwise regression of harmonic bakes between two cagebake binaries (pure refactors must keep
# every .vdb file cmp-identical). Usage:
#   scripts/bitwise_regression.sh BASE_CAGEBAKE NEW_CAGEBAKE OUT_DIR [THREADS...]
# Bakes, with both binaries at each thread count (default: 1 2), the four qmvc cages at 64 (and
# the Ogre at 128) and the nightly suite's synthetic cages (tests/nightly/synthetic_cages.py) at
# 64, the re-entrant and thin ones (L prism, U prism, comb) also at 128, and a box and a plate
# thinner than half a voxel at 64, then cmp's every pair
# and every thread count against the first. Prints one line per file; exits 1 if any differs.
# CAGEBAKE_BITWISE_LEVELS=L adds the four qmvc cages at 64 baked adaptively (--levels L), for
# refactors of the composite solver.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 BASE_CAGEBAKE NEW_CAGEBAKE OUT_DIR [THREADS...]" >&2
  exit 2
fi
base="$1" new="$2" out="$3"
shift 3
threads=("$@")
[ ${#threads[@]} -gt 0 ] || threads=(1 2)
here="$(cd "$(dirname "$0")/.." && pwd)"
data="$here/../shared/data/qmvc"
mkdir -p "$out/synthetic"
python3 -c "import sys; sys.path.insert(0, '$here/tests/nightly'); import synthetic_cages; synthetic_cages.write_all('$out/synthetic')"
# Features thinner than half a voxel at 64 (harmonic_bake_test's box 150:1:1 and plate
# 1:1:0.006): the band's thin-ghost, plane and mean passes run only there.
python3 - "$out/synthetic" <<'PY'
import sys
def box(path, sx, sy, sz):
    v = [(x * sx, y * sy, z * sz) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]  # outward
    with open(path, "w") as f:
        f.writelines("v %.17g %.17g %.17g\n" % p for p in v)
        f.writelines("f %d %d %d\nf %d %d %d\n" % (a + 1, b + 1, c + 1, a + 1, c + 1, d + 1) for a, b, c, d in quads)
box(sys.argv[1] + "/thin_box_cage.obj", 150, 1, 1)
box(sys.argv[1] + "/thin_plate_cage.obj", 1, 1, 0.006)
PY

# name cage resolution
cases=()
for c in Ogre ManHead SpikyBox WireSphere; do cases+=("${c}_64 $data/${c}_Cage.obj 64"); done
cases+=("Ogre_128 $data/Ogre_Cage.obj 128")
for c in tetrahedron octahedron l_prism u_prism thin_comb icosphere thin_box thin_plate; do cases+=("${c}_64 $out/synthetic/${c}_cage.obj 64"); done
for c in l_prism u_prism thin_comb; do cases+=("${c}_128 $out/synthetic/${c}_cage.obj 128"); done
if [ -n "${CAGEBAKE_BITWISE_LEVELS:-}" ]; then
  for c in Ogre ManHead SpikyBox WireSphere; do
    cases+=("${c}_64_levels$CAGEBAKE_BITWISE_LEVELS $data/${c}_Cage.obj 64 --levels $CAGEBAKE_BITWISE_LEVELS")
  done
fi

fail=0
for entry in "${cases[@]}"; do
  read -r name cage res extra <<<"$entry"
  first=""
  for t in "${threads[@]}"; do
    for side in base new; do
      bin="$base"
      [ "$side" = new ] && bin="$new"
      f="$out/${name}_t${t}_${side}.vdb"
      start=$(date +%s.%N)
      if ! "$bin" bake "$cage" -o "$f" --resolution "$res" --threads "$t" --quiet ${extra:-} >"$out/${name}_t${t}_${side}.log" 2>&1; then
        echo "FAIL bake $side $name threads $t (see $out/${name}_t${t}_${side}.log)"
        fail=1
        continue
      fi
      secs=$(echo "$(date +%s.%N) - $start" | bc)
      printf '%-18s threads %s %-4s %6.2f s  %s\n' "$name" "$t" "$side" "$secs" "$(sha256sum "$f" | cut -c1-16)"
    done
    b="$out/${name}_t${t}_base.vdb" n="$out/${name}_t${t}_new.vdb"
    if [ -f "$b" ] && [ -f "$n" ]; then
      if cmp -s "$b" "$n"; then echo "SAME $name threads $t (base vs new)"; else echo "DIFF $name threads $t (base vs new)"; fail=1; fi
      if [ -z "$first" ]; then
        first="$n"
      elif ! cmp -s "$first" "$n"; then
        echo "DIFF $name threads $t against threads ${threads[0]}"
        fail=1
      fi
    fi
  done
done
[ "$fail" = 0 ] && echo "all identical" || echo "DIFFERENCES FOUND"
exit "$fail"
