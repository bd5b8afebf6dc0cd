#!/usr/bin/env bash
# Build the libFuzzer targets with clang (build/fuzz) and run each for a
# bounded time (default 60 s; first argument overrides), seeded with the
# sample scenes. Exits non-zero when a crash is found.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
seconds="${1:-60}"
build="${LIBGEOM_FUZZ_BUILD_DIR:-$root/build/fuzz}"
if [ ! -f "$build/build.ninja" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER=clang++ -DLIBGEOM_FUZZ=ON -DLIBGEOM_SANITIZE=ON \
    -DLIBGEOM_BUILD_TESTS=OFF -DLIBGEOM_BUILD_CLI=OFF -DLIBGEOM_BUILD_PYTHON=OFF \
    -DLIBGEOM_MODULES="core;mesh;curve;surface;subdiv;implicit;tessellate;procedural;scene" >/dev/null
fi
cmake --build "$build" -j "${LIBGEOM_JOBS:-2}" --target fuzz_scene fuzz_expression
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p "$build/fuzz/corpus/scene" "$build/fuzz/corpus/expression" "$build/fuzz/artifacts"
cp "$root"/samples/scenes/*.json "$build/fuzz/corpus/scene/" 2>/dev/null || true
"$build/bin/fuzz_scene" -seed=1 -max_total_time="$seconds" -rss_limit_mb=4096 -max_len=65536 \
  -artifact_prefix="$build/fuzz/artifacts/" "$build/fuzz/corpus/scene"
"$build/bin/fuzz_expression" -seed=1 -max_total_time="$seconds" -rss_limit_mb=4096 -max_len=4096 \
  -artifact_prefix="$build/fuzz/artifacts/" "$build/fuzz/corpus/expression"
