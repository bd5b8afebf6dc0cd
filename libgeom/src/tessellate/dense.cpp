// marching_cubes() on a dense grid: the same cell algorithm as tessellate(),
// run over blocks of the grid padded by one layer of virtual outside samples.
#include <algorithm>
#include <cmath>
#include <string>

#include <tbb/parallel_for.h>

#include <geom/core/error.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "brick_impl.hpp"

namespace geom {

Mesh marching_cubes(std::span<const double> values, int nx, int ny, int nz, const vec3& spacing,
                    const vec3& origin, double level) {
  if (nx < 2 || ny < 2 || nz < 2)
    throw Error(ErrorCode::InvalidArgument,
                "marching_cubes: every dimension must be at least 2, got (" + std::to_string(nx) +
                    ", " + std::to_string(ny) + ", " + std::to_string(nz) + ")");
  const std::size_t n = static_cast<std::size_t>(nx) * ny * nz;
  if (values.size() != n)
    throw Error(ErrorCode::InvalidArgument,
                "marching_cubes: values has " + std::to_string(values.size()) +
                    " entries, expected nx*ny*nz = " + std::to_string(n));
  for (int k = 0; k < 3; ++k)
    if (!(spacing[k] > 0.0) || !std::isfinite(spacing[k]))
      throw Error(ErrorCode::InvalidArgument, "marching_cubes: spacing must be positive");
  for (int k = 0; k < 3; ++k)
    if (!std::isfinite(origin[k]))
      throw Error(ErrorCode::InvalidArgument, "marching_cubes: origin must be finite");
  if (!std::isfinite(level))
    throw Error(ErrorCode::InvalidArgument, "marching_cubes: level must be finite");
  for (std::size_t i = 0; i < n; ++i)
    if (std::isnan(values[i]))
      throw Error(ErrorCode::InvalidArgument,
                  "marching_cubes: values must not be NaN (values[" + std::to_string(i) + "])");
  if (std::max({nx, ny, nz}) + 2 > static_cast<int>(detail::kMaxLattice))
    throw Error(ErrorCode::InvalidArgument, "marching_cubes: grid too large");

  // Padded lattice: corner (i, j, k) is sample (i − 1, j − 1, k − 1); the
  // virtual layer holds |v − level| of the nearest sample: always outside,
  // and a crossing to it sits half a spacing outside the grid.
  detail::Lattice lat;
  lat.h = spacing;
  lat.origin = origin - spacing;
  const std::int64_t cells[3] = {nx + 1, ny + 1, nz + 1};
  constexpr int kB = 8;
  const std::int64_t nb[3] = {(cells[0] + kB - 1) / kB, (cells[1] + kB - 1) / kB,
                              (cells[2] + kB - 1) / kB};
  const std::size_t nblocks = static_cast<std::size_t>(nb[0] * nb[1] * nb[2]);
  std::vector<detail::BlockMesh> blocks(nblocks);
  const auto sample = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    const bool virt = i < 1 || j < 1 || k < 1 || i > nx || j > ny || k > nz;
    i = std::clamp<std::int64_t>(i - 1, 0, nx - 1);
    j = std::clamp<std::int64_t>(j - 1, 0, ny - 1);
    k = std::clamp<std::int64_t>(k - 1, 0, nz - 1);
    const double v = values[static_cast<std::size_t>((k * ny + j) * nx + i)] - level;
    return virt ? std::fabs(v) : v;
  };
  tbb::parallel_for(std::size_t(0), nblocks, [&](std::size_t b) {
    thread_local detail::BlockScratch scratch;
    thread_local std::vector<double> vals;
    const std::int64_t bi = static_cast<std::int64_t>(b) % nb[0];
    const std::int64_t bj = (static_cast<std::int64_t>(b) / nb[0]) % nb[1];
    const std::int64_t bk = static_cast<std::int64_t>(b) / (nb[0] * nb[1]);
    const std::array<std::int64_t, 3> base{bi * kB, bj * kB, bk * kB};
    int dims[3];
    for (int a = 0; a < 3; ++a)
      dims[a] = static_cast<int>(std::min<std::int64_t>(kB, cells[a] - base[static_cast<std::size_t>(a)])) + 1;
    vals.resize(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2]);
    bool any_in = false, any_out = false;
    std::size_t q = 0;
    for (int k = 0; k < dims[2]; ++k)
      for (int j = 0; j < dims[1]; ++j)
        for (int i = 0; i < dims[0]; ++i, ++q) {
          const double v = sample(base[0] + i, base[1] + j, base[2] + k);
          vals[q] = v;
          (v < 0.0 ? any_in : any_out) = true;
        }
    if (!(any_in && any_out)) return;
    detail::BlockMesh& bm = blocks[b];
    detail::mesh_block(lat, base, dims[0], dims[1], dims[2], vals.data(), scratch, bm);
    bm.positions.resize(bm.verts.size());
    for (std::size_t i = 0; i < bm.verts.size(); ++i) {
      const auto& v = bm.verts[i];
      bm.positions[i] = v.a + v.t * (v.b - v.a);
    }
    detail::triangulate_block(bm, lat, nullptr);
    detail::compact_block(bm);
  });
  return detail::merge_blocks(blocks, false);
}

}  // namespace geom
