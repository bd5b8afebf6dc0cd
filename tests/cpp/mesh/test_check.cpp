#include <geom/mesh/check.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include <algorithm>
#include <random>
#include <thread>
#include <chrono>

#include "mesh/mesh_fixtures.hpp"
#include "support/test_support.hpp"

using namespace geom;

namespace {
bool has_edge(const std::vector<MeshReport::Edge>& v, index_t a, index_t b) {
  return std::find(v.begin(), v.end(), MeshReport::Edge{std::min(a, b), std::max(a, b)}) != v.end();
}
}  // namespace

TEST_CASE("check_mesh: a closed outward cube is a valid solid", "[mesh]") {
  const MeshReport r = check_mesh(fixture::cube());
  CHECK(r.closed);
  CHECK(r.edge_manifold);
  CHECK(r.vertex_manifold);
  CHECK(r.oriented);
  CHECK(r.outward);
  CHECK_FALSE(r.has_degenerate);
  CHECK(r.self_intersections_checked);
  CHECK_FALSE(r.self_intersecting);
  CHECK(r.is_valid_solid());
  CHECK(r.num_edges == 18);
  CHECK(r.volume == Approx(1.0));
  CHECK(r.area == Approx(6.0));
  CHECK(r.genus == 0);
  CHECK(r.components == 1);
  CHECK(r.summary() ==
        "closed, manifold, oriented, outward, no self-intersections, 12 triangles, volume 1, "
        "genus 0, 1 component");
}

TEST_CASE("check_mesh: cube with one face removed reports its boundary edges", "[mesh]") {
  Mesh m = fixture::cube();
  m.triangles.erase(m.triangles.begin(), m.triangles.begin() + 2);  // the z = 0 face
  const MeshReport r = check_mesh(m);
  CHECK_FALSE(r.closed);
  CHECK_FALSE(r.outward);
  CHECK(r.oriented);
  CHECK(r.edge_manifold);
  CHECK(r.num_boundary_edges == 4);
  CHECK(has_edge(r.boundary_edges, 0, 1));
  CHECK(has_edge(r.boundary_edges, 1, 3));
  CHECK(has_edge(r.boundary_edges, 3, 2));
  CHECK(has_edge(r.boundary_edges, 2, 0));
  CHECK_FALSE(r.is_valid_solid());
}

TEST_CASE("check_mesh: a flipped face is found as misoriented edges", "[mesh]") {
  Mesh m = fixture::cube();
  std::swap(m.triangles[5][1], m.triangles[5][2]);  // {1, 5, 4} -> {1, 4, 5}
  const MeshReport r = check_mesh(m);
  CHECK(r.closed);
  CHECK_FALSE(r.oriented);
  CHECK_FALSE(r.outward);
  CHECK(r.num_misoriented_edges == 3);
  CHECK(has_edge(r.misoriented_edges, 1, 5));
  CHECK(has_edge(r.misoriented_edges, 5, 4));
  CHECK(has_edge(r.misoriented_edges, 4, 1));
  // An entirely inward mesh is oriented but not outward.
  const MeshReport in = check_mesh(flipped(fixture::cube()));
  CHECK(in.oriented);
  CHECK_FALSE(in.outward);
  CHECK(in.inward_components == std::vector<index_t>{0});
}

TEST_CASE("check_mesh: two cubes sharing an edge are not manifold", "[mesh]") {
  // Second cube touches the first along the edge x = 1, y = 1 (vertices 3, 7).
  const Mesh a = fixture::cube();
  Mesh b = fixture::cube(vec3(1, 1, 0), vec3(2, 2, 1));
  Mesh m = concatenate({a, b});
  // Merge b's corners (1,1,0) and (1,1,1) (its vertices 0 and 4) into a's 3 and 7.
  m = weld_vertices(m);
  const MeshReport r = check_mesh(m);
  CHECK(r.closed);
  CHECK_FALSE(r.edge_manifold);
  CHECK(r.num_non_manifold_edges == 1);
  REQUIRE(r.non_manifold_edges.size() == 1);
  const auto e = r.non_manifold_edges[0];
  CHECK(m.positions[e[0]].x == 1.0);
  CHECK(m.positions[e[0]].y == 1.0);
  CHECK(m.positions[e[1]].x == 1.0);
  CHECK(m.positions[e[1]].y == 1.0);
  CHECK_FALSE(r.is_valid_solid());
  // Touching boxes intersect (they share an edge geometrically): the check
  // reports the pairs along it as not intersecting because they share it.
  CHECK(r.components == 1);
}

TEST_CASE("check_mesh: two cubes sharing a vertex are not vertex-manifold", "[mesh]") {
  Mesh m = weld_vertices(concatenate({fixture::cube(), fixture::cube(vec3(1), vec3(2))}));
  const MeshReport r = check_mesh(m);
  CHECK(r.edge_manifold);
  CHECK_FALSE(r.vertex_manifold);
  REQUIRE(r.non_manifold_vertices.size() == 1);
  CHECK(m.positions[r.non_manifold_vertices[0]] == vec3(1.0));
  CHECK(r.closed);
  CHECK(r.oriented);
}

TEST_CASE("check_mesh: two intersecting triangles", "[mesh]") {
  Mesh m;
  m.positions = {vec3(0, 0, 0), vec3(2, 0, 0), vec3(0, 2, 0),
                 vec3(0.5, 0.5, -1), vec3(0.5, 0.5, 1), vec3(3, 3, 0.5)};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  const MeshReport r = check_mesh(m);
  CHECK(r.self_intersecting);
  REQUIRE(r.intersecting_pairs.size() == 1);
  CHECK(r.intersecting_pairs[0] == MeshReport::TrianglePair{0, 1});
  // Moved apart they do not intersect.
  m.positions[3] = vec3(5, 5, -1);
  m.positions[4] = vec3(5, 5, 1);
  m.positions[5] = vec3(6, 6, 0.5);
  CHECK_FALSE(check_mesh(m).self_intersecting);
  // The expensive test can be skipped.
  CheckOptions fast;
  fast.self_intersections = false;
  const MeshReport f = check_mesh(m, fast);
  CHECK_FALSE(f.self_intersections_checked);
}

TEST_CASE("intersecting_triangles: all pairs, or only those with a seed triangle", "[mesh]") {
  // Triangles 0 and 1 cross; 2 crosses neither (far away) and 3 crosses 0.
  Mesh m;
  m.positions = {vec3(0, 0, 0),      vec3(2, 0, 0),      vec3(0, 2, 0),     vec3(0.5, 0.5, -1),
                 vec3(0.5, 0.5, 1),  vec3(3, 3, 0.5),    vec3(9, 9, 9),     vec3(10, 9, 9),
                 vec3(9, 10, 9),     vec3(1.2, 0.2, -1), vec3(1.2, 0.2, 1), vec3(1.5, -2, 0.2)};
  m.triangles = {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}, {9, 10, 11}};
  using Pair = std::array<index_t, 2>;
  CHECK(intersecting_triangles(m) == std::vector<Pair>{{0, 1}, {0, 3}});
  CHECK(intersecting_triangles(m) == check_mesh(m).intersecting_pairs);
  const std::vector<char> only1{0, 1, 0, 0}, only2{0, 0, 1, 0}, only0{1, 0, 0, 0};
  CHECK(intersecting_triangles(m, &only1) == std::vector<Pair>{{0, 1}});
  CHECK(intersecting_triangles(m, &only2).empty());
  CHECK(intersecting_triangles(m, &only0) == std::vector<Pair>{{0, 1}, {0, 3}});
  const std::vector<char> wrong{1, 0};
  CHECK_GEOM_ERROR((void)intersecting_triangles(m, &wrong), InvalidArgument, "seed has 2 flags for 4 triangles");
  // The grid broad phase gives the same pairs (and falls back to the box
  // sweep when a triangle spans more than 8 cells).
  for (double g : {0.25, 0.7, 3.0}) {
    INFO("grid cell " << g);
    CHECK(intersecting_triangles(m, nullptr, g) == std::vector<Pair>{{0, 1}, {0, 3}});
    CHECK(intersecting_triangles(m, &only1, g) == std::vector<Pair>{{0, 1}});
    CHECK(intersecting_triangles(m, &only2, g).empty());
  }
  CHECK_GEOM_ERROR((void)intersecting_triangles(m, nullptr, -1.0), InvalidArgument, "grid_cell must be");
}

TEST_CASE("intersecting_triangles: the grid broad phase agrees with the box sweep", "[mesh]") {
  // A soup of small random triangles, some of them flat in one axis (as on
  // the faces of a box) or sharing corners, at grid cells around their size.
  std::mt19937_64 g(99);
  std::uniform_real_distribution<double> u(0.0, 4.0), d(-0.3, 0.3);
  Mesh m;
  for (int i = 0; i < 1500; ++i) {
    const vec3 c(u(g), u(g), i % 3 == 0 ? 1.0 : u(g));
    const auto flat = [&](vec3 p) {
      if (i % 3 == 0) p.z = 1.0;
      return p;
    };
    const index_t base = static_cast<index_t>(m.positions.size());
    m.positions.push_back(c);
    m.positions.push_back(flat(c + vec3(d(g), d(g), d(g))));
    m.positions.push_back(flat(c + vec3(d(g), d(g), d(g))));
    m.triangles.push_back({base, base + 1, base + 2});
    if (i > 0 && i % 5 == 0)  // a triangle sharing a corner with the previous one
      m.triangles.push_back({base, base - 2, base + 1});
  }
  const auto sweep = intersecting_triangles(m);
  REQUIRE(sweep.size() > 10);
  for (double cell : {0.1, 0.3, 1.0}) CHECK(intersecting_triangles(m, nullptr, cell) == sweep);
  std::vector<char> seed(m.triangles.size(), 0);
  for (std::size_t t = 0; t < seed.size(); t += 7) seed[t] = 1;
  CHECK(intersecting_triangles(m, &seed, 0.3) == intersecting_triangles(m, &seed));
}

TEST_CASE("check_mesh: triangles sharing a vertex or an edge", "[mesh]") {
  // Shared vertex, the other crosses through: intersecting.
  Mesh m;
  m.positions = {vec3(0, 0, 0), vec3(2, 0, 0), vec3(0, 2, 0), vec3(0.5, 0.5, -1), vec3(0.5, 0.5, 1)};
  m.triangles = {{0, 1, 2}, {0, 3, 4}};
  CHECK(check_mesh(m).self_intersecting);
  // Shared edge, folded flat onto the first: intersecting; opened: not.
  Mesh fold;
  fold.positions = {vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0), vec3(0.2, 0.5, 0)};
  fold.triangles = {{0, 1, 2}, {1, 0, 3}};
  CHECK(check_mesh(fold).self_intersecting);
  fold.positions[3] = vec3(0.2, -0.5, 0);
  CHECK_FALSE(check_mesh(fold).self_intersecting);
  fold.positions[3] = vec3(0.2, 0.5, 0.3);
  CHECK_FALSE(check_mesh(fold).self_intersecting);
  // Coplanar triangles sharing one vertex in a plane z = const (the fast
  // certified path): wedges apart, one inside the other, and edges along
  // one ray (boundaries touch: intersecting, as for the exact predicates).
  Mesh flat;
  flat.positions = {vec3(0, 0, 1), vec3(1, 0, 1), vec3(0, 1, 1), vec3(-1, 0.2, 1), vec3(-0.2, -1, 1)};
  flat.triangles = {{0, 1, 2}, {0, 3, 4}};
  CHECK_FALSE(check_mesh(flat).self_intersecting);
  flat.positions[3] = vec3(0.5, 0.2, 1);
  flat.positions[4] = vec3(0.2, 0.5, 1);
  CHECK(check_mesh(flat).self_intersecting);
  flat.positions[3] = vec3(0, 2, 1);
  flat.positions[4] = vec3(-1, 1, 1);
  CHECK(check_mesh(flat).self_intersecting);
  flat.positions[3] = vec3(-0.01, 2, 1);  // just off the ray: apart
  CHECK_FALSE(check_mesh(flat).self_intersecting);
  // Closed meshes: a sphere and a torus do not self-intersect.
  CHECK_FALSE(check_mesh(fixture::sphere(1, 20, 40)).self_intersecting);
  CHECK(check_mesh(fixture::torus(2, 0.5, 30, 15)).is_valid_solid());
  // Two overlapping cubes do.
  const MeshReport two = check_mesh(concatenate({fixture::cube(), fixture::cube(vec3(0.5), vec3(1.5))}));
  CHECK(two.self_intersecting);
  CHECK(two.num_intersecting_pairs > 0);
  CHECK(two.components == 2);
}

TEST_CASE("check_mesh: a cancelled token stops it", "[mesh]") {
  const Mesh s = fixture::sphere(1, 200, 400);  // 160k triangles
  CheckOptions o;
  o.cancel.cancel();
  CHECK_GEOM_ERROR(check_mesh(s, o), Cancelled, "check_mesh: cancelled");
  // Cancelled from another thread while the self-intersection test runs.
  const Mesh big = fixture::sphere(1, 600, 1200);  // 1.4M triangles: about a second
  CheckOptions later;
  std::thread stopper([token = later.cancel] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    token.cancel();
  });
  // (It stops at the next phase or inside the pair test; one that looked
  // only at the start would return a report here.)
  CHECK_GEOM_ERROR(check_mesh(big, later), Cancelled, "cancelled");
  stopper.join();
  CHECK(check_mesh(s).is_valid_solid());
  // Far from the origin the volume and the orientation stay right (the
  // tetrahedra are taken about a point of the part, not the origin).
  Mesh far = fixture::cube();
  for (auto& p : far.positions) p += vec3(1e8, -3e7, 2e8);
  const MeshReport r = check_mesh(far);
  CHECK(r.outward);
  CHECK(r.volume == Approx(1.0).epsilon(1e-6));
  CHECK(signed_volume(far) == Approx(1.0).epsilon(1e-6));
}

TEST_CASE("check_mesh: a non-manifold mesh is not called inward", "[mesh]") {
  Mesh m = fixture::cube();
  m.triangles.push_back(m.triangles[0]);  // a duplicate: its edges have three triangles
  const MeshReport r = check_mesh(m);
  CHECK_FALSE(r.edge_manifold);
  CHECK_FALSE(r.outward);  // (undefined without a manifold surface)
  CHECK(r.volume > 0.0);
  CHECK(r.summary().find("inward") == std::string::npos);
  CHECK(r.summary().find("outward") == std::string::npos);
}

TEST_CASE("check_mesh: degenerate and duplicate triangles", "[mesh]") {
  Mesh m = fixture::cube();
  m.positions.push_back(vec3(2, 0, 0));
  m.triangles.push_back({0, 1, 8});          // collinear: zero area
  m.triangles.push_back({1, 1, 2});          // repeated corner
  m.triangles.push_back(m.triangles[3]);     // duplicate of triangle 3
  m.triangles.push_back({1, 0, 2});          // same vertices as triangle 0, reversed
  const MeshReport r = check_mesh(m);
  CHECK(r.has_degenerate);
  CHECK(r.degenerate_triangles == std::vector<index_t>{12, 13});
  CHECK(r.has_duplicates);
  CHECK(r.duplicate_triangles == std::vector<index_t>{14, 15});
  CHECK_FALSE(r.is_valid_solid());
  CheckOptions tol;
  tol.area_tolerance = 0.6;  // every cube triangle has area 0.5
  CHECK(check_mesh(fixture::cube(), tol).degenerate_triangles.size() == 12);
}

TEST_CASE("check_mesh: reported lists are capped but counts are exact", "[mesh]") {
  Mesh m = fixture::sphere(1, 10, 20);
  m.triangles.resize(m.triangles.size() / 2);
  CheckOptions o;
  o.max_reported = 3;
  const MeshReport r = check_mesh(m, o);
  CHECK(r.boundary_edges.size() == 3);
  CHECK(r.num_boundary_edges == 20);
}

TEST_CASE("check_mesh: invalid input throws", "[mesh]") {
  Mesh m = fixture::cube();
  m.triangles[2][1] = 42;
  CHECK_GEOM_ERROR((void)check_mesh(m), InvalidArgument, "Mesh: triangle index out of range (triangles[2][1]=42 >= 8 vertices)");
  CheckOptions o;
  o.area_tolerance = -1;
  CHECK_GEOM_ERROR((void)check_mesh(fixture::cube(), o), InvalidArgument, "area_tolerance must be >= 0");
  const MeshReport e = check_mesh(Mesh{});
  CHECK_FALSE(e.closed);
  CHECK(e.components == 0);
}

// Speed is measured in bench/mesh (no timed tests); this checks the result
// on a large mesh.
TEST_CASE("check_mesh: a large mesh is checked correctly", "[mesh]") {
  const Mesh m = fixture::sphere(1.0, 250, 500);  // ~250k triangles
  CheckOptions o;
  o.self_intersections = false;
  const MeshReport r = check_mesh(m, o);
  CHECK(r.is_valid_solid());
  CHECK(r.num_triangles == 249000);
}
