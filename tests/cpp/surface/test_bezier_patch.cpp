#include <geom/surface/bezier_patch.hpp>
#include <geom/surface/bspline_surface.hpp>

#include "support/test_support.hpp"
#include "surface_test_util.hpp"

using namespace geom;
using surftest::rel_err;

namespace {
BezierPatch sample_patch(bool rational) {
  const auto g = surftest::wavy_grid(4, 3);
  return BezierPatch(g, 4, 3, rational ? surftest::some_weights(g.size()) : std::vector<double>{});
}
}  // namespace

TEST_CASE("BezierPatch: corners, nested order, boundary curves", "[surface]") {
  const bool rational = GENERATE(false, true);
  const auto p = sample_patch(rational);
  CHECK(p.degree_u() == 3);
  CHECK(p.degree_v() == 2);
  test::require_near(p.evaluate(0, 0), p.control_point(0, 0), 1e-14);
  test::require_near(p.evaluate(1, 0), p.control_point(3, 0), 1e-14);
  test::require_near(p.evaluate(0, 1), p.control_point(0, 2), 1e-14);
  test::require_near(p.evaluate(1, 1), p.control_point(3, 2), 1e-14);
  for (double u : test::linspace(0, 1, 9))
    for (double v : test::linspace(0, 1, 7)) {
      CHECK(rel_err(p.evaluate(u, v), p.evaluate_columns_first(u, v)) < 1e-14);
      CHECK(rel_err(p.iso_curve_u(v).evaluate(u), p.evaluate(u, v)) < 1e-14);
      CHECK(rel_err(p.iso_curve_v(u).evaluate(v), p.evaluate(u, v)) < 1e-14);
    }
  // Boundary curves are the curves of the boundary control rows.
  const auto b0 = p.boundary(0), b3 = p.boundary(3);
  for (int i = 0; i < 4; ++i) test::require_near(b0.control_points()[static_cast<std::size_t>(i)], p.control_point(i, 0), 1e-14);
  for (int j = 0; j < 3; ++j) test::require_near(b3.control_points()[static_cast<std::size_t>(j)], p.control_point(0, j), 1e-14);
  for (double t : test::linspace(0, 1, 11)) {
    test::require_near(p.boundary(1).evaluate(t), p.evaluate(1, t), 1e-13);
    test::require_near(p.boundary(2).evaluate(t), p.evaluate(t, 1), 1e-13);
  }
}

TEST_CASE("BezierPatch: convex hull, affine invariance, subdivision, elevation", "[surface]") {
  const bool rational = GENERATE(false, true);
  const auto p = sample_patch(rational);
  const Box3 box = p.bounding_box();
  mat4 m(1.0);
  m[0] = vec4(0.9, 0.2, 0.1, 0);
  m[1] = vec4(-0.3, 1.1, 0.0, 0);
  m[2] = vec4(0.1, 0.4, 0.8, 0);
  m[3] = vec4(2, -1, 0.5, 1);
  const auto tp = p.transform(m);
  const auto quads = p.subdivide(0.3, 0.6);
  const auto [lo, hi] = p.split_u(0.3);
  const auto e = p.elevate_degree(1, 2);
  CHECK(e.degree_u() == 4);
  CHECK(e.degree_v() == 4);
  for (double u : test::linspace(0, 1, 11))
    for (double v : test::linspace(0, 1, 11)) {
      const vec3 s = p.evaluate(u, v);
      CHECK(box.padded(1e-12).contains(s));
      test::require_near(tp.evaluate(u, v), vec3(m * vec4(s, 1)), 1e-12);
      CHECK(rel_err(e.evaluate(u, v), s) < 1e-13);
      CHECK(rel_err(quads[0].evaluate(u, v), p.evaluate(0.3 * u, 0.6 * v)) < 1e-13);
      CHECK(rel_err(quads[1].evaluate(u, v), p.evaluate(0.3 + 0.7 * u, 0.6 * v)) < 1e-13);
      CHECK(rel_err(quads[2].evaluate(u, v), p.evaluate(0.3 * u, 0.6 + 0.4 * v)) < 1e-13);
      CHECK(rel_err(quads[3].evaluate(u, v), p.evaluate(0.3 + 0.7 * u, 0.6 + 0.4 * v)) < 1e-13);
      CHECK(rel_err(hi.evaluate(u, v), p.evaluate(0.3 + 0.7 * u, v)) < 1e-13);
    }
  // The four sub-patches share the corner S(0.3, 0.6).
  const vec3 c = p.evaluate(0.3, 0.6);
  test::require_near(quads[0].control_point(3, 2), c, 1e-13);
  test::require_near(quads[1].control_point(0, 2), c, 1e-13);
  test::require_near(quads[2].control_point(3, 0), c, 1e-13);
  test::require_near(quads[3].control_point(0, 0), c, 1e-13);
}

TEST_CASE("BezierPatch: derivatives, normals, flatness", "[surface]") {
  const auto p = sample_patch(true);
  const double h = 1e-6;
  for (double u : {0.2, 0.5, 0.8})
    for (double v : {0.3, 0.7}) {
      const auto d = p.derivatives(u, v, 2);  // [k*3 + l]
      const vec3 fu = (p.evaluate(u + h, v) - p.evaluate(u - h, v)) / (2 * h);
      const vec3 fv = (p.evaluate(u, v + h) - p.evaluate(u, v - h)) / (2 * h);
      CHECK(rel_err(d[3], fu) < 1e-7);
      CHECK(rel_err(d[1], fv) < 1e-7);
      const vec3 n = p.normal(u, v);
      CHECK(glm::length(n) == Approx(1.0).epsilon(1e-14));
      CHECK(std::fabs(glm::dot(n, d[3])) < 1e-12 * glm::length(d[3]));
      CHECK(std::fabs(glm::dot(n, d[1])) < 1e-12 * glm::length(d[1]));
    }
  // A bilinear patch is flat in this measure; a wavy one is not.
  const BezierPatch bl({{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1, 1}}, 2, 2);
  CHECK(bl.flatness() == Approx(0.0).margin(1e-15));
  CHECK(sample_patch(false).flatness() > 0.1);
  // Degenerate corner: the edge u = 0 collapsed to a point (a triangle-like
  // patch). The normal there is the limit of the interior normals.
  std::vector<vec3> g = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {1, -1, 0}, {1, 0, 0.2}, {1, 1, 0}, {2, -2, 0}, {2, 0, 0.4}, {2, 2, 0}};
  const BezierPatch tri(g, 3, 3);
  const vec3 n0 = tri.normal(0.0, 0.5);
  CHECK(glm::length(n0) == Approx(1.0));
  const vec3 ni = tri.normal(1e-4, 0.5);
  CHECK(glm::dot(n0, ni) > 0.999);
}

TEST_CASE("BezierPatch: curvature of a saddle and a cylinder", "[surface]") {
  // z = x y as a bilinear patch on [-1,1]²: K = -1 / (1 + x² + y²)², H = -xy/(1+x²+y²)^{3/2}.
  const BezierPatch s({{-1, -1, 1}, {-1, 1, -1}, {1, -1, -1}, {1, 1, 1}}, 2, 2);
  const auto c = s.curvature(0.5, 0.5);
  CHECK(c.gaussian == Approx(-1.0).epsilon(1e-12));
  CHECK(c.mean == Approx(0.0).margin(1e-12));
  CHECK(c.k1 == Approx(1.0).epsilon(1e-12));
  CHECK(c.k2 == Approx(-1.0).epsilon(1e-12));
  const auto c2 = s.curvature(0.75, 0.25);  // x = 0.5, y = -0.5
  CHECK(c2.gaussian == Approx(-1.0 / std::pow(1.5, 2)).epsilon(1e-12));
  CHECK(c2.mean == Approx(0.25 / std::pow(1.5, 1.5)).epsilon(1e-12));
  CHECK(std::fabs(glm::dot(c2.dir1, c2.dir2)) < 1e-12);
}

TEST_CASE("BezierPatch: invalid input", "[surface]") {
  CHECK_GEOM_ERROR(BezierPatch({{0, 0, 0}, {1, 0, 0}}, 1, 2), InvalidArgument,
                   "BezierPatch: need at least 2x2 control points (rows_u=1, cols_v=2)");
  CHECK_GEOM_ERROR(BezierPatch({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, 2, 2), InvalidArgument,
                   "the grid must have rows_u*cols_v points (rows_u=2, cols_v=2, points=3)");
  CHECK_GEOM_ERROR(BezierPatch({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, NAN}}, 2, 2), InvalidArgument,
                   "control_grid must be finite (control_grid[3]=(1, 1, nan))");
  CHECK_GEOM_ERROR(BezierPatch({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}, 2, 2, {1, 1, 1, 0}), InvalidArgument,
                   "weights must be positive and finite (weights[3]=0)");
  const auto p = sample_patch(false);
  CHECK_GEOM_ERROR(p.evaluate(1.2, 0.5), DomainError, "BezierPatch::evaluate: (u, v)=(1.2, 0.5) outside the domain [0, 1]x[0, 1]");
  CHECK_GEOM_ERROR(p.subdivide(0.5, 1.0), DomainError, "subdivide: need 0 < u < 1 and 0 < v < 1 (u=0.5, v=1)");
  CHECK_GEOM_ERROR(p.split_u(0.0), DomainError, "split_u: u must satisfy 0 < u < 1 (u=0)");
  CHECK_GEOM_ERROR(p.split_v(1.5), DomainError, "split_v: v must satisfy 0 < v < 1 (v=1.5)");
  CHECK_GEOM_ERROR(p.elevate_degree(-1, 0), InvalidArgument, "times must be >= 0 (times_u=-1, times_v=0)");
  CHECK_GEOM_ERROR(p.boundary(4), InvalidArgument, "boundary: side must be 0, 1, 2 or 3 (side=4)");
  CHECK_GEOM_ERROR(p.derivatives(0.5, 0.5, -1), InvalidArgument, "order must be in [0, 1024] (order=-1)");
}
