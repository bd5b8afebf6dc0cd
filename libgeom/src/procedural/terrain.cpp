// Midpoint-displacement terrain and the closing of height fields into slabs.
#include <geom/procedural/terrain.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include <geom/core/error.hpp>
#include <geom/mesh/triangulate.hpp>

#include "terrain_random_impl.hpp"

namespace geom {

namespace {

[[noreturn]] void fail(const std::string& what) { throw Error(ErrorCode::InvalidArgument, what); }

void check_midpoint_options(const char* fn, const MidpointTerrainOptions& o, std::size_t base_triangles,
                            std::size_t base_vertices) {
  if (o.levels < 0) fail(fmt::format("{}: levels must be >= 0 (levels = {})", fn, o.levels));
  if (!(o.roughness > 0.0 && o.roughness <= 1.0))
    fail(fmt::format("{}: roughness must be in (0, 1] (roughness = {})", fn, o.roughness));
  if (!(o.amplitude >= 0.0) || !std::isfinite(o.amplitude))
    fail(fmt::format("{}: amplitude must be finite and >= 0 (amplitude = {})", fn, o.amplitude));
  if (o.amplitude > kTerrainMaxExtent)
    fail(fmt::format("{}: amplitude must be at most {} (amplitude = {}): areas and volumes would overflow", fn,
                     kTerrainMaxExtent, o.amplitude));
  // base · 4^levels, computed without overflow.
  const double count = static_cast<double>(base_triangles) * std::ldexp(1.0, 2 * std::min(o.levels, 600));
  if (count > static_cast<double>(o.max_triangles)) {
    const std::string n = count < 0x1.0p63 ? fmt::format("{}", static_cast<std::uint64_t>(count))
                                           : fmt::format("{:.3g}", count);
    fail(fmt::format("{}: levels = {} would give {} triangles ({} * 4^{}), more than max_triangles = {}",
                     fn, o.levels, n, base_triangles, o.levels, o.max_triangles));
  }
  // Vertices stay below V0 + 3/2 T (each triangle adds at most 3/2 new edges
  // per level, summed geometrically): keep them inside the 32-bit index range.
  if (count * 1.5 + static_cast<double>(base_vertices) >= 0x1.0p32)
    fail(fmt::format("{}: levels = {} would give more than 2^32 vertices (32-bit indices)", fn, o.levels));
}

// Height displacement of the midpoint of edge (a, b), a < b, at `level`: a
// function of the edge alone, so both of its triangles agree.
double edge_displacement(std::uint64_t seed, int level, index_t a, index_t b, Displacement kind) {
  const std::uint64_t key = (std::uint64_t(a) << 32) | std::uint64_t(b);
  detail::SplitMix64 rng(detail::mix64(seed ^ detail::mix64(key + 0x632BE59BD9B4E019ULL *
                                                                       std::uint64_t(level + 1))));
  return kind == Displacement::Gaussian ? rng.gaussian() : rng.symmetric();
}

Mesh refine(Mesh mesh, const MidpointTerrainOptions& o, MidpointTerrainStats* stats) {
  if (stats) *stats = {};
  double scale = o.amplitude;
  for (int level = 1; level <= o.levels; ++level) {
    const std::size_t nt = mesh.triangles.size();
    std::unordered_map<std::uint64_t, index_t> midpoints;
    midpoints.reserve(nt * 3 / 2 + 16);
    const std::size_t first_new = mesh.positions.size();
    double sum_sq = 0.0;
    auto midpoint = [&](index_t a, index_t b) {
      if (a > b) std::swap(a, b);
      const std::uint64_t key = (std::uint64_t(a) << 32) | std::uint64_t(b);
      auto [it, inserted] = midpoints.try_emplace(key, index_t(0));
      if (inserted) {
        const double d = scale * edge_displacement(o.seed, level, a, b, o.displacement);
        vec3 p = 0.5 * (mesh.positions[a] + mesh.positions[b]);
        p.z += d;
        sum_sq += d * d;
        it->second = static_cast<index_t>(mesh.positions.size());
        mesh.positions.push_back(p);
      }
      return it->second;
    };
    std::vector<Mesh::Triangle> out;
    out.reserve(nt * 4);
    for (std::size_t t = 0; t < nt; ++t) {
      const auto [a, b, c] = mesh.triangles[t];
      const index_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      out.push_back({a, ab, ca});
      out.push_back({ab, b, bc});
      out.push_back({ca, bc, c});
      out.push_back({ab, bc, ca});
    }
    mesh.triangles = std::move(out);
    if (stats) {
      const std::size_t n = mesh.positions.size() - first_new;
      stats->scale.push_back(scale);
      stats->count.push_back(n);
      stats->rms.push_back(n ? std::sqrt(sum_sq / static_cast<double>(n)) : 0.0);
    }
    scale *= o.roughness;
  }
  return mesh;
}

}  // namespace

Mesh midpoint_terrain(const MidpointTerrainOptions& o, MidpointTerrainStats* stats) {
  if (!(o.size > 0.0) || !std::isfinite(o.size))
    fail(fmt::format("midpoint_terrain: size must be finite and > 0 (size = {})", o.size));
  if (o.size > kTerrainMaxExtent)
    fail(fmt::format("midpoint_terrain: size must be at most {} (size = {}): areas and volumes would overflow",
                     kTerrainMaxExtent, o.size));
  if (o.shape != TerrainShape::Square && o.shape != TerrainShape::Triangle)
    fail(fmt::format("midpoint_terrain: unknown shape {}", static_cast<int>(o.shape)));
  const bool square = o.shape == TerrainShape::Square;
  check_midpoint_options("midpoint_terrain", o, square ? 2 : 1, square ? 4 : 3);
  Mesh base;
  const double h = 0.5 * o.size;
  if (square) {
    base.positions = {vec3(-h, -h, 0.0), vec3(h, -h, 0.0), vec3(h, h, 0.0), vec3(-h, h, 0.0)};
    base.triangles = {{0, 1, 2}, {0, 2, 3}};
  } else {
    const double r = o.size / std::sqrt(3.0);  // circumradius
    base.positions = {vec3(-h, -0.5 * r, 0.0), vec3(h, -0.5 * r, 0.0), vec3(0.0, r, 0.0)};
    base.triangles = {{0, 1, 2}};
  }
  return refine(std::move(base), o, stats);
}

Mesh midpoint_displace(const Mesh& base, const MidpointTerrainOptions& o, MidpointTerrainStats* stats) {
  if (base.empty()) fail("midpoint_displace: the base mesh has no triangles");
  base.validate();
  check_midpoint_options("midpoint_displace", o, base.num_triangles(), base.num_vertices());
  Mesh m;
  m.positions = base.positions;
  m.triangles = base.triangles;
  return refine(std::move(m), o, stats);
}

Mesh terrain_slab(const Mesh& terrain, double base) {
  if (terrain.empty()) fail("terrain_slab: the terrain has no triangles");
  terrain.validate();
  if (!std::isfinite(base)) fail(fmt::format("terrain_slab: base must be finite (base = {})", base));
  // Only vertices used by triangles count (an unused one gets no wall).
  std::vector<char> used(terrain.positions.size(), 0);
  for (const auto& t : terrain.triangles)
    for (index_t v : t) used[v] = 1;
  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < used.size(); ++i)
    if (used[i]) lowest = std::min(lowest, terrain.positions[i].z);
  if (!(base < lowest))
    fail(fmt::format("terrain_slab: base = {} must be below the lowest terrain point (z = {})", base, lowest));
  for (std::size_t t = 0; t < terrain.triangles.size(); ++t) {
    const auto& [a, b, c] = terrain.triangles[t];
    const vec3 &p = terrain.positions[a], &q = terrain.positions[b], &r = terrain.positions[c];
    const double area2 = (q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x);
    if (!(area2 > 0.0))
      fail(fmt::format("terrain_slab: triangle {} does not face up (projected area {} <= 0): the terrain must "
                       "be a height field z = h(x, y) with triangles counter-clockwise seen from above",
                       t, 0.5 * area2));
  }

  // Directed edges as per-vertex lists of targets (CSR); a boundary edge is
  // one whose reverse is absent. Linear in the mesh size, no hashing.
  const std::size_t nv = terrain.positions.size();
  std::vector<std::uint32_t> first(nv + 1, 0);
  for (const auto& t : terrain.triangles)
    for (index_t v : t) ++first[v + 1];
  for (std::size_t i = 0; i < nv; ++i) first[i + 1] += first[i];
  std::vector<index_t> target(first[nv]);
  {
    std::vector<std::uint32_t> fill(first.begin(), first.end() - 1);
    for (const auto& t : terrain.triangles)
      for (int k = 0; k < 3; ++k) target[fill[t[k]]++] = t[(k + 1) % 3];
  }
  auto has_edge = [&](index_t a, index_t b) {
    for (std::uint32_t i = first[a]; i < first[a + 1]; ++i)
      if (target[i] == b) return true;
    return false;
  };
  std::vector<index_t> next(nv, std::numeric_limits<index_t>::max());  // boundary: a -> next[a]
  std::size_t boundary_edges = 0;
  for (index_t a = 0; a < nv; ++a)
    for (std::uint32_t i = first[a]; i < first[a + 1]; ++i) {
      const index_t b = target[i];
      for (std::uint32_t j = first[a]; j < i; ++j)
        if (target[j] == b)
          throw Error(ErrorCode::InvalidTopology,
                      fmt::format("terrain_slab: edge ({}, {}) is used twice in the same direction "
                                  "(non-manifold or inconsistently oriented terrain)", a, b));
      if (has_edge(b, a)) continue;
      if (next[a] != std::numeric_limits<index_t>::max())
        throw Error(ErrorCode::InvalidTopology,
                    fmt::format("terrain_slab: boundary vertex {} starts two boundary edges (the boundary "
                                "is not a simple loop)", a));
      next[a] = b;
      ++boundary_edges;
    }
  if (boundary_edges == 0)
    throw Error(ErrorCode::InvalidTopology, "terrain_slab: the terrain has no boundary (it is closed)");
  // Walk the loop from its smallest vertex.
  index_t start = 0;
  while (next[start] == std::numeric_limits<index_t>::max()) ++start;
  std::vector<index_t> loop;
  loop.reserve(boundary_edges);
  index_t v = start;
  do {
    loop.push_back(v);
    v = next[v];
    LIBGEOM_ASSERT(v != std::numeric_limits<index_t>::max() && loop.size() <= boundary_edges,
                   "terrain_slab: boundary walk left the boundary");
  } while (v != start);
  if (loop.size() != boundary_edges)
    throw Error(ErrorCode::InvalidTopology,
                fmt::format("terrain_slab: the boundary has several loops ({} boundary edges, the loop "
                            "through vertex {} has {}); the terrain must be one disk without holes",
                            boundary_edges, start, loop.size()));

  Mesh out;
  out.positions = terrain.positions;
  out.triangles = terrain.triangles;
  const index_t n0 = static_cast<index_t>(out.positions.size());
  const std::size_t nb = loop.size();
  for (index_t t : loop) {
    const vec3& p = terrain.positions[t];
    out.positions.push_back(vec3(p.x, p.y, base));
  }
  // Side walls: boundary edge a -> b (interior on its left, seen from above)
  // gets the quad b, a, a', b' seen from outside.
  for (std::size_t i = 0; i < nb; ++i) {
    const std::size_t j = (i + 1) % nb;
    const index_t a = loop[i], b = loop[j];
    const index_t a2 = n0 + static_cast<index_t>(i), b2 = n0 + static_cast<index_t>(j);
    out.triangles.push_back({b, a, a2});
    out.triangles.push_back({b, a2, b2});
  }
  // Base: the boundary polygon, triangulated, facing down.
  std::vector<std::vector<vec2>> loops(1);
  loops[0].reserve(nb);
  for (index_t t : loop) loops[0].push_back(vec2(terrain.positions[t].x, terrain.positions[t].y));
  for (const auto& t : triangulate_polygon(loops))
    out.triangles.push_back({n0 + t[0], n0 + t[2], n0 + t[1]});
  return out;
}

}  // namespace geom
