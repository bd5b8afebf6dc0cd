#include <numbers>

#include <geom/curve/bezier_curve.hpp>
#include <geom/curve/bspline_curve.hpp>

#include "curve_test_util.hpp"
#include "support/test_support.hpp"

using namespace geom;
using curvetest::helix;

namespace {
BezierCurve rational_quarter() {
  const double w = std::sqrt(0.5);
  return BezierCurve({{1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {1, w, 1});
}
// Bernstein evaluation, independent of de Casteljau.
vec3 bernstein(const std::vector<vec3>& P, double t) {
  const int n = static_cast<int>(P.size()) - 1;
  vec3 s(0.0);
  double c = 1.0;
  for (int i = 0; i <= n; ++i) {
    s += c * std::pow(t, i) * std::pow(1 - t, n - i) * P[static_cast<std::size_t>(i)];
    c = c * (n - i) / (i + 1);
  }
  return s;
}
}  // namespace

TEST_CASE("BezierCurve: de Casteljau equals the Bernstein form, end points interpolate", "[curve]") {
  const int n = GENERATE(1, 2, 3, 5, 9, 12);
  const auto P = helix(n + 1);
  const BezierCurve c(P);
  CHECK(c.degree() == n);
  test::require_near(c.evaluate(0.0), P.front(), 1e-15);
  test::require_near(c.evaluate(1.0), P.back(), 1e-15);
  const auto ts = test::linspace(0, 1, 33);
  std::vector<vec3> out(ts.size());
  c.evaluate(ts, out);
  for (std::size_t i = 0; i < ts.size(); ++i) {
    test::require_near(c.evaluate(ts[i]), bernstein(P, ts[i]), 1e-12);
    test::require_near(out[i], c.evaluate(ts[i]), 1e-14);
  }
}

TEST_CASE("BezierCurve: systolic array legs are the halves", "[curve]") {
  const BezierCurve c(helix(5));
  const auto arr = c.de_casteljau(0.3);
  REQUIRE(arr.points.size() == 5);
  CHECK(arr.points[4].size() == 1);
  CHECK(arr.weights.empty());
  test::require_near(arr.points[4][0], c.evaluate(0.3), 1e-15);
  const auto [l, r] = c.subdivide(0.3);
  for (int k = 0; k < 5; ++k) {
    test::require_near(l.control_points()[static_cast<std::size_t>(k)], arr.points[static_cast<std::size_t>(k)][0], 1e-15);
    test::require_near(r.control_points()[static_cast<std::size_t>(k)], arr.points[static_cast<std::size_t>(4 - k)][static_cast<std::size_t>(k)], 1e-15);
  }
  for (double s : test::linspace(0, 1, 21)) {
    test::require_near(l.evaluate(s), c.evaluate(0.3 * s), 1e-14);
    test::require_near(r.evaluate(s), c.evaluate(0.3 + 0.7 * s), 1e-14);
  }
  const auto rq = rational_quarter().de_casteljau(0.5);
  CHECK(rq.weights.size() == 3);
  CHECK(glm::length(rq.points[2][0]) == Approx(1.0).margin(1e-15));
}

TEST_CASE("BezierCurve: split, segment, elevation, reverse keep the shape", "[curve]") {
  const BezierCurve c(helix(6), {1, 2, 0.5, 1, 3, 1});
  const auto pieces = c.split(4);
  REQUIRE(pieces.size() == 4);
  for (int k = 0; k < 4; ++k)
    for (double s : test::linspace(0, 1, 11))
      CHECK(curvetest::rel_err(pieces[static_cast<std::size_t>(k)].evaluate(s), c.evaluate((k + s) / 4)) < 1e-12);
  const auto seg = c.segment(0.2, 0.7);
  for (double s : test::linspace(0, 1, 11)) CHECK(curvetest::rel_err(seg.evaluate(s), c.evaluate(0.2 + 0.5 * s)) < 1e-12);
  const auto e = c.elevate_degree(3);
  CHECK(e.degree() == 8);
  const auto r = c.reverse();
  for (double t : test::linspace(0, 1, 23)) {
    CHECK(curvetest::rel_err(e.evaluate(t), c.evaluate(t)) < 1e-12);
    CHECK(curvetest::rel_err(r.evaluate(t), c.evaluate(1 - t)) < 1e-12);
  }
}

TEST_CASE("BezierCurve: affine invariance", "[curve]") {
  const BezierCurve c(helix(5), {1, 0.5, 2, 1, 0.7});
  mat4 m(1.0);
  m[0] = vec4(0.8, 0.3, -0.2, 0);
  m[1] = vec4(-0.1, 1.2, 0.4, 0);
  m[2] = vec4(0.2, 0.1, 0.9, 0);
  m[3] = vec4(1.5, -2, 3, 1);
  const auto tc = c.transform(m);
  for (double t : test::linspace(0, 1, 17)) test::require_near(tc.evaluate(t), vec3(m * vec4(c.evaluate(t), 1)), 1e-12);
}

TEST_CASE("BezierCurve: derivatives equal finite differences (rational too)", "[curve]") {
  const bool rational = GENERATE(false, true);
  const BezierCurve c = rational ? BezierCurve(helix(6), {1, 2, 0.5, 1, 3, 1}) : BezierCurve(helix(6));
  const double h = 1e-5;
  for (double t : {0.1, 0.4, 0.77}) {
    const auto d = c.derivatives(t, 3);
    const auto dp = c.derivatives(t + h, 2), dm = c.derivatives(t - h, 2);
    for (int k = 1; k <= 3; ++k) {
      const vec3 fd = (dp[static_cast<std::size_t>(k - 1)] - dm[static_cast<std::size_t>(k - 1)]) / (2 * h);
      CHECK(curvetest::rel_err(d[static_cast<std::size_t>(k)], fd) < 1e-6);
    }
  }
  // Hodograph of a polynomial curve.
  if (!rational) {
    const auto hc = c.derivative_curve();
    for (double t : {0.0, 0.3, 1.0}) test::require_near(hc.evaluate(t), c.derivatives(t, 1)[1], 1e-12);
  }
  // Batch derivatives match the scalar ones.
  const auto ts = test::linspace(0, 1, 9);
  std::vector<vec3> out(ts.size() * 3);
  c.derivatives(ts, 2, out);
  for (std::size_t i = 0; i < ts.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k) test::require_near(out[i * 3 + k], c.derivatives(ts[i], 2)[k], 1e-10);
}

TEST_CASE("BezierCurve: curvature and torsion", "[curve]") {
  // Rational quarter circle of radius 1: curvature 1, torsion 0.
  const auto q = rational_quarter();
  for (double t : {0.0, 0.3, 0.5, 1.0}) {
    CHECK(q.curvature(t) == Approx(1.0).epsilon(1e-12));
    CHECK(q.torsion(t) == Approx(0.0).margin(1e-12));
    CHECK(glm::length(q.tangent(t)) == Approx(1.0));
  }
  // Twisted cubic (t, t², t³): torsion 3 / (1 + 9t² + 9t⁴) (closed form).
  const BezierCurve tc({{0, 0, 0}, {1.0 / 3, 0, 0}, {2.0 / 3, 1.0 / 3, 0}, {1, 1, 1}});
  for (double t : {0.0, 0.5, 1.0}) CHECK(tc.torsion(t) == Approx(3.0 / (1 + 9 * t * t + 9 * t * t * t * t)));
  // Curvature of a parabola y = x² at 0 is 2.
  const BezierCurve par({{-1, 1, 0}, {0, -1, 0}, {1, 1, 0}});
  CHECK(par.curvature(0.5) == Approx(2.0));
}

TEST_CASE("BezierCurve: tight bounding box", "[curve]") {
  // Arch: control hull reaches y = 2 but the curve only y = 1.
  const BezierCurve c({{0, 0, 0}, {1, 2, 0}, {2, 0, 0}});
  const Box3 b = c.bounding_box();
  CHECK(b.max.y == Approx(1.0).epsilon(1e-14));
  CHECK(b.min.x == 0.0);
  CHECK(b.max.x == 2.0);
  // Rational quarter circle: box is exactly [0,1]².
  const Box3 q = rational_quarter().bounding_box();
  CHECK(q.max.x == Approx(1.0));
  CHECK(q.max.y == Approx(1.0));
  // Every sampled point lies in the box; the box is touched by samples.
  const BezierCurve h(helix(7), {1, 2, 1, 0.5, 1, 3, 1});
  const Box3 hb = h.bounding_box();
  Box3 sampled;
  for (double t : test::linspace(0, 1, 2001)) {
    CHECK(hb.padded(1e-12).contains(h.evaluate(t)));
    sampled.expand(h.evaluate(t));
  }
  CHECK(glm::length(sampled.min - hb.min) < 1e-5);
  CHECK(glm::length(sampled.max - hb.max) < 1e-5);
}

TEST_CASE("BezierCurve: plane and line intersections, tangency", "[curve]") {
  // Cubic crossing y = 0 three times: (t - 0.2)(t - 0.5)(t - 0.9) scaled.
  std::vector<vec3> P;
  {
    // Bernstein coefficients of f(t) = (t-0.2)(t-0.5)(t-0.9) on [0,1]: f = t³ - 1.6t² + 0.73t - 0.09.
    const double a0 = -0.09, a1 = 0.73, a2 = -1.6, a3 = 1.0;
    const double b0 = a0, b1 = a0 + a1 / 3, b2 = a0 + 2 * a1 / 3 + a2 / 3, b3 = a0 + a1 + a2 + a3;
    P = {{0, b0, 0}, {1.0 / 3, b1, 0}, {2.0 / 3, b2, 0}, {1, b3, 0}};
  }
  const BezierCurve c(P);
  const auto hits = c.intersect_plane({0, 0, 0}, {0, 1, 0});
  REQUIRE(hits.size() == 3);
  CHECK(hits[0].t == Approx(0.2).margin(1e-14));
  CHECK(hits[1].t == Approx(0.5).margin(1e-14));
  CHECK(hits[2].t == Approx(0.9).margin(1e-14));
  const auto lh = c.intersect_line({0, 0}, {2, 0});
  REQUIRE(lh.size() == 3);
  CHECK(lh[1].point.x == Approx(0.5).margin(1e-14));
  // Tangency: the parabola y = (2t-1)² touches y = 0 once at t = 0.5.
  const BezierCurve par({{0, 1, 0}, {0.5, -1, 0}, {1, 1, 0}});
  const auto th = par.intersect_plane({0, 0, 0}, {0, 1, 0});
  REQUIRE(th.size() == 1);
  CHECK(th[0].t == Approx(0.5).margin(1e-7));
  // No hit.
  CHECK(par.intersect_plane({0, -1, 0}, {0, 1, 0}).empty());
  // Rational circle quarter against x = y: at 45 degrees.
  const auto qh = rational_quarter().intersect_plane({0, 0, 0}, {1, -1, 0});
  REQUIRE(qh.size() == 1);
  CHECK(qh[0].point.x == Approx(std::sqrt(0.5)).epsilon(1e-14));
}

TEST_CASE("BezierCurve: closest point, length, polyline", "[curve]") {
  const auto q = rational_quarter();
  const auto cp = q.closest_point({2, 2, 0});
  CHECK(cp.point.x == Approx(std::sqrt(0.5)).epsilon(1e-12));
  CHECK(cp.distance == Approx(2 * std::sqrt(2.0) - 1).epsilon(1e-12));
  CHECK(q.closest_point({3, -1, 0}).t == 0.0);
  CHECK(q.length() == Approx(std::numbers::pi / 2).epsilon(1e-13));
  // Straight segment.
  const BezierCurve line({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}});
  CHECK(line.length(0.0, 0.5) == Approx(std::sqrt(3.0)).epsilon(1e-13));
  for (double tol : {1e-2, 1e-4}) {
    const auto pl = q.polyline(tol);
    CHECK(pl.points.size() == pl.params.size());
    CHECK(pl.params.front() == 0.0);
    CHECK(pl.params.back() == 1.0);
    for (std::size_t i = 0; i + 1 < pl.points.size(); ++i) {
      const double tm = 0.5 * (pl.params[i] + pl.params[i + 1]);
      // Distance from the chord midpoint region to the curve point at the middle parameter.
      const vec3 mid = q.evaluate(tm);
      const vec3 a = pl.points[i], b = pl.points[i + 1];
      const double s = glm::clamp(glm::dot(mid - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
      CHECK(glm::length(mid - (a + s * (b - a))) <= tol);
    }
  }
}

TEST_CASE("BezierCurve: invalid input", "[curve]") {
  CHECK_GEOM_ERROR(BezierCurve({}), InvalidArgument, "BezierCurve: need at least 1 control point (got 0)");
  CHECK_GEOM_ERROR(BezierCurve({{0, 0, 0}, {NAN, 0, 0}}), InvalidArgument,
                   "BezierCurve: control_points must be finite (control_points[1]=(nan, 0, 0))");
  CHECK_GEOM_ERROR(BezierCurve({{0, 0, 0}, {1, 0, 0}}, {1}), InvalidArgument,
                   "need one weight per control point (control points=2, weights=1)");
  CHECK_GEOM_ERROR(BezierCurve({{0, 0, 0}, {1, 0, 0}}, {1, -2}), InvalidArgument,
                   "weights must be positive and finite (weights[1]=-2)");
  const BezierCurve c(helix(4));
  CHECK_GEOM_ERROR(c.evaluate(1.5), DomainError, "BezierCurve::evaluate: t=1.5 outside the domain [0, 1]");
  std::vector<double> ts = {0.5, 2.0};
  std::vector<vec3> out(2), bad(1);
  CHECK_GEOM_ERROR(c.evaluate(ts, out), DomainError, "t=2 outside the domain [0, 1]");
  CHECK_GEOM_ERROR(c.evaluate(ts, bad), InvalidArgument, "out.size() must equal ts.size() (ts=2, out=1)");
  CHECK_GEOM_ERROR(c.derivatives(0.5, -1), InvalidArgument, "order must be in [0, 1024] (order=-1)");
  CHECK_GEOM_ERROR(c.derivatives(0.5, 1000000000), InvalidArgument, "order must be in [0, 1024] (order=1000000000)");
  CHECK(c.derivatives(0.5, 1024).size() == 1025);
  CHECK_GEOM_ERROR(c.derivatives(ts, 1, out), InvalidArgument, "out.size() must equal ts.size()*(order+1)");
  CHECK_GEOM_ERROR(c.subdivide(1.0), DomainError, "subdivide: t must satisfy 0 < t < 1 (t=1)");
  CHECK_GEOM_ERROR(c.segment(0.5, 0.2), DomainError, "need 0 <= a < b <= 1 (a=0.5, b=0.2)");
  CHECK_GEOM_ERROR(c.split(0), InvalidArgument, "pieces must be >= 1 (pieces=0)");
  CHECK_GEOM_ERROR(c.elevate_degree(-1), InvalidArgument, "times must be >= 0 (times=-1)");
  CHECK_GEOM_ERROR(rational_quarter().derivative_curve(), Unsupported, "derivative of a rational curve");
  CHECK_GEOM_ERROR(BezierCurve({{1, 2, 3}}).derivative_curve(), Unsupported, "needs degree >= 1 (degree=0)");
  CHECK_GEOM_ERROR(c.intersect_plane({0, 0, 0}, {0, 0, 0}), InvalidArgument, "normal must be non-zero and finite");
  CHECK_GEOM_ERROR(c.intersect_line({0, 0}, {0, 0}), InvalidArgument, "direction must be non-zero");
  CHECK_GEOM_ERROR(c.length(0.0, 2.0), DomainError, "need 0 <= a <= b <= 1 (a=0, b=2)");
  CHECK_GEOM_ERROR(c.length(0.0, 1.0, 0.0), InvalidArgument, "tol must be > 0 (tol=0)");
  CHECK_GEOM_ERROR(c.polyline(-1), InvalidArgument, "tolerance must be > 0 (tolerance=-1)");
}
