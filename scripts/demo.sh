#!/usr/bin/env bash
# The main job on the bundled samples: installs what is needed, builds, then
# meshes every scene in samples/scenes/ to out/<name>.stl with a summary.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
bash "$root/scripts/build.sh" >/dev/null
build="${LIBGEOM_BUILD_DIR:-$root/build/tree}"
geom="$build/bin/geom"
"$geom" --version | head -1
if "$geom" mesh --help >/dev/null 2>&1; then
  mkdir -p "$root/out"
  for scene in "$root"/samples/scenes/*.json; do
    name="$(basename "$scene" .json)"
    "$geom" mesh "$scene" -o "$root/out/$name.stl" --check
  done
else
  echo "geom mesh is not built yet; available: $("$geom" --help | sed -n '/Subcommands/,$p' | tail -n +2 | awk '{print $1}' | tr '\n' ' ')"
fi
