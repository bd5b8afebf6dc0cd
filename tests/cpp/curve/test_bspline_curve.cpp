#include <algorithm>
#include <numbers>

#include <geom/curve/basis.hpp>
#include <geom/curve/bspline_curve.hpp>

#include "curve_test_util.hpp"
#include "support/test_support.hpp"

using namespace geom;
using curvetest::helix;
using curvetest::rel_err;

namespace {
std::vector<double> weights(std::size_t n) {
  std::vector<double> w(n);
  for (std::size_t i = 0; i < n; ++i) w[i] = 0.5 + 0.37 * static_cast<double>((i * 7) % 5);
  return w;
}
BSplineCurve sample_curve(int p, bool rational) {
  const auto P = helix(p + 6);
  std::vector<double> U;
  for (int i = 0; i <= p; ++i) U.push_back(0.0);
  std::vector<double> in = {0.15, 0.3, 0.3, 0.55, 0.9};
  U.insert(U.end(), in.begin(), in.end());
  for (int i = 0; i <= p; ++i) U.push_back(1.0);
  return BSplineCurve(P, U, p, rational ? weights(P.size()) : std::vector<double>{});
}
void require_same_shape(const BSplineCurve& a, const BSplineCurve& b, double tol = 1e-12) {
  const Interval d = b.domain();
  for (double t : test::linspace(d.lo, d.hi, 101)) {
    INFO("t = " << t);
    CHECK(rel_err(a.evaluate(t), b.evaluate(t)) < tol);
  }
}
}  // namespace

TEST_CASE("BSplineCurve: clamped end points and the de Boor / batch agreement", "[curve]") {
  const int p = GENERATE(1, 2, 3, 4, 5, 7);
  const bool rational = GENERATE(false, true);
  const auto c = sample_curve(p, rational);
  test::require_near(c.evaluate(0.0), c.control_points().front(), 1e-14);
  test::require_near(c.evaluate(1.0), c.control_points().back(), 1e-14);
  // Batch (sorted and shuffled) equals scalar de Boor.
  auto ts = test::linspace(0, 1, 301);
  std::vector<vec3> out(ts.size());
  c.evaluate(ts, out);
  for (std::size_t i = 0; i < ts.size(); ++i) CHECK(rel_err(out[i], c.evaluate(ts[i])) < 1e-14);
  std::shuffle(ts.begin(), ts.end(), test::rng());
  c.evaluate(ts, out, Threads::Single);
  for (std::size_t i = 0; i < ts.size(); ++i) CHECK(rel_err(out[i], c.evaluate(ts[i])) < 1e-14);
  // Evaluation through the exposed basis functions.
  for (double t : {0.0, 0.2, 0.3, 0.61, 1.0}) {
    const int s = find_span(p, c.knots(), t);
    const auto N = basis_functions(p, c.knots(), t);
    vec4 acc(0.0);
    for (int j = 0; j <= p; ++j) {
      const auto i = static_cast<std::size_t>(s - p + j);
      const double w = rational ? c.weights()[i] : 1.0;
      acc += N[static_cast<std::size_t>(j)] * vec4(c.control_points()[i] * w, w);
    }
    CHECK(rel_err(vec3(acc) / acc.w, c.evaluate(t)) < 1e-14);
  }
}

TEST_CASE("BSplineCurve: large batch (parallel chunks) equals scalar", "[curve]") {
  const BSplineCurve c(helix(200), 3);
  std::vector<double> ts(100000);
  for (std::size_t i = 0; i < ts.size(); ++i) ts[i] = static_cast<double>((i * 7919) % ts.size()) / (ts.size() - 1);
  std::vector<vec3> out(ts.size()), d(ts.size());
  c.evaluate(ts, out);
  c.evaluate_derivative(ts, 1, d);
  for (std::size_t i = 0; i < ts.size(); i += 997) {
    CHECK(rel_err(out[i], c.evaluate(ts[i])) < 1e-14);
    CHECK(rel_err(d[i], c.derivatives(ts[i], 1)[1]) < 1e-12);
  }
}

TEST_CASE("BSplineCurve: de Casteljau equals de Boor on a single segment", "[curve]") {
  const int p = GENERATE(2, 3, 6);
  const auto P = helix(p + 1);
  const auto w = weights(P.size());
  const BSplineCurve s(P, p, KnotStyle::Clamped, w);
  const BezierCurve b(P, w);
  for (double t : test::linspace(0, 1, 41)) CHECK(rel_err(s.evaluate(t), b.evaluate(t)) < 1e-14);
  const auto segs = s.to_bezier();
  REQUIRE(segs.size() == 1);
  for (std::size_t i = 0; i < P.size(); ++i) test::require_near(segs[0].control_points()[i], P[i], 1e-14);
}

TEST_CASE("BSplineCurve: derivatives equal finite differences", "[curve]") {
  const int p = GENERATE(2, 3, 5);
  const bool rational = GENERATE(false, true);
  const auto c = sample_curve(p, rational);
  const double h = 1e-6;
  for (double t : {0.05, 0.2, 0.42, 0.8}) {
    const auto d = c.derivatives(t, 3);
    test::require_near(d[0], c.evaluate(t), 1e-13);
    const auto dp = c.derivatives(t + h, 2), dm = c.derivatives(t - h, 2);
    for (int k = 1; k <= std::min(3, p); ++k) {
      const vec3 fd = (dp[static_cast<std::size_t>(k - 1)] - dm[static_cast<std::size_t>(k - 1)]) / (2 * h);
      INFO("t=" << t << " k=" << k);
      CHECK(rel_err(d[static_cast<std::size_t>(k)], fd) < 1e-5);
    }
  }
  // Batch forms agree with the scalar form.
  const auto ts = test::linspace(0, 1, 51);
  std::vector<vec3> all(ts.size() * 3), d1(ts.size()), d2(ts.size());
  c.derivatives(ts, 2, all);
  c.evaluate_derivative(ts, 1, d1);
  c.evaluate_derivative(ts, 2, d2);
  for (std::size_t i = 0; i < ts.size(); ++i) {
    const auto d = c.derivatives(ts[i], 2);
    for (std::size_t k = 0; k < 3; ++k) CHECK(rel_err(all[i * 3 + k], d[k]) < 1e-12);
    CHECK(rel_err(d1[i], d[1]) < 1e-12);
    CHECK(rel_err(d2[i], d[2]) < 1e-12);
  }
  if (!rational) {
    const auto dc = c.derivative_curve();
    CHECK(dc.degree() == p - 1);
    for (double t : ts) CHECK(rel_err(dc.evaluate(t), c.derivatives(t, 1)[1]) < 1e-12);
  }
}

TEST_CASE("BSplineCurve: knot insertion, refinement, split, elevation keep the shape", "[curve]") {
  const int p = GENERATE(1, 2, 3, 5);
  const bool rational = GENERATE(false, true);
  const auto c = sample_curve(p, rational);
  const auto r = c.insert_knot(0.37, std::min(2, p));
  CHECK(r.control_points().size() == c.control_points().size() + static_cast<std::size_t>(std::min(2, p)));
  CHECK(knot_multiplicity(r.knots(), 0.37) == std::min(2, p));
  require_same_shape(r, c);
  const std::vector<double> X = {0.01, 0.2, 0.2, 0.5, 0.77, 0.99};
  const auto f = c.refine_knots(std::vector<double>(X.begin(), X.begin() + (p >= 2 ? 6 : 1)));
  require_same_shape(f, c);
  const auto [a, b] = c.split(0.42);
  CHECK(a.domain() == Interval(0.0, 0.42));
  CHECK(b.domain() == Interval(0.42, 1.0));
  for (double t : test::linspace(0, 0.42, 31)) CHECK(rel_err(a.evaluate(t), c.evaluate(t)) < 1e-12);
  for (double t : test::linspace(0.42, 1, 31)) CHECK(rel_err(b.evaluate(t), c.evaluate(t)) < 1e-12);
  const auto e = c.elevate_degree(2);
  CHECK(e.degree() == p + 2);
  require_same_shape(e, c, 1e-11);
  // Continuity is kept: simple interior knots of c appear with multiplicity 1 + 2.
  CHECK(knot_multiplicity(e.knots(), 0.15) == 3);
  CHECK(knot_multiplicity(e.knots(), 0.3) == std::min(2, p + 1) + 2);
  // Bezier segments reproduce the curve piecewise.
  const auto segs = c.to_bezier();
  const std::vector<double> br = {0, 0.15, 0.3, 0.55, 0.9, 1};
  REQUIRE(segs.size() == 5);
  for (std::size_t k = 0; k < segs.size(); ++k)
    for (double s : test::linspace(0, 1, 9)) {
      // At a break (multiplicity p+1) the curve is right-continuous.
      if (s == 1.0 && knot_multiplicity(c.knots(), br[k + 1]) == p + 1) continue;
      CHECK(rel_err(segs[k].evaluate(s), c.evaluate(br[k] + s * (br[k + 1] - br[k]))) < 1e-12);
    }
}

TEST_CASE("BSplineCurve: knot removal within a tolerance", "[curve]") {
  const auto c = sample_curve(3, true);
  const auto r = c.insert_knot(0.4, 2);
  const auto back = r.remove_knot(0.4, 2, 1e-10);
  CHECK(back.removed == 2);
  CHECK(back.curve.control_points().size() == c.control_points().size());
  require_same_shape(back.curve, c, 1e-10);
  // An original knot cannot be removed without moving the curve.
  const auto keep = c.remove_knot(0.55, 1, 1e-9);
  CHECK(keep.removed == 0);
  CHECK(keep.curve.knots() == c.knots());
  const auto forced = c.remove_knot(0.55, 1, 1e3);
  CHECK(forced.removed == 1);
  CHECK(forced.curve.knots().size() == c.knots().size() - 1);
}

TEST_CASE("BSplineCurve: unclamped uniform and explicit knots", "[curve]") {
  const BSplineCurve u(helix(8), 3, KnotStyle::Uniform);
  CHECK(u.domain() == Interval(3.0, 8.0));
  const auto cl = u.clamped();
  CHECK(cl.domain() == u.domain());
  CHECK(knot_multiplicity(cl.knots(), 3.0) == 4);
  require_same_shape(cl, u);
  require_same_shape(u.elevate_degree(1), u, 1e-11);
  const auto [a, b] = u.split(5.5);
  for (double t : test::linspace(3, 5.5, 11)) CHECK(rel_err(a.evaluate(t), u.evaluate(t)) < 1e-12);
  CHECK(u.to_bezier().size() == 5);
  CHECK_GEOM_ERROR(u.evaluate(2.0), DomainError, "BSplineCurve::evaluate: t=2 outside the domain [3, 8]");
}

TEST_CASE("BSplineCurve: periodic curves are closed and smooth", "[curve]") {
  const int p = GENERATE(2, 3);
  std::vector<vec3> P;
  for (int i = 0; i < 7; ++i) P.emplace_back(std::cos(i * 0.9), std::sin(i * 0.9), 0.1 * (i % 3));
  const auto c = BSplineCurve::periodic(P, p);
  CHECK(c.is_periodic());
  CHECK(c.control_points().size() == 7 + static_cast<std::size_t>(p));
  CHECK(c.domain() == Interval(0.0, 1.0));
  const auto d0 = c.derivatives(0.0, p - 1), d1 = c.derivatives(1.0, p - 1);
  for (int k = 0; k < p; ++k) CHECK(rel_err(d0[static_cast<std::size_t>(k)], d1[static_cast<std::size_t>(k)]) < 1e-12);
  // Wrapping: t and t + 1 give the same point.
  test::require_near(c.evaluate(1.3), c.evaluate(0.3), 1e-14);
  test::require_near(c.evaluate(-0.25), c.evaluate(0.75), 1e-14);
  std::vector<double> ts = {-0.25, 0.75, 2.1};
  std::vector<vec3> out(3);
  c.evaluate(ts, out);
  test::require_near(out[0], out[1], 1e-14);
  // Edits keep the shape on the domain.
  require_same_shape(c.insert_knot(0.5), c);
  require_same_shape(c.elevate_degree(), c, 1e-11);
  require_same_shape(c.clamped(), c);
  CHECK(c.reverse().is_periodic());
  // Non-uniform breakpoints.
  const auto nu = BSplineCurve::periodic(P, p, {0, 1, 1.5, 3, 4, 4.2, 5, 6});
  CHECK(nu.domain() == Interval(0.0, 6.0));
  const auto n0 = nu.derivatives(0.0, 1), n1 = nu.derivatives(6.0, 1);
  CHECK(rel_err(n0[1], n1[1]) < 1e-12);
  // Intersections count the seam once: a plane through the curve.
  const auto hits = c.intersect_plane({0, 0, 0}, {0, 1, 0});
  CHECK(hits.size() % 2 == 0);
}

TEST_CASE("BSplineCurve: reverse, reparametrize, transform", "[curve]") {
  const auto c = sample_curve(3, true);
  const auto r = c.reverse();
  for (double t : test::linspace(0, 1, 21)) CHECK(rel_err(r.evaluate(t), c.evaluate(1 - t)) < 1e-13);
  const auto s = c.reparametrize(-2.0, 3.0);
  CHECK(s.domain() == Interval(-2.0, 3.0));
  for (double t : test::linspace(0, 1, 21)) CHECK(rel_err(s.evaluate(-2 + 5 * t), c.evaluate(t)) < 1e-13);
  test::require_near(s.normalize().evaluate(0.3), c.evaluate(0.3), 1e-13);
  mat4 m = glm::mat4(1.0);
  m[0] = vec4(0.0, 1.0, 0.0, 0.0);
  m[1] = vec4(-2.0, 0.0, 0.0, 0.0);
  m[3] = vec4(1, 2, 3, 1);
  const auto tc = c.transform(m);
  for (double t : test::linspace(0, 1, 21)) test::require_near(tc.evaluate(t), vec3(m * vec4(c.evaluate(t), 1)), 1e-12);
}

TEST_CASE("BSplineCurve: length, closest point, box, polyline, plane hits", "[curve]") {
  // Straight line with non-uniform parametrization.
  const BSplineCurve line({{0, 0, 0}, {0.1, 0, 0}, {0.5, 0, 0}, {2, 0, 0}, {3, 0, 0}}, 3);
  CHECK(line.length() == Approx(3.0).epsilon(1e-13));
  const auto c = sample_curve(3, true);
  // Arc length from the polyline converges to length().
  const double L = c.length();
  const auto pl = c.polyline(1e-6);
  double pll = 0.0;
  for (std::size_t i = 0; i + 1 < pl.points.size(); ++i) pll += glm::length(pl.points[i + 1] - pl.points[i]);
  CHECK(pll == Approx(L).epsilon(1e-5));
  CHECK(pll <= L);
  CHECK(std::is_sorted(pl.params.begin(), pl.params.end()));
  CHECK(c.length(0.2, 0.6) + c.length(0.6, 1.0) + c.length(0.0, 0.2) == Approx(L).epsilon(1e-12));
  // Closest point: compare with dense sampling.
  for (const vec3 q : {vec3(0.5, 0.5, 0.5), vec3(-2, 1, 3), vec3(1, -1, 0.2)}) {
    const auto cp = c.closest_point(q);
    double best = 1e9;
    for (double t : test::linspace(0, 1, 20001)) best = std::min(best, glm::length(c.evaluate(t) - q));
    CHECK(cp.distance <= best + 1e-12);
    CHECK(cp.distance >= best - 1e-4);
    test::require_near(cp.point, c.evaluate(cp.t), 1e-14);
  }
  // Box contains samples and is tight.
  const Box3 b = c.bounding_box();
  Box3 s;
  for (double t : test::linspace(0, 1, 5001)) {
    CHECK(b.padded(1e-12).contains(c.evaluate(t)));
    s.expand(c.evaluate(t));
  }
  CHECK(glm::length(s.max - b.max) < 1e-6);
  CHECK(glm::length(s.min - b.min) < 1e-6);
  // Plane hits lie on the plane and match sign changes of sampled distance.
  const vec3 o(0, 0, 0.8), n(0, 0.3, 1);
  const auto hits = c.intersect_plane(o, n);
  int changes = 0;
  double prev = glm::dot(c.evaluate(0) - o, n);
  for (double t : test::linspace(0, 1, 10001)) {
    const double v = glm::dot(c.evaluate(t) - o, n);
    if ((v < 0) != (prev < 0)) ++changes;
    prev = v;
  }
  CHECK(static_cast<int>(hits.size()) == changes);
  for (const auto& h : hits) CHECK(std::fabs(glm::dot(h.point - o, n)) < 1e-12);
  const auto lh = c.intersect_line({0, 0}, {1, 1});
  for (const auto& h : lh) CHECK(std::fabs(h.point.x - h.point.y) < 1e-12);
}

TEST_CASE("BSplineCurve: invalid input", "[curve]") {
  const auto P = helix(5);
  CHECK_GEOM_ERROR(BSplineCurve(P, 0), InvalidArgument, "BSplineCurve: degree must be >= 1 (degree=0)");
  CHECK_GEOM_ERROR(BSplineCurve(P, 5), InvalidArgument,
                   "BSplineCurve: need at least degree+1 control points (degree=5, control points=5)");
  CHECK_GEOM_ERROR(BSplineCurve(P, {0, 0, 0, 1, 1, 1}, 2), InvalidArgument,
                   "knot count must equal control points + degree + 1 (expected 8, got 6)");
  CHECK_GEOM_ERROR(BSplineCurve(P, {0, 0, 0, 0.6, 0.3, 1, 1, 1}, 2), InvalidArgument,
                   "knots must be non-decreasing (knots[3]=0.6 > knots[4]=0.3)");
  CHECK_GEOM_ERROR(BSplineCurve(helix(7), {0, 0, 0, 0.5, 0.5, 0.5, 0.5, 1, 1, 1}, 2), InvalidArgument,
                   "knot multiplicity must not exceed degree+1 (knot 0.5 has multiplicity 4, degree=2)");
  CHECK_GEOM_ERROR(BSplineCurve(P, {0, 0, 0, 0, 0, 0, 0, 0}, 2), InvalidArgument,
                   "knot multiplicity must not exceed degree+1 (knot 0 has multiplicity 8");
  CHECK_GEOM_ERROR(BSplineCurve(P, {0, 0, 0, NAN, 1, 1, 1, 1}, 2), InvalidArgument, "knots must be finite (knots[3]=nan)");
  CHECK_GEOM_ERROR(BSplineCurve({{0, 0, 0}, {1, INFINITY, 0}}, 1), InvalidArgument,
                   "control_points must be finite (control_points[1]=(1, inf, 0))");
  CHECK_GEOM_ERROR(BSplineCurve(P, 2, KnotStyle::Clamped, {1, 1, 0, 1, 1}), InvalidArgument,
                   "weights must be positive and finite (weights[2]=0)");
  CHECK_GEOM_ERROR(BSplineCurve(P, 2, KnotStyle::Clamped, {1, 1}), InvalidArgument,
                   "need one weight per control point (control points=5, weights=2)");
  CHECK_GEOM_ERROR(BSplineCurve({{0, 0, 0}, {1, 0, 0}}, {0, 1, 1, 2}, 1), InvalidArgument,
                   "the domain [knots[1], knots[2]] = [1, 1] must not be empty");
  CHECK_GEOM_ERROR(BSplineCurve::periodic(helix(3), 3), InvalidArgument,
                   "BSplineCurve::periodic: need at least degree+1 control points (degree=3, control points=3)");
  CHECK_GEOM_ERROR(BSplineCurve::periodic(P, 2, {0, 1, 2}), InvalidArgument,
                   "need control points + 1 breakpoints (expected 6, got 3)");
  CHECK_GEOM_ERROR(BSplineCurve::periodic(P, 2, {0, 1, 1, 2, 3, 4}), InvalidArgument,
                   "breakpoints must be strictly increasing (breakpoints[1]=1 >= breakpoints[2]=1)");
  CHECK_GEOM_ERROR(BSplineCurve::periodic(P, 0), InvalidArgument, "periodic: degree must be >= 1 (degree=0)");
  const BSplineCurve c(P, 3);
  CHECK_GEOM_ERROR(c.evaluate(-0.5), DomainError, "BSplineCurve::evaluate: t=-0.5 outside the domain [0, 1]");
  std::vector<double> ts = {0.1, 1.5};
  std::vector<vec3> out(2), small(1);
  CHECK_GEOM_ERROR(c.evaluate(ts, out), DomainError, "t=1.5 outside the domain [0, 1]");
  CHECK_GEOM_ERROR(c.evaluate(ts, small), InvalidArgument, "out.size() must equal ts.size() (ts=2, out=1)");
  CHECK_GEOM_ERROR(c.derivatives(ts, 1, out), InvalidArgument, "out.size() must equal ts.size()*(order+1) (ts=2, order=1, out=2)");
  CHECK_GEOM_ERROR(c.derivatives(0.5, -2), InvalidArgument, "order must be in [0, 1024] (order=-2)");
  CHECK_GEOM_ERROR(c.evaluate_derivative(ts, -1, out), InvalidArgument, "evaluate_derivative: order must be in [0, 1024]");
  CHECK_GEOM_ERROR(c.evaluate_derivative(ts, 1, small), InvalidArgument, "evaluate_derivative: out.size() must equal ts.size()");
  CHECK_GEOM_ERROR(c.insert_knot(2.0), DomainError, "insert_knot: t=2 outside the domain [0, 1]");
  CHECK_GEOM_ERROR(c.insert_knot(0.5, 4), InvalidArgument,
                   "insert_knot: multiplicity of t=0.5 would exceed the degree (1 + 4 > 3)");
  CHECK_GEOM_ERROR(c.insert_knot(0.3, -1), InvalidArgument, "times must be >= 0 (times=-1)");
  CHECK_GEOM_ERROR(c.refine_knots(std::vector<double>{0.2, 0.1}), InvalidArgument,
                   "refine_knots: knots must be non-decreasing (knots[0]=0.2 > knots[1]=0.1)");
  CHECK_GEOM_ERROR(c.refine_knots(std::vector<double>{0.2, 1.1}), DomainError, "refine_knots: knots[1]=1.1 outside the domain");
  CHECK_GEOM_ERROR(c.refine_knots(std::vector<double>{0.2, 0.2, 0.2, 0.2}), InvalidArgument,
                   "multiplicity of knot 0.2 would exceed the degree (4 > 3)");
  CHECK_GEOM_ERROR(c.remove_knot(0.3), InvalidArgument, "remove_knot: t=0.3 is not an interior knot of the domain [0, 1]");
  CHECK_GEOM_ERROR(c.remove_knot(0.5, 0), InvalidArgument, "remove_knot: times must be >= 1 (times=0)");
  CHECK_GEOM_ERROR(c.remove_knot(0.5, 1, -1), InvalidArgument, "tolerance must be >= 0 (tolerance=-1)");
  CHECK_GEOM_ERROR(c.elevate_degree(-1), InvalidArgument, "elevate_degree: times must be >= 0 (times=-1)");
  CHECK_GEOM_ERROR(c.split(1.0), DomainError, "split: t must lie inside the domain (0, 1) (t=1)");
  CHECK_GEOM_ERROR(c.reparametrize(1, 1), InvalidArgument, "reparametrize: need finite a < b (a=1, b=1)");
  CHECK_GEOM_ERROR(BSplineCurve(P, 2, KnotStyle::Clamped, {1, 2, 1, 1, 1}).derivative_curve(), Unsupported,
                   "derivative of a rational curve");
  CHECK_GEOM_ERROR(BSplineCurve(P, 1).derivative_curve(), Unsupported, "needs degree >= 2 (degree=1)");
  CHECK_GEOM_ERROR(c.length(0.5, 0.2), DomainError, "length: need 0 <= a <= b <= 1 (a=0.5, b=0.2)");
  CHECK_GEOM_ERROR(c.length(0.0), InvalidArgument, "length: tol must be > 0 (tol=0)");
  CHECK_GEOM_ERROR(c.polyline(0.0), InvalidArgument, "polyline: tolerance must be > 0 (tolerance=0)");
  CHECK_GEOM_ERROR(c.intersect_plane({0, 0, 0}, {0, 0, 0}), InvalidArgument, "intersect_plane: normal must be non-zero");
  CHECK_GEOM_ERROR(c.intersect_line({0, 0}, {0, 0}), InvalidArgument, "intersect_line: direction must be non-zero");
}
