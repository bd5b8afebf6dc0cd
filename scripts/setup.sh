#!/usr/bin/env bash
# Installs everything libgeom needs to build, test and benchmark: Debian
# packages (as root) and a Python virtual environment in .venv/.
# Idempotent: a second run checks and returns in a second or two.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

APT_PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git
  python3 python3-dev python3-venv
  libglm-dev libopenmesh-dev libosd-dev
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  catch2 libtbb-dev nlohmann-json3-dev libcli11-dev libfmt-dev
  libstb-dev libpng-dev lib3mf-dev libtinygltf-dev
  libbenchmark-dev libabsl-dev libpcg-cpp-dev
  clang libclang-rt-14-dev
)
PY_PACKAGES=(numpy pytest "pybind11>=3" scikit-build-core trimesh scipy pillow jsonschema)
# The libraries the benchmarks compare against (scripts/setup.sh --bench).
BENCH_PACKAGES=(geomdl PyMCubes scikit-image numpy-stl manifold3d noise vnoise opensimplex)
if [ "${1:-}" = "--bench" ]; then PY_PACKAGES+=("${BENCH_PACKAGES[@]}"); fi

missing=()
for p in "${APT_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing Debian packages: ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

venv="$root/.venv"
stamp="$venv/.libgeom-setup-$(printf '%s\n' "${PY_PACKAGES[@]}" | md5sum | cut -c1-12)"
if [ ! -f "$stamp" ]; then
  echo "setup: preparing Python environment in $venv" >&2
  [ -x "$venv/bin/python" ] || python3 -m venv "$venv"
  "$venv/bin/python" -m pip install -q --upgrade pip
  "$venv/bin/python" -m pip install -q "${PY_PACKAGES[@]}"
  touch "$stamp"
fi
