#!/usr/bin/env bash
# Version-1 bakes unchanged by the version-2 reader (docs/runtime.md "Adaptive bakes"): bakes a
# cage with this build and with a reference build, and compares the bake files and the bound
# weights (with and without --max-influences 16) byte for byte. The reference must be a build of
# this branch's merge base (e.g. `git worktree add --detach DIR $(git merge-base HEAD main)` and
# scripts/build.sh there): a main that has moved on may bind differently for its own reasons.
# Usage: tests/bench/v1_bind_identical.sh [REFERENCE_CAGEBAKE] [CAGE_NAME] [RESOLUTION]
set -euo pipefail
cd "$(dirname "$0")/../.."
ref="${1:-/work/main/build/bin/cagebake}"
name="${2:-Ogre}"
res="${3:-128}"
data=../shared/data/qmvc
out=build/v1check
mkdir -p "$out"
ours=build/bin/cagebake
"$ours" bake "$data/${name}_Cage.obj" -o "$out/ours.vdb" --resolution "$res" --quiet
"$ref" bake "$data/${name}_Cage.obj" -o "$out/ref.vdb" --resolution "$res" --quiet
cmp "$out/ours.vdb" "$out/ref.vdb" && echo "bake: identical"
for opts in "" "--max-influences 16"; do
  # shellcheck disable=SC2086
  "$ours" bind "$out/ours.vdb" "$data/$name.obj" -o "$out/ours.cbw" --quiet $opts
  # shellcheck disable=SC2086
  "$ref" bind "$out/ours.vdb" "$data/$name.obj" -o "$out/ref.cbw" --quiet $opts
  cmp "$out/ours.cbw" "$out/ref.cbw" && echo "bind ${opts:-(all influences)}: identical"
done
