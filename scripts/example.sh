#!/usr/bin/env bash
# The main job on the bundled example: set up, build, bake the bar's cage (harmonic coordinates,
# resolution 128), bind the bar model from the bake, deform it by the posed cage, verify.
# Output: out/bar.vdb, out/bar_harmonic.cbw, out/bar_deformed.obj.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh build
mkdir -p out
./build/bin/cagebake bake examples/bar/bar_cage.obj -o out/bar.vdb
./build/bin/cagebake verify out/bar.vdb --model examples/bar/bar.obj
./build/bin/cagebake bind out/bar.vdb examples/bar/bar.obj -o out/bar_harmonic.cbw
./build/bin/cagebake deform out/bar_harmonic.cbw examples/bar/bar_cage_posed.obj -o out/bar_deformed.obj
./build/bin/cagebake verify out/bar_harmonic.cbw
echo "example: wrote out/bar.vdb, out/bar_harmonic.cbw and out/bar_deformed.obj"
