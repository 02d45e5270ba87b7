#!/usr/bin/env bash
# The main job on the bundled example: set up, build, bind a bar model to its cage with mean
# value coordinates, deform it by the posed cage. Output: out/bar_deformed.obj.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh build
mkdir -p out
./build/bin/cagebake bind examples/bar/bar_cage.obj examples/bar/bar.obj -o out/bar_mvc.cbw --method mvc
./build/bin/cagebake deform out/bar_mvc.cbw examples/bar/bar_cage_posed.obj -o out/bar_deformed.obj
./build/bin/cagebake verify out/bar_mvc.cbw
echo "example: wrote out/bar_deformed.obj"
