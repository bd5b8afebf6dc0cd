#include <numbers>

#include <geom/mesh/check.hpp>
#include <geom/surface/tessellate.hpp>

#include "support/test_support.hpp"
#include "surface_test_util.hpp"

using namespace geom;
constexpr double kPi = std::numbers::pi;

namespace {
// Largest distance of triangle centroids and edge midpoints to the surface,
// with an analytic distance function.
template <class Dist>
double chord_error(const Mesh& m, Dist&& dist) {
  double e = 0.0;
  for (const auto& t : m.triangles) {
    const vec3 a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
    for (const vec3& p : {(a + b + c) / 3.0, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a)}) e = std::max(e, dist(p));
  }
  return e;
}
CheckOptions fast() {
  CheckOptions o;
  o.self_intersections = true;
  return o;
}
}  // namespace

TEST_CASE("tessellate: sphere is closed, manifold, outward; chord error and volume", "[surface]") {
  const double r = 1.5;
  const auto s = surftest::sphere({0, 0, 0}, r);
  double prev_err = 1e9;
  for (double tol : {1e-2, 1e-3, 3e-4}) {
    TessellationOptions o;
    o.tolerance = tol;
    const Mesh m = tessellate(s, o);
    INFO("tol = " << tol << ", triangles = " << m.num_triangles());
    REQUIRE(m.has_normals());
    REQUIRE(m.has_uvs());
    const auto rep = check_mesh(m, fast());
    INFO(rep.summary());
    CHECK(rep.is_valid_solid());
    CHECK(rep.genus == 0);
    const double err = chord_error(m, [&](const vec3& p) { return std::fabs(glm::length(p) - r); });
    CHECK(err <= tol);
    CHECK(err < prev_err);
    prev_err = err;
    // Volume converges to 4/3 π r³ (the inscribed polyhedron is within the chord error).
    const double V = 4.0 / 3.0 * kPi * r * r * r;
    CHECK(std::fabs(rep.volume - V) <= 4 * kPi * r * r * tol);
    for (std::size_t i = 0; i < m.num_vertices(); ++i) {
      CHECK(std::fabs(glm::length(m.positions[i]) - r) < 1e-13);
      CHECK(glm::dot(m.normals[i], m.positions[i] / r) == Approx(1.0).epsilon(1e-6));
    }
  }
}

TEST_CASE("tessellate: torus is closed with genus 1; angle tolerance refines", "[surface]") {
  const auto s = surftest::torus(2.0, 0.5);
  TessellationOptions o;
  o.tolerance = 1e-3;
  const Mesh m = tessellate(s, o);
  const auto rep = check_mesh(m, fast());
  INFO(rep.summary());
  CHECK(rep.is_valid_solid());
  CHECK(rep.genus == 1);
  const auto dist = [](const vec3& p) { return std::fabs(std::hypot(std::hypot(p.x, p.y) - 2.0, p.z) - 0.5); };
  CHECK(chord_error(m, dist) <= 1e-3);
  CHECK(rep.volume == Approx(2 * kPi * kPi * 2.0 * 0.25).epsilon(2e-3));
  o.angle = 0.05;
  const Mesh fine = tessellate(s, o);
  CHECK(fine.num_triangles() > m.num_triangles());
  CHECK(check_mesh(fine, fast()).is_valid_solid());
}

TEST_CASE("tessellate: no cracks across the patches of one B-spline surface", "[surface]") {
  // A wavy open surface with many spans, refined unevenly (hanging vertices).
  const auto g = surftest::wavy_grid(9, 7);
  const BSplineSurface s(g, 9, 7, 3, 3);
  TessellationOptions o;
  o.tolerance = 2e-3;
  const Mesh m = tessellate(s, o);
  const auto rep = check_mesh(m, fast());
  INFO(rep.summary());
  CHECK(rep.edge_manifold);
  CHECK(rep.vertex_manifold);
  CHECK(rep.oriented);
  CHECK_FALSE(rep.has_degenerate);
  CHECK_FALSE(rep.self_intersecting);
  CHECK(rep.components == 1);
  CHECK(rep.genus == 0);
  // Every boundary edge lies on the boundary of the domain (no interior cracks).
  REQUIRE(rep.num_boundary_edges == rep.boundary_edges.size());
  for (const auto& e : rep.boundary_edges) {
    const vec2 a = m.uvs[e[0]], b = m.uvs[e[1]];
    const bool on = (a.x == 0 && b.x == 0) || (a.x == 1 && b.x == 1) || (a.y == 0 && b.y == 0) || (a.y == 1 && b.y == 1);
    CHECK(on);
  }
  // Chord error against the true surface at the parametric midpoints.
  double err = 0.0;
  for (std::size_t k = 0; k < m.num_triangles(); k += 5) {  // a sample keeps the test fast
    const auto& t = m.triangles[k];
    const vec3 c = (m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0;
    err = std::max(err, s.closest_point(c).distance);
  }
  CHECK(err <= o.tolerance);
  // A Bezier patch tessellates the same way.
  const auto pm = tessellate(s.to_bezier()[1][1], o);
  CHECK(check_mesh(pm, fast()).oriented);
}

TEST_CASE("tessellate_uniform: closed sphere, welded seam and poles", "[surface]") {
  const auto s = surftest::sphere({1, 2, 3}, 1.0);
  const Mesh m = tessellate_uniform(s, 33, 17);
  const auto rep = check_mesh(m, fast());
  INFO(rep.summary());
  CHECK(rep.is_valid_solid());
  CHECK(m.num_vertices() == 32 * 15 + 2);
  CHECK(m.num_triangles() == 2 * 32 * 14 + 2 * 32);
}

TEST_CASE("tessellate: invalid options", "[surface]") {
  const auto s = surftest::sphere({0, 0, 0}, 1.0);
  TessellationOptions o;
  o.tolerance = 0;
  CHECK_GEOM_ERROR(tessellate(s, o), InvalidArgument, "tessellate: tolerance must be positive and finite (tolerance=0)");
  o.tolerance = 1e-3;
  o.angle = -1.0;
  CHECK_GEOM_ERROR(tessellate(s, o), InvalidArgument, "tessellate: angle must be positive (angle=-1)");
  o.angle.reset();
  o.max_depth = 25;
  CHECK_GEOM_ERROR(tessellate(s, o), InvalidArgument, "tessellate: max_depth must be in [0, 20] (max_depth=25)");
  CHECK_GEOM_ERROR(tessellate_uniform(s, 1, 5), InvalidArgument,
                   "tessellate_uniform: need at least 2 samples per direction (samples_u=1, samples_v=5)");
  CHECK_GEOM_ERROR(tessellate_uniform(s, 100000, 100000), InvalidArgument,
                   "samples_u * samples_v must be at most 2^26 = 67108864 (samples_u=100000, samples_v=100000)");
}
