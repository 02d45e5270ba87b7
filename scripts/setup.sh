#!/usr/bin/env bash
# Installs every Debian 12 package cagebake's build and tests need. Idempotent: installs
# only what is missing, and runs apt-get update only when something is.
set -euo pipefail

packages=(
  build-essential cmake ccache pkg-config
  libopenvdb-dev libopenvdb-tools libboost-iostreams-dev
  libtbb-dev libeigen3-dev libopenmesh-dev
  libgtest-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev
  libfast-float-dev  # number parsing in the mesh readers (number_text.cpp)
  locales            # de_DE.UTF-8 for the locale-independence tests (generated below)
  zlib1g-dev libfmt-dev  # the weights file's CRC-32 (zlib's crc32); messages (fmt::format)
  python3 python3-numpy python3-dev pybind11-dev
  libpng-dev  # verify --report's pictures
  chromium    # the report's test renders it headless (CliVerifyReport.PageRendersInHeadlessChromium)
  libtinygltf-dev  # cagebake export's glTF writer (export/), and the tests that read it back
  blender          # the Blender add-on's headless tests (blender/, tests/blender/; Blender 3.4, Python 3.11)
  python3-distributed  # the farm driver, python3 -m cagebake.farm, and its cluster test (docs/farm.md)
  libembree-dev    # positive mean value coordinates' occlusion rays (bake/src/cage_occlusion.cpp)
  python3-matplotlib  # docs/images/handles_*.png (scripts/render_handles_figure.py; not needed by the tests)
)

# The Khronos glTF validator (npm package gltf-validator, pinned) for the export tests
# (tests/export/validate_gltf.py), in tools/node/ of the checkout (git-ignored). Needs node and
# npm: a machine without them (or without the npm registry) skips those tests, visibly.
install_gltf_validator() {
  local root dir version="2.0.0-dev.3.10"
  root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
  dir="$root/tools/node"
  if [ -f "$dir/node_modules/gltf-validator/package.json" ] &&
     grep -q "\"version\": \"$version\"" "$dir/node_modules/gltf-validator/package.json"; then return 0; fi
  if ! command -v npm >/dev/null || ! command -v node >/dev/null; then
    echo "setup: warning: node/npm not found: the glTF validator tests will be skipped" >&2
    return 0
  fi
  echo "setup: installing gltf-validator@$version into $dir"
  mkdir -p "$dir"
  npm install --prefix "$dir" --no-audit --no-fund --silent "gltf-validator@$version" ||
    echo "setup: warning: npm could not install gltf-validator: the glTF validator tests will be skipped" >&2
}

# three.js (npm package three, pinned) for the headless-Chromium render test of exported skins
# (tests/blender/render_threejs.py), in the same tools/node/. Skipped, visibly, without it.
install_threejs() {
  local dir version="0.187.0"
  dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tools/node"
  if [ -f "$dir/node_modules/three/package.json" ] &&
     grep -q "\"version\": \"$version\"" "$dir/node_modules/three/package.json"; then return 0; fi
  command -v npm >/dev/null || return 0
  echo "setup: installing three@$version into $dir"
  mkdir -p "$dir"
  npm install --prefix "$dir" --no-audit --no-fund --silent "three@$version" ||
    echo "setup: warning: npm could not install three: the three.js render test will be skipped" >&2
}

# The German locale the locale-independence tests set (tests/unit/locale_test.cpp,
# tests/python/test_locale.py); generated once, when `locale -a` lacks it.
ensure_german_locale() {
  if locale -a 2>/dev/null | grep -qi '^de_DE\.utf-\?8$'; then return 0; fi
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  echo "setup: generating the de_DE.UTF-8 locale"
  $sudo localedef -i de_DE -f UTF-8 de_DE.UTF-8 || echo "setup: warning: could not generate de_DE.UTF-8" >&2
}

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  ensure_german_locale
  install_gltf_validator
  install_threejs
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: run as root or install sudo" >&2; exit 1; }
  sudo="sudo"
fi
echo "setup: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
ensure_german_locale
install_gltf_validator
install_threejs
