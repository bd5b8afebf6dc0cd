#!/usr/bin/env bash
# The whole test suite: installs what is needed, builds, then runs the C++
# tests (ctest) and the Python tests (pytest) against the same build.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh"
build="${LIBGEOM_BUILD_DIR:-$root/build/tree}"
status=0
(cd "$build" && ctest --output-on-failure -j "$(nproc)") || status=1
PATH="$build/bin:$PATH" PYTHONPATH="$build/python" LIBGEOM_BUILD_DIR="$build" \
  "$root/.venv/bin/python" -m pytest -q "$root/tests/python" || status=1
exit $status
