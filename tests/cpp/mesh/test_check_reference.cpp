// check_mesh's self-intersection test against CGAL's own
// Polygon_mesh_processing::self_intersections on meshes PMP accepts (valid
// polygon meshes): the same pairs must be found.
#include <geom/mesh/check.hpp>
#include <geom/mesh/io.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include <algorithm>
#include <random>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include "mesh/mesh_fixtures.hpp"
#include "support/test_support.hpp"

using namespace geom;

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using SM = CGAL::Surface_mesh<K::Point_3>;

std::vector<std::array<index_t, 2>> pmp_pairs(const Mesh& m) {
  SM sm;
  std::vector<SM::Vertex_index> v;
  for (const auto& p : m.positions) v.push_back(sm.add_vertex(K::Point_3(p.x, p.y, p.z)));
  for (const auto& t : m.triangles) {
    const auto f = sm.add_face(v[t[0]], v[t[1]], v[t[2]]);
    REQUIRE(f != SM::null_face());
  }
  std::vector<std::pair<SM::Face_index, SM::Face_index>> out;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(out));
  std::vector<std::array<index_t, 2>> r;
  for (const auto& [a, b] : out) {
    const auto x = static_cast<index_t>(a.idx()), y = static_cast<index_t>(b.idx());
    r.push_back({std::min(x, y), std::max(x, y)});
  }
  std::sort(r.begin(), r.end());
  return r;
}

// Can PMP take m (a valid polygon mesh without degenerate faces)?
bool pmp_accepts(const Mesh& m) {
  SM sm;
  std::vector<SM::Vertex_index> v;
  for (const auto& p : m.positions) v.push_back(sm.add_vertex(K::Point_3(p.x, p.y, p.z)));
  for (const auto& t : m.triangles) {
    if (sm.add_face(v[t[0]], v[t[1]], v[t[2]]) == SM::null_face()) return false;
    const vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    if (glm::length(glm::cross(b - a, c - a)) == 0.0) return false;
  }
  return true;
}

void compare(const Mesh& m) {
  const MeshReport r = check_mesh(m, CheckOptions{true, 0.0, 100000});
  const auto ref = pmp_pairs(m);
  CHECK(r.num_intersecting_pairs == ref.size());
  CHECK(r.intersecting_pairs == ref);
}

}  // namespace

TEST_CASE("check_mesh: self-intersections agree with CGAL PMP", "[mesh]") {
  SECTION("real part") { compare(load_mesh(test::shared_data("meshes/stl_binary/rear_case.stl"))); }
  SECTION("clean solids") {
    compare(fixture::torus(2, 0.5, 30, 15));
    compare(fixture::sphere(1, 20, 40));
  }
  SECTION("overlapping solids") {
    compare(concatenate({fixture::cube(), fixture::cube(vec3(0.5), vec3(1.5))}));
    compare(concatenate({fixture::torus(1, 0.3, 24, 12),
                         transformed(fixture::torus(1, 0.3, 24, 12),
                                     mat4(1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 1, 0, 0, 1))}));
  }
  SECTION("a dented sphere folding through itself") {
    Mesh s = fixture::sphere(1, 16, 32);
    for (auto& p : s.positions)
      if (p.z > 0.5) p.z = -1.2 * p.z;  // the cap pushed through the bottom
    compare(s);
  }
}

TEST_CASE("check_mesh: self-intersections of random small triangle sets agree with CGAL PMP", "[mesh]") {
  // Corners on a coarse integer grid, half of the sets in one axis plane:
  // coplanar pairs, touching corners and edges, shared vertices and edges
  // (check_mesh's certified floating-point fast paths must agree with the
  // exact predicates everywhere).
  std::mt19937 g(20261213);
  std::uniform_int_distribution<int> coord(0, 3), pick(0, 7), flat(0, 1);
  int compared = 0, intersecting = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    Mesh m;
    const bool planar = flat(g) == 1;
    for (int i = 0; i < 8; ++i)
      m.positions.push_back(vec3(coord(g), coord(g), planar ? 1.0 : double(coord(g))) * 0.5);
    for (int t = 0; t < 4; ++t) {
      const int a = pick(g), b = pick(g), c = pick(g);
      if (a == b || b == c || a == c) continue;
      m.triangles.push_back({static_cast<index_t>(a), static_cast<index_t>(b), static_cast<index_t>(c)});
    }
    if (m.triangles.size() < 2 || !pmp_accepts(m)) continue;
    ++compared;
    const MeshReport r = check_mesh(m, CheckOptions{true, 0.0, 100000});
    const auto ref = pmp_pairs(m);
    INFO("trial " << trial);
    CHECK(r.intersecting_pairs == ref);
    intersecting += ref.empty() ? 0 : 1;
  }
  CHECK(compared >= 1000);
  CHECK(intersecting >= 200);
  CHECK(compared - intersecting >= 200);
}
