#!/usr/bin/env bash
# Runs every benchmark: the Python comparisons bench/<module>/bench_*.py
# (against scipy, geomdl, trimesh, scikit-image, PyMCubes, ...) and the C++
# benchmarks. Each prints a table; copy the figures into docs/benchmarks.md.
# Usage: bench/run_all.sh [module ...]   (default: all modules)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh" --bench
LIBGEOM_BUILD_TYPE=Release LIBGEOM_BUILD_DIR="$root/build/bench" \
  bash "$root/scripts/build.sh" -DLIBGEOM_BUILD_BENCH=ON -DLIBGEOM_BUILD_TESTS=OFF >/dev/null
export PYTHONPATH="$root/build/bench/python" PATH="$root/build/bench/bin:$PATH"
export LIBGEOM_BENCH_BIN="$root/build/bench/bench"
modules=("$@")
[ ${#modules[@]} -gt 0 ] || modules=($(cd "$root/bench" && ls -d */ | tr -d /))
for m in "${modules[@]}"; do
  for script in "$root/bench/$m"/bench_*.py; do
    [ -f "$script" ] || continue
    echo "== $m: $(basename "$script")"
    "$root/.venv/bin/python" "$script"
  done
done
