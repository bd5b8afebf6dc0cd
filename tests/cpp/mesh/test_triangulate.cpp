#include <geom/mesh/triangulate.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include <algorithm>
#include <numbers>
#include <random>

#include "support/test_support.hpp"

using namespace geom;

namespace {
double area2d(const std::vector<std::vector<vec2>>& loops, const std::vector<Mesh::Triangle>& tris) {
  std::vector<vec2> all;
  for (const auto& l : loops) all.insert(all.end(), l.begin(), l.end());
  double a = 0;
  for (const auto& t : tris) {
    const vec2 u = all[t[1]] - all[t[0]], v = all[t[2]] - all[t[0]];
    const double c = u.x * v.y - u.y * v.x;
    CHECK(c > 0);  // counter-clockwise
    a += 0.5 * c;
  }
  return a;
}
std::vector<vec2> square(double lo, double hi, bool cw = false) {
  std::vector<vec2> s = {{lo, lo}, {hi, lo}, {hi, hi}, {lo, hi}};
  if (cw) std::reverse(s.begin(), s.end());
  return s;
}
}  // namespace

TEST_CASE("triangulate_polygon: square with a hole and an island in the hole", "[mesh]") {
  const std::vector<std::vector<vec2>> one = {square(0, 4)};
  CHECK(area2d(one, triangulate_polygon(one)) == Approx(16.0));
  const std::vector<std::vector<vec2>> holed = {square(0, 4), square(1, 3, true)};
  const auto t = triangulate_polygon(holed);
  CHECK(t.size() == 8);  // n + 2h - 2 = 8 + 2 - 2
  CHECK(area2d(holed, t) == Approx(12.0));
  const std::vector<std::vector<vec2>> island = {square(0, 4), square(1, 3), square(1.5, 2.5)};
  CHECK(area2d(island, triangulate_polygon(island)) == Approx(12.0 + 1.0));
  // A concave outline (an L).
  const std::vector<std::vector<vec2>> ell = {{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}};
  CHECK(area2d(ell, triangulate_polygon(ell)) == Approx(3.0));
}

TEST_CASE("triangulate_polygon: a disk with many holes has the right area", "[mesh]") {
  std::vector<std::vector<vec2>> loops(1);
  const int n = 200;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    loops[0].emplace_back(10 * std::cos(a), 10 * std::sin(a));
  }
  for (int h = 0; h < 4; ++h) loops.push_back(square(-6 + 3 * h, -5 + 3 * h));
  const double disk = 0.5 * n * 100 * std::sin(2 * std::numbers::pi / n);
  CHECK(area2d(loops, triangulate_polygon(loops)) == Approx(disk - 4.0));
}

TEST_CASE("triangulate_polygon: 3D loops on a tilted plane", "[mesh]") {
  const vec3 u = glm::normalize(vec3(1, 1, 0)), v = glm::normalize(vec3(-1, 1, 1));
  const auto lift = [&](const std::vector<vec2>& l) {
    std::vector<vec3> r;
    for (const auto& p : l) r.push_back(vec3(5, -2, 1) + p.x * u + p.y * v);
    return r;
  };
  const Mesh m = triangulate_polygon({lift(square(0, 4)), lift(square(1, 3, true))});
  CHECK(m.num_vertices() == 8);
  CHECK(surface_area(m) == Approx(12.0));
  const vec3 n = glm::normalize(glm::cross(u, v));
  for (const auto& t : m.triangles)
    CHECK(glm::dot(glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]), n) > 0);
  const MeshReport r = check_mesh(m);
  CHECK(r.num_boundary_edges == 8);
  CHECK(r.oriented);
  // Given the opposite normal, the triangles face the other way.
  const Mesh f = triangulate_polygon({lift(square(0, 4))}, -n);
  for (const auto& t : f.triangles)
    CHECK(glm::dot(glm::cross(f.positions[t[1]] - f.positions[t[0]], f.positions[t[2]] - f.positions[t[0]]), n) < 0);
}

TEST_CASE("triangulate_polygon: convex loops get their Delaunay triangulation", "[mesh]") {
  // Points at random angles on ellipses (strictly convex; no four cocircular
  // in general), either orientation, 3 to 30 corners: n - 2 counter-clockwise
  // triangles covering the polygon, and no corner inside any triangle's
  // circumcircle (the Delaunay property the constrained triangulation has).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 3 + trial % 28;
    std::vector<double> angles(static_cast<std::size_t>(n));
    for (auto& a : angles) a = 2 * std::numbers::pi * U(rng);
    std::sort(angles.begin(), angles.end());
    if (std::adjacent_find(angles.begin(), angles.end()) != angles.end()) continue;
    const double rx = 0.5 + 3 * U(rng), ry = 0.5 + 3 * U(rng), cx = 10 * U(rng) - 5;
    std::vector<vec2> loop;
    for (double a : angles) loop.emplace_back(cx + rx * std::cos(a), ry * std::sin(a));
    if (trial % 2 == 1) std::reverse(loop.begin(), loop.end());
    double area = 0;
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const vec2 &p = loop[i], &q = loop[(i + 1) % loop.size()];
      area += 0.5 * (p.x * q.y - p.y * q.x);
    }
    const std::vector<std::vector<vec2>> loops = {loop};
    const auto tris = triangulate_polygon(loops);
    REQUIRE(tris.size() == loop.size() - 2);
    CHECK(area2d(loops, tris) == Approx(std::fabs(area)).epsilon(1e-12));
    for (const auto& t : tris) {
      const vec2 &a = loop[t[0]], &b = loop[t[1]], &c = loop[t[2]];
      const double d = 2 * (a.x * (b.y - c.y) + b.x * (c.y - a.y) + c.x * (a.y - b.y));
      const vec2 centre((glm::dot(a, a) * (b.y - c.y) + glm::dot(b, b) * (c.y - a.y) + glm::dot(c, c) * (a.y - b.y)) / d,
                        (glm::dot(a, a) * (c.x - b.x) + glm::dot(b, b) * (a.x - c.x) + glm::dot(c, c) * (b.x - a.x)) / d);
      const double r = glm::length(a - centre);
      for (std::size_t k = 0; k < loop.size(); ++k)
        if (k != t[0] && k != t[1] && k != t[2]) CHECK(glm::length(loop[k] - centre) >= r * (1 - 1e-9));
    }
  }
  // Coordinates so small that the orientation products underflow: not
  // certified by the fast path, still triangulated (by the general one).
  const std::vector<std::vector<vec2>> tiny = {{{0, 0}, {3e-160, 0}, {3e-160, 2e-160}, {1e-160, 3e-160}, {0, 2e-160}}};
  const auto tt = triangulate_polygon(tiny);
  CHECK(tt.size() == 3);
  // Not strictly convex (a corner on an edge, a reflex corner): the general
  // path, same guarantees.
  const std::vector<std::vector<vec2>> flat_corner = {{{0, 0}, {1, 0}, {2, 0}, {2, 2}, {0, 2}}};
  CHECK(triangulate_polygon(flat_corner).size() == 3);
  CHECK(area2d(flat_corner, triangulate_polygon(flat_corner)) == Approx(4.0));
  CHECK_GEOM_ERROR((void)triangulate_polygon(std::vector<std::vector<vec2>>{{{0, 0}, {1, 0}, {1, 0}, {0, 1}}}),
                   InvalidArgument, "vertices coincide");
}

TEST_CASE("triangulate_polygon: invalid input", "[mesh]") {
  CHECK_GEOM_ERROR((void)triangulate_polygon(std::vector<std::vector<vec2>>{}), InvalidArgument, "at least one loop");
  CHECK_GEOM_ERROR((void)triangulate_polygon(std::vector<std::vector<vec2>>{{{0, 0}, {1, 0}}}), InvalidArgument,
                   "loop 0 has 2 vertices (at least 3 needed)");
  // A bow tie crosses itself.
  CHECK_GEOM_ERROR((void)triangulate_polygon(std::vector<std::vector<vec2>>{{{0, 0}, {1, 1}, {1, 0}, {0, 1}}}),
                   InvalidArgument, "the loops intersect (loop 0 edge 0 and loop 0 edge 2)");
  // A hole that crosses the outline.
  CHECK_GEOM_ERROR((void)triangulate_polygon(std::vector<std::vector<vec2>>{square(0, 4), square(3, 5)}),
                   InvalidArgument, "the loops intersect (loop 0 edge 1 and loop 1 edge 0)");
  CHECK_GEOM_ERROR((void)triangulate_polygon(std::vector<std::vector<vec2>>{square(0, 4), {{0, 0}, {1, 2}, {2, 1}}}),
                   InvalidArgument, "vertices coincide (loop 0 vertex 0 and loop 1 vertex 0 at (0, 0))");
  CHECK_GEOM_ERROR((void)triangulate_polygon(std::vector<std::vector<vec2>>{{{0, 0}, {1, std::nan("")}, {0, 1}}}),
                   InvalidArgument, "loop 0 vertex 1 is not finite");
  CHECK_GEOM_ERROR((void)triangulate_polygon(std::vector<std::vector<vec3>>{{vec3(0), vec3(1), vec3(2)}}),
                   InvalidArgument, "the loops have no plane");
}

TEST_CASE("triangulate: polygon mesh faces", "[mesh]") {
  PolygonMesh p;
  p.positions = {vec3(0, 0, 0), vec3(1, 0, 0), vec3(1, 1, 0), vec3(0, 1, 0), vec3(0.5, 1.5, 0)};
  p.face_sizes = {5};
  p.face_indices = {0, 1, 2, 4, 3};
  const Mesh m = triangulate(p);
  CHECK(m.num_triangles() == 3);
  CHECK(surface_area(m) == Approx(1.25));
  p.face_sizes = {4};
  CHECK_GEOM_ERROR((void)triangulate(p), InvalidArgument, "face_sizes must add up to face_indices.size() (sum=4, face_indices.size()=5)");
  p.face_sizes = {2, 3};
  CHECK_GEOM_ERROR((void)triangulate(p), InvalidArgument, "faces need at least 3 corners (face_sizes[0]=2)");
  CHECK(to_polygon_mesh(m).face_sizes == std::vector<index_t>(3, 3));
}
