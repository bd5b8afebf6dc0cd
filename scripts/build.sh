#!/usr/bin/env bash
# Configure (once) and build the tree in build/ (or $LIBGEOM_BUILD_DIR):
# library, CLI, Python extension and C++ tests. Extra arguments go to the
# configure step, e.g. scripts/build.sh -DLIBGEOM_SANITIZE=ON.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${LIBGEOM_BUILD_DIR:-$root/build/tree}"
py="$root/.venv/bin/python"
jobs="${LIBGEOM_JOBS:-$(nproc)}"
# ccache hits across clones in other folders (CI clones afresh each run).
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
if [ ! -f "$build/build.ninja" ] || [ $# -gt 0 ]; then
  cmake -S "$root" -B "$build" -G Ninja \
    -DCMAKE_BUILD_TYPE="${LIBGEOM_BUILD_TYPE:-RelWithDebInfo}" \
    -DLIBGEOM_BUILD_PYTHON=ON \
    -DPython_EXECUTABLE="$py" \
    -Dpybind11_DIR="$("$py" -m pybind11 --cmakedir)" \
    "$@" >/dev/null
fi
cmake --build "$build" -j "$jobs"
