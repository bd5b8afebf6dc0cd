#include <geom/procedural/terrain.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <utility>
#include <vector>

#include <geom/mesh/check.hpp>

#include "support/mesh_checks.hpp"
#include "support/test_support.hpp"

using namespace geom;

namespace {

// Every undirected edge and its triangle count.
std::map<std::pair<index_t, index_t>, int> edge_counts(const Mesh& m) {
  std::map<std::pair<index_t, index_t>, int> e;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) ++e[std::minmax(t[k], t[(k + 1) % 3])];
  return e;
}

// ∫∫ (h − base) over the footprint of a piecewise-linear height field.
double integral_above(const Mesh& m, double base) {
  double v = 0.0;
  for (const auto& t : m.triangles) {
    const vec3 &p = m.positions[t[0]], &q = m.positions[t[1]], &r = m.positions[t[2]];
    const double area = 0.5 * ((q.x - p.x) * (r.y - p.y) - (q.y - p.y) * (r.x - p.x));
    v += area * ((p.z + q.z + r.z) / 3.0 - base);
  }
  return v;
}

double lowest(const Mesh& m) {
  double z = INFINITY;
  for (const auto& p : m.positions) z = std::min(z, p.z);
  return z;
}

void check_slab(const Mesh& terrain, double base, bool self_intersections) {
  const Mesh slab = terrain_slab(terrain, base);
  const MeshReport r = test::check_closed_outward(slab, self_intersections);
  INFO(r.summary());
  CHECK(r.is_valid_solid());
  CHECK(r.components == 1);
  CHECK(r.genus == 0);
  CHECK(r.volume > 0.0);
  CHECK(r.volume == Approx(integral_above(terrain, base)).epsilon(1e-12));
  // The terrain's vertices come first and are unchanged.
  for (std::size_t i = 0; i < terrain.positions.size(); ++i) REQUIRE(slab.positions[i] == terrain.positions[i]);
}

}  // namespace

TEST_CASE("midpoint_terrain: square is crack-free, with the expected counts", "[procedural]") {
  const int levels = GENERATE(0, 1, 3, 6);
  MidpointTerrainOptions o;
  o.levels = levels;
  o.size = 2.0;
  o.seed = 7;
  const Mesh m = midpoint_terrain(o);
  const std::size_t n = std::size_t(1) << levels;
  CHECK(m.num_vertices() == (n + 1) * (n + 1));
  CHECK(m.num_triangles() == 2 * n * n);
  // Every interior edge is shared by exactly two triangles, the 4n boundary
  // edges by one: no crack (a crack would leave extra boundary edges).
  std::size_t boundary = 0;
  for (const auto& [e, c] : edge_counts(m)) {
    REQUIRE((c == 1 || c == 2));
    boundary += c == 1;
  }
  CHECK(boundary == 4 * n);
  // One vertex per lattice point: no two vertices share an (x, y).
  std::set<std::pair<double, double>> xy;
  for (const auto& p : m.positions) xy.insert({p.x, p.y});
  CHECK(xy.size() == m.num_vertices());
  CheckOptions co;
  co.self_intersections = levels <= 3;
  const MeshReport r = check_mesh(m, co);
  CHECK(r.edge_manifold);
  CHECK(r.vertex_manifold);
  CHECK(r.oriented);
  CHECK(r.num_boundary_edges == 4 * n);
  CHECK(!r.has_degenerate);
  CHECK(r.euler_characteristic == 1);
  for (const auto& t : m.triangles) {  // counter-clockwise from above
    const vec3 &p = m.positions[t[0]], &q = m.positions[t[1]], &s = m.positions[t[2]];
    REQUIRE((q.x - p.x) * (s.y - p.y) - (q.y - p.y) * (s.x - p.x) > 0.0);
  }
}

TEST_CASE("midpoint_terrain: triangle footprint, coarse levels are kept, determinism", "[procedural]") {
  MidpointTerrainOptions o;
  o.shape = TerrainShape::Triangle;
  o.levels = 5;
  o.seed = 3;
  const Mesh m = midpoint_terrain(o);
  const std::size_t n = 32;
  CHECK(m.num_vertices() == (n + 1) * (n + 2) / 2);
  CHECK(m.num_triangles() == n * n);
  CHECK(check_mesh(m).num_boundary_edges == 3 * n);
  // The midpoints of a shared edge agree from both sides: the level-5 mesh
  // begins with the level-4 mesh's vertices, heights included.
  o.levels = 4;
  const Mesh c = midpoint_terrain(o);
  for (std::size_t i = 0; i < c.num_vertices(); ++i) REQUIRE(m.positions[i] == c.positions[i]);
  // Same seed, same terrain; another seed, another terrain.
  CHECK(midpoint_terrain(o).positions == c.positions);
  o.seed = 4;
  const Mesh d = midpoint_terrain(o);
  CHECK(d.triangles == c.triangles);
  CHECK(d.positions != c.positions);
  // The footprint's corners stay at z = 0.
  CHECK(m.positions[0].z == 0.0);
  CHECK(m.positions[1].z == 0.0);
  CHECK(m.positions[2].z == 0.0);
}

TEST_CASE("midpoint_terrain: the RMS displacement shrinks by the roughness per level", "[procedural]") {
  const double roughness = GENERATE(0.5, 0.7);
  const Displacement kind = GENERATE(Displacement::Gaussian, Displacement::Uniform);
  MidpointTerrainOptions o;
  o.levels = 8;
  o.size = 1.0;
  o.roughness = roughness;
  o.amplitude = 0.3;
  o.displacement = kind;
  o.seed = 11;
  MidpointTerrainStats stats;
  const Mesh m = midpoint_terrain(o, &stats);
  REQUIRE(stats.rms.size() == 8);
  // Independent recomputation from the mesh: vertex (i, j) of the 257²
  // lattice first appears at level k where its step 2^(8−k) is the largest
  // power of two dividing both i and j; it was the midpoint of the edge
  // along x (odd, even), y (even, odd) or the diagonal (odd, odd) of that step.
  const int N = 256;
  std::vector<double> z((N + 1) * (N + 1), NAN);
  for (const auto& p : m.positions) {
    const int i = static_cast<int>(std::lround((p.x + 0.5) * N)), j = static_cast<int>(std::lround((p.y + 0.5) * N));
    z[i + (N + 1) * j] = p.z;
  }
  std::vector<double> sum(9, 0.0);
  std::vector<std::size_t> count(9, 0);
  for (int j = 0; j <= N; ++j)
    for (int i = 0; i <= N; ++i) {
      if (i % N == 0 && j % N == 0) continue;  // corners
      int h = N;
      while (i % h != 0 || j % h != 0) h /= 2;
      const int s = h;  // both divisible by s, not both by 2s
      const int k = static_cast<int>(std::lround(std::log2(double(N) / s)));
      const int di = (i / s) % 2 ? s : 0, dj = (j / s) % 2 ? s : 0;
      const double mid = 0.5 * (z[(i - di) + (N + 1) * (j - dj)] + z[(i + di) + (N + 1) * (j + dj)]);
      const double d = z[i + (N + 1) * j] - mid;
      sum[k] += d * d;
      ++count[k];
    }
  const double unit = kind == Displacement::Gaussian ? 1.0 : 1.0 / std::sqrt(3.0);
  for (int k = 1; k <= 8; ++k) {
    REQUIRE(count[k] == stats.count[k - 1]);
    const double rms = std::sqrt(sum[k] / count[k]);
    CHECK(rms == Approx(stats.rms[k - 1]).epsilon(1e-9));
    CHECK(stats.scale[k - 1] == Approx(0.3 * std::pow(roughness, k - 1)).epsilon(1e-15));
    if (k >= 5) {
      // Many samples: the RMS matches the distribution's, and shrinks by the roughness.
      CHECK(rms / stats.scale[k - 1] == Approx(unit).epsilon(0.06));
      const double prev = std::sqrt(sum[k - 1] / count[k - 1]);
      CHECK(rms / prev == Approx(roughness).epsilon(0.08));
    }
  }
}

TEST_CASE("midpoint_displace: a grid of triangles refines without cracks", "[procedural]") {
  Mesh grid;  // 3×2 cells, the middle one split the other way
  for (int j = 0; j <= 2; ++j)
    for (int i = 0; i <= 3; ++i) grid.positions.push_back(vec3(i, j, 0.1 * i));
  auto v = [](int i, int j) { return index_t(i + 4 * j); };
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 3; ++i) {
      if (i == 1) {
        grid.triangles.push_back({v(i, j), v(i + 1, j), v(i, j + 1)});
        grid.triangles.push_back({v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)});
      } else {
        grid.triangles.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
        grid.triangles.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
      }
    }
  MidpointTerrainOptions o;
  o.levels = 4;
  o.roughness = 0.6;
  const Mesh m = midpoint_displace(grid, o);
  CHECK(m.num_triangles() == 12 * 256);
  CHECK(m.num_vertices() == (3 * 16 + 1) * (2 * 16 + 1));
  const MeshReport r = check_mesh(m);
  CHECK(r.edge_manifold);
  CHECK(r.oriented);
  CHECK(r.num_boundary_edges == 2 * (3 + 2) * 16);
  check_slab(m, lowest(m) - 0.5, true);
}

TEST_CASE("terrain_slab: closed, manifold, outward, volume = ∫∫ (h − base)", "[procedural]") {
  MidpointTerrainOptions o;
  o.shape = GENERATE(TerrainShape::Square, TerrainShape::Triangle);
  o.levels = 5;
  o.size = 10.0;
  o.amplitude = 1.0;
  o.roughness = 0.55;
  o.seed = 2024;
  const Mesh m = midpoint_terrain(o);
  check_slab(m, lowest(m) - 1.0, true);
  // Flat terrain: the slab is a prism whose volume is area · height.
  o.amplitude = 0.0;
  const Mesh flat = midpoint_terrain(o);
  const double area = o.shape == TerrainShape::Square ? 100.0 : std::sqrt(3.0) / 4.0 * 100.0;
  CHECK(check_mesh(terrain_slab(flat, -2.0)).volume == Approx(2.0 * area).epsilon(1e-12));
}

TEST_CASE("terrain_slab: a non-convex footprint", "[procedural]") {
  Mesh l;  // an L of three unit squares
  l.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 1, 0}, {0, 2, 0}, {1, 2, 0}};
  l.triangles = {{0, 1, 4}, {0, 4, 3}, {1, 2, 5}, {1, 5, 4}, {3, 4, 7}, {3, 7, 6}};
  MidpointTerrainOptions o;
  o.levels = 3;
  const Mesh m = midpoint_displace(l, o);
  check_slab(m, lowest(m) - 0.25, true);
}

TEST_CASE("terrain: errors", "[procedural]") {
  MidpointTerrainOptions o;
  o.levels = 13;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument,
                   "midpoint_terrain: levels = 13 would give 134217728 triangles (2 * 4^13), more than "
                   "max_triangles = 16777216");
  o.levels = 200;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "midpoint_terrain: levels = 200 would give 5.16e+120 triangles");
  o.levels = 16;
  o.max_triangles = std::numeric_limits<std::size_t>::max();
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument,
                   "midpoint_terrain: levels = 16 would give more than 2^32 vertices (32-bit indices)");
  o.max_triangles = kTerrainMaxTriangles;
  o.levels = -1;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "midpoint_terrain: levels must be >= 0 (levels = -1)");
  o = {};
  o.roughness = 0.0;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "midpoint_terrain: roughness must be in (0, 1] (roughness = 0)");
  o.roughness = 1.5;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "roughness must be in (0, 1] (roughness = 1.5)");
  o.roughness = NAN;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "roughness must be in (0, 1] (roughness = nan)");
  o = {};
  o.size = 0.0;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "midpoint_terrain: size must be finite and > 0 (size = 0)");
  o.size = INFINITY;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "size must be finite and > 0 (size = inf)");
  o.size = 1e300;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "size must be at most 1e+100 (size = 1e+300)");
  o = {};
  o.amplitude = -1.0;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "midpoint_terrain: amplitude must be finite and >= 0 (amplitude = -1)");
  o.amplitude = NAN;
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "amplitude must be finite and >= 0 (amplitude = nan)");
  o.amplitude = 1e308;  // (the displacements overflowed to inf: "positions must be finite")
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "amplitude must be at most 1e+100 (amplitude = 1e+308)");
  o = {};
  o.shape = static_cast<TerrainShape>(7);
  CHECK_GEOM_ERROR(midpoint_terrain(o), InvalidArgument, "midpoint_terrain: unknown shape 7");
  CHECK_GEOM_ERROR(midpoint_displace(Mesh{}, {}), InvalidArgument, "midpoint_displace: the base mesh has no triangles");
  o = {};
  o.max_triangles = 100;
  Mesh tri;
  tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.triangles = {{0, 1, 2}};
  CHECK_GEOM_ERROR(midpoint_displace(tri, o), InvalidArgument,
                   "midpoint_displace: levels = 6 would give 4096 triangles (1 * 4^6), more than max_triangles = 100");

  const Mesh m = midpoint_terrain({.levels = 2, .amplitude = 0.0});
  CHECK_GEOM_ERROR(terrain_slab(m, 0.0), InvalidArgument,
                   "terrain_slab: base = 0 must be below the lowest terrain point (z = 0)");
  CHECK_GEOM_ERROR(terrain_slab(m, NAN), InvalidArgument, "terrain_slab: base must be finite (base = nan)");
  CHECK_GEOM_ERROR(terrain_slab(Mesh{}, -1.0), InvalidArgument, "terrain_slab: the terrain has no triangles");
  Mesh down = tri;
  down.triangles = {{0, 2, 1}};
  CHECK_GEOM_ERROR(terrain_slab(down, -1.0), InvalidArgument,
                   "terrain_slab: triangle 0 does not face up (projected area -0.5 <= 0)");
  Mesh two = tri;  // two separate triangles: two boundary loops
  two.positions.insert(two.positions.end(), {{3, 0, 0}, {4, 0, 0}, {3, 1, 0}});
  two.triangles.push_back({3, 4, 5});
  CHECK_GEOM_ERROR(terrain_slab(two, -1.0), InvalidTopology,
                   "terrain_slab: the boundary has several loops (6 boundary edges, the loop through vertex 0 has 3)");
  Mesh dup = tri;
  dup.positions.push_back({1, 1, 0});
  dup.triangles = {{0, 1, 2}, {0, 1, 3}};
  CHECK_GEOM_ERROR(terrain_slab(dup, -1.0), InvalidTopology, "terrain_slab: edge (0, 1) is used twice in the same direction");
  Mesh bow;  // two triangles touching at vertex 2: a vertex starting two boundary edges
  bow.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 1, 0}, {2, 2, 0}};
  bow.triangles = {{0, 1, 2}, {2, 3, 4}};
  CHECK_GEOM_ERROR(terrain_slab(bow, -1.0), InvalidTopology, "terrain_slab: boundary vertex 2 starts two boundary edges");
}

TEST_CASE("fbm_terrain: grid heights are amplitude · fbm, slab closes it", "[procedural]") {
  FbmTerrainOptions o;
  o.size = 4.0;
  o.resolution = 40;
  o.amplitude = 0.6;
  o.frequency = 1.5;
  o.octaves = 5;
  o.gain = 0.45;
  o.lacunarity = 2.1;
  o.kind = GENERATE(NoiseKind::Gradient, NoiseKind::Value);
  o.seed = 17;
  o.offset = vec3(0.25, -3.5, 0.5);
  const Mesh m = fbm_terrain(o);
  REQUIRE(m.num_vertices() == 41 * 41);
  REQUIRE(m.num_triangles() == 2 * 40 * 40);
  double zmin = INFINITY, zmax = -INFINITY;
  for (int j = 0; j <= 40; ++j)
    for (int i = 0; i <= 40; ++i) {
      const vec3& p = m.positions[j * 41 + i];
      REQUIRE(p.x == Approx(-2.0 + 0.1 * i).margin(1e-14));
      REQUIRE(p.y == Approx(-2.0 + 0.1 * j).margin(1e-14));
      const double ref = 0.6 * fbm(vec3(p.x * 1.5 + 0.25, p.y * 1.5 - 3.5, 0.5), 5, 2.1, 0.45, o.kind, 17);
      REQUIRE(p.z == ref);
      zmin = std::min(zmin, p.z);
      zmax = std::max(zmax, p.z);
    }
  CHECK(zmax - zmin > 0.1);  // not flat
  CHECK(m.positions.front().x == -2.0);
  CHECK(m.positions.back().x == 2.0);
  CHECK(m.positions.back().y == 2.0);
  check_slab(m, zmin - 0.3, false);
  // Deterministic; another seed gives another terrain.
  CHECK(fbm_terrain(o).positions == m.positions);
  o.seed = 18;
  CHECK(fbm_terrain(o).positions != m.positions);
}

TEST_CASE("fbm_terrain: errors", "[procedural]") {
  auto bad = [](auto edit) {
    FbmTerrainOptions o;
    edit(o);
    return fbm_terrain(o);
  };
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.size = -1; }), InvalidArgument,
                   "fbm_terrain: size must be finite and > 0 (size = -1)");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.amplitude = 1e200; }), InvalidArgument,
                   "fbm_terrain: size and amplitude must be at most 1e+100 (size = 1, amplitude = 1e+200)");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.resolution = 0; }), InvalidArgument,
                   "fbm_terrain: resolution must be >= 1 (resolution = 0)");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.resolution = 4000; }), InvalidArgument,
                   "fbm_terrain: resolution = 4000 would give 32000000 triangles (2 * 4000^2), more than "
                   "max_triangles = 16777216");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) {
                     o.resolution = 70000;
                     o.max_triangles = std::numeric_limits<std::size_t>::max();
                   }),
                   InvalidArgument, "fbm_terrain: resolution = 70000 would give more than 2^32 vertices");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.amplitude = NAN; }), InvalidArgument,
                   "fbm_terrain: amplitude must be finite and >= 0 (amplitude = nan)");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.frequency = 0; }), InvalidArgument,
                   "fbm_terrain: frequency must be finite and > 0 (frequency = 0)");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.octaves = 31; }), InvalidArgument,
                   "fbm_terrain: octaves must be in [1, 30] (octaves = 31)");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.lacunarity = 0.5; }), InvalidArgument,
                   "fbm_terrain: lacunarity must be finite and >= 1 (lacunarity = 0.5)");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.gain = 1.0; }), InvalidArgument,
                   "fbm_terrain: gain must be in (0, 1) (gain = 1)");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.offset = vec3(0, INFINITY, 0); }), InvalidArgument,
                   "fbm_terrain: offset must be finite (offset = (0, inf, 0))");
  CHECK_GEOM_ERROR(bad([](FbmTerrainOptions& o) { o.kind = static_cast<NoiseKind>(5); }), InvalidArgument,
                   "fbm_terrain: unknown noise kind 5");
}

TEST_CASE("midpoint_terrain: golden values pin the random numbers on every platform", "[procedural]") {
  // Values from this implementation (splitmix64, exact integer-to-double
  // conversion, Irwin–Hall sums: no libm); any platform must reproduce them
  // bit for bit.
  MidpointTerrainOptions o;
  o.levels = 2;
  o.seed = 1;
  const Mesh m = midpoint_terrain(o);
  CHECK(m.positions[4] == vec3(0.0, -0.5, 0.2495273268108388));
  CHECK(m.positions.back() == vec3(-0.5, 0.25, -0.14113817085982605));
  o.displacement = Displacement::Uniform;
  CHECK(midpoint_terrain(o).positions[4].z == 0.06111945446424436);
}
