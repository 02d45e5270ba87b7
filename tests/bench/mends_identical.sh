#!/usr/bin/env bash
# The review mends (branches mends, mends3) change no output: bakes (uniform, adaptive, partial +
# merge), plans, binds (on uniform and adaptive bakes), a glTF export and verify's JSON are compared byte for byte between this
# build and a reference build of the merge base (see v1_bind_identical.sh for making one).
# Usage: [REF_LIBS=DIR] tests/bench/mends_identical.sh REFERENCE_CAGEBAKE [EXTRA_BAKE.vdb...]
#   (REF_LIBS: the libraries of a copied reference build, its LD_LIBRARY_PATH)
# Each EXTRA_BAKE is verified by both (e.g. the Ogre at 128).
set -euo pipefail
cd "$(dirname "$0")/../.."
ref="$1"
shift
ours=build/bin/cagebake
data=../shared/data/qmvc
cages=tests/bench/surface_cages
out=build/mends_identical
rm -rf "$out" && mkdir -p "$out"
same() { cmp "$1" "$2" >/dev/null && echo "identical: $3" || { echo "DIFFERENT: $3"; fails=$((fails + 1)); }; }
fails=0
both() {  # both NAME ARGS...: runs each binary with ARGS, "@" in them replaced by its output prefix
  local name="$1"
  shift
  for who in ours ref; do
    local run=("$ours") && [ "$who" = ref ] && run=(env "LD_LIBRARY_PATH=${REF_LIBS:-${LD_LIBRARY_PATH:-}}" "$ref")
    local args=("${@//@/$out/$who.$name}")
    "${run[@]}" "${args[@]}" >"$out/$who.$name.stdout" 2>"$out/$who.$name.stderr" || echo "exit $?" >>"$out/$who.$name.stdout"
  done
  same "$out/ours.$name.stdout" "$out/ref.$name.stdout" "$name (stdout)"
}
both v1 bake "$data/Ogre_Cage.obj" -o @.vdb --resolution 40 --quiet
same "$out/ours.v1.vdb" "$out/ref.v1.vdb" "uniform bake (Ogre 40)"
both v2 bake "$cages/l_prism_b.obj" -o @.vdb --resolution 24 --levels 3 --quiet
same "$out/ours.v2.vdb" "$out/ref.v2.vdb" "adaptive bake (L prism 24, 3 levels)"
both plan plan "$data/Ogre_Cage.obj" --parts 3 -o "$out/merged.vdb" --resolution 40 --work "$out/parts" --json
for i in 0 1 2; do
  both "part$i" bake "$data/Ogre_Cage.obj" -o @.vdb --resolution 40 --vertices "$i/3" --quiet
  same "$out/ours.part$i.vdb" "$out/ref.part$i.vdb" "partial bake $i/3"
done
both merge merge "$out"/ours.part{0,1,2}.vdb -o @.vdb --quiet
same "$out/ours.merge.vdb" "$out/ref.merge.vdb" "merge of 3 parts"
# An adaptive bake with the 2x patch (the L prism at 24 is baked uniformly, at 48 it is not
# once --uniform-coverage allows it) (mends3).
both v2p bake "$cages/l_prism_b.obj" -o @.vdb --resolution 48 --levels 3 --uniform-coverage 2 --quiet
same "$out/ours.v2p.vdb" "$out/ref.v2p.vdb" "adaptive bake with the patch (L prism 48, 3 levels)"
# The ManHead at 48, uniform and adaptive (3 levels), bound and exported as glTF (mends3).
both mh bake "$data/ManHead_Cage.obj" -o @.vdb --resolution 48 --quiet
same "$out/ours.mh.vdb" "$out/ref.mh.vdb" "uniform bake (ManHead 48)"
both mh3 bake "$data/ManHead_Cage.obj" -o @.vdb --resolution 48 --levels 3 --quiet
same "$out/ours.mh3.vdb" "$out/ref.mh3.vdb" "adaptive bake (ManHead 48, 3 levels)"
for b in mh mh3; do
  both "bind$b" bind "$out/ours.$b.vdb" "$data/ManHead.obj" -o @.cbw --quiet
  same "$out/ours.bind$b.cbw" "$out/ref.bind$b.cbw" "bind ManHead on $b"
done
both gltf export "$out/ours.bindmh.cbw" "$data/ManHead.obj" -o @.glb --poses "$data/ManHead_Cage_Deformed.obj" --quiet
same "$out/ours.gltf.glb" "$out/ref.gltf.glb" "glTF export of the ManHead (one pose)"
python3 - "$cages/l_prism_b.obj" "$out/points.xyz" <<'PY'
import random, sys
v = [list(map(float, l.split()[1:4])) for l in open(sys.argv[1]) if l.startswith("v ")]
lo = [min(p[k] for p in v) for k in range(3)]
hi = [max(p[k] for p in v) for k in range(3)]
random.seed(5)
with open(sys.argv[2], "w") as f:
    for _ in range(4000):
        f.write(" ".join("%.17g" % (lo[k] + (hi[k] - lo[k]) * random.random()) for k in range(3)) + "\n")
PY
both bindv2 bind "$out/ours.v2.vdb" "$out/points.xyz" -o @.cbw --outside mvc --quiet
same "$out/ours.bindv2.cbw" "$out/ref.bindv2.cbw" "bind on the adaptive bake (4000 points)"
both verifyv1 verify "$out/ours.v1.vdb" --json
both verifyv2 verify "$out/ours.v2.vdb" --json --model "$out/points.xyz" --max-outside-fraction 1
# verify's report and --against (mends3: runVerifyBake's figures and JSON moved into functions)
both verifyagainst verify "$out/ours.mh.vdb" --against "$out/ref.mh.vdb" --json
both verifyreport verify "$out/ours.v2p.vdb" --model "$out/points.xyz" --max-outside-fraction 1 --report @.report --quiet
if diff -r "$out/ours.verifyreport.report" "$out/ref.verifyreport.report" >/dev/null; then echo "identical: verify --report (adaptive)"; else echo "DIFFERENT: verify --report (adaptive)"; fails=$((fails + 1)); fi
for b in "$@"; do
  both "verify_$(basename "$b" .vdb)" verify "$b" --json
done
echo "$fails differences"
[ "$fails" = 0 ]
