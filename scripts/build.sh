#!/usr/bin/env bash
# Configures and builds cagebake. Usage: scripts/build.sh [BUILD_DIR] [extra cmake args...]
# CAGEBAKE_TARGETS="a b" limits the build to those targets.
set -euo pipefail
cd "$(dirname "$0")/.."
# ccache hits across checkouts in different folders (CI clones anew each time).
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
build="${1:-build}"
shift || true
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j"$(nproc)" ${CAGEBAKE_TARGETS:+--target $CAGEBAKE_TARGETS}

# The Python module (docs/python.md): a cagebake.pth in the user site-packages of
# /usr/bin/python3 lets `python3 -c "import cagebake"` (and `import cagebake_weights`) find the
# built module and python/. Written for the default build directory, which the README's
# commands build, or whenever CAGEBAKE_WRITE_PTH=1 (=0: never); never for a sanitizer build.
write_pth="${CAGEBAKE_WRITE_PTH:-$([ "$build" = build ] && echo 1 || echo 0)}"
module_dir="$(cd "$build" && pwd)/python"
if [ "$write_pth" = 1 ] && [ -x /usr/bin/python3 ] && ls "$module_dir"/cagebake*.so >/dev/null 2>&1 &&
   ! grep -q "CAGEBAKE_SANITIZE:BOOL=ON" "$build/CMakeCache.txt"; then
  site="$(/usr/bin/python3 -m site --user-site)"
  if mkdir -p "$site" && printf '%s\n%s\n' "$module_dir" "$PWD/python" > "$site/cagebake.pth"; then
    echo "build: $site/cagebake.pth -> $module_dir"
  else
    echo "build: warning: could not write $site/cagebake.pth; use PYTHONPATH=$module_dir" >&2
  fi
fi
