// Terrain by fBm displacement of a regular grid.
#include <geom/procedural/terrain.hpp>

#include <cmath>
#include <string>

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <geom/core/error.hpp>

namespace geom {

namespace {
[[noreturn]] void fail(const std::string& what) { throw Error(ErrorCode::InvalidArgument, what); }
}  // namespace

Mesh fbm_terrain(const FbmTerrainOptions& o) {
  if (!(o.size > 0.0) || !std::isfinite(o.size))
    fail(fmt::format("fbm_terrain: size must be finite and > 0 (size = {})", o.size));
  if (o.size > kTerrainMaxExtent || o.amplitude > kTerrainMaxExtent)
    fail(fmt::format("fbm_terrain: size and amplitude must be at most {} (size = {}, amplitude = {}): areas and "
                     "volumes would overflow",
                     kTerrainMaxExtent, o.size, o.amplitude));
  if (o.resolution < 1) fail(fmt::format("fbm_terrain: resolution must be >= 1 (resolution = {})", o.resolution));
  if (!(o.amplitude >= 0.0) || !std::isfinite(o.amplitude))
    fail(fmt::format("fbm_terrain: amplitude must be finite and >= 0 (amplitude = {})", o.amplitude));
  if (!(o.frequency > 0.0) || !std::isfinite(o.frequency))
    fail(fmt::format("fbm_terrain: frequency must be finite and > 0 (frequency = {})", o.frequency));
  if (o.octaves < 1 || o.octaves > 30)
    fail(fmt::format("fbm_terrain: octaves must be in [1, 30] (octaves = {})", o.octaves));
  if (!(o.lacunarity >= 1.0) || !std::isfinite(o.lacunarity))
    fail(fmt::format("fbm_terrain: lacunarity must be finite and >= 1 (lacunarity = {})", o.lacunarity));
  if (!(o.gain > 0.0 && o.gain < 1.0)) fail(fmt::format("fbm_terrain: gain must be in (0, 1) (gain = {})", o.gain));
  if (!std::isfinite(o.offset.x) || !std::isfinite(o.offset.y) || !std::isfinite(o.offset.z))
    fail(fmt::format("fbm_terrain: offset must be finite (offset = ({}, {}, {}))", o.offset.x, o.offset.y, o.offset.z));
  if (o.kind != NoiseKind::Value && o.kind != NoiseKind::Gradient)
    fail(fmt::format("fbm_terrain: unknown noise kind {}", static_cast<int>(o.kind)));
  const double n = o.resolution;
  const double triangles = 2.0 * n * n;
  if (triangles > static_cast<double>(o.max_triangles))
    fail(fmt::format("fbm_terrain: resolution = {} would give {} triangles (2 * {}^2), more than max_triangles = {}",
                     o.resolution, static_cast<std::uint64_t>(triangles), o.resolution, o.max_triangles));

  if ((n + 1.0) * (n + 1.0) >= 0x1.0p32)
    fail(fmt::format("fbm_terrain: resolution = {} would give more than 2^32 vertices (32-bit indices)",
                     o.resolution));
  const int r = o.resolution, w = r + 1;
  Mesh m;
  m.positions.resize(static_cast<std::size_t>(w) * w);
  const double h = 0.5 * o.size, step = o.size / r;
  tbb::parallel_for(0, w, [&](int j) {
    // The last row and column land exactly on the footprint's edge.
    const double y = j == r ? h : -h + step * j;
    for (int i = 0; i < w; ++i) {
      const double x = i == r ? h : -h + step * i;
      const vec3 p = vec3(x * o.frequency, y * o.frequency, 0.0) + o.offset;
      const double z = o.amplitude * fbm(p, o.octaves, o.lacunarity, o.gain, o.kind, o.seed);
      m.positions[static_cast<std::size_t>(j) * w + i] = vec3(x, y, z);
    }
  });
  m.triangles.reserve(2 * static_cast<std::size_t>(r) * r);
  for (int j = 0; j < r; ++j)
    for (int i = 0; i < r; ++i) {
      const auto a = static_cast<index_t>(static_cast<std::size_t>(j) * w + i), b = a + 1,
                 c = a + 1 + static_cast<index_t>(w), d = a + static_cast<index_t>(w);
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  return m;
}

}  // namespace geom
