#!/usr/bin/env bash
# Writes one file of every kind cagebake writes (bake, binary and CSV weights for the three
# methods, deformed meshes in every text format, JSON summaries) from the QMVC Ogre into OUT_DIR,
# so that two builds can be compared byte for byte: `cmp` every file of two runs (the number
# formatting must not change; docs/formats.md "Numbers as text").
#   scripts/write_sample_outputs.sh BUILD/bin/cagebake OUT_DIR
set -euo pipefail
bin="$1"; out="$2"
data="$(cd "$(dirname "$0")/.." && pwd)/../shared/data/qmvc"
mkdir -p "$out"
cage="$data/Ogre_Cage.obj" model="$data/Ogre.obj" posed="$data/Ogre_Cage_Deformed.obj"
"$bin" bake "$cage" -o "$out/ogre32.vdb" --resolution 32 --quiet --threads 2
"$bin" bind "$out/ogre32.vdb" "$model" -o "$out/harmonic.cbw" --quiet
"$bin" bind "$out/ogre32.vdb" "$model" -o "$out/harmonic.csv" --quiet
for m in mvc green; do
  "$bin" bind "$cage" "$model" -o "$out/$m.cbw" --method $m --quiet
  "$bin" bind "$cage" "$model" -o "$out/$m.csv" --method $m --quiet
done
for w in harmonic mvc green; do
  for ext in obj off xyz ply; do "$bin" deform "$out/$w.cbw" "$posed" -o "$out/deformed_$w.$ext" --quiet; done
done
"$bin" info "$out/ogre32.vdb" --json > "$out/info_bake.json"
"$bin" info "$out/green.cbw" --json > "$out/info_green.json"
"$bin" verify "$out/ogre32.vdb" --json > "$out/verify_bake.json" || true
"$bin" verify "$out/mvc.cbw" --json > "$out/verify_mvc.json" || true
ls "$out" | wc -l
