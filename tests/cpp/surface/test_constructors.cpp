#include <numbers>

#include <geom/curve/conics.hpp>
#include <geom/curve/fitting.hpp>
#include <geom/surface/constructors.hpp>

#include "support/test_support.hpp"
#include "surface_test_util.hpp"

using namespace geom;
using surftest::rel_err;
constexpr double kPi = std::numbers::pi;

TEST_CASE("revolve: an exact sphere with Gaussian curvature 1/r^2", "[surface]") {
  const double r = GENERATE(1.0, 2.5);
  const vec3 c(0.5, -1, 2);
  const auto s = surftest::sphere(c, r);
  double worst = 0.0;
  const auto us = test::linspace(0, 1, 101), vs = test::linspace(0, 1, 101);
  std::vector<vec3> g(us.size() * vs.size());
  s.evaluate_grid(us, vs, g);
  for (const vec3& p : g) worst = std::max(worst, std::fabs(glm::length(p - c) - r) / r);
  CHECK(worst < 1e-14);
  for (double u : {0.1, 0.4, 0.77})
    for (double v : {0.2, 0.5, 0.9}) {
      const auto k = s.curvature(u, v);
      CHECK(k.gaussian == Approx(1.0 / (r * r)).epsilon(1e-10));
      CHECK(k.mean == Approx(-1.0 / r).epsilon(1e-10));  // normal points outward
      const vec3 n = s.normal(u, v);
      CHECK(glm::dot(n, glm::normalize(s.evaluate(u, v) - c)) == Approx(1.0).epsilon(1e-12));
    }
  // Poles: well-defined normals along the axis.
  CHECK(glm::dot(s.normal(0.3, 0.0), vec3(0, 0, -1)) == Approx(1.0).epsilon(1e-6));
  CHECK(glm::dot(s.normal(0.3, 1.0), vec3(0, 0, 1)) == Approx(1.0).epsilon(1e-6));
}

TEST_CASE("revolve: torus and partial revolution", "[surface]") {
  const auto t = surftest::torus(2.0, 0.5);
  for (double u : test::linspace(0, 1, 21))
    for (double v : test::linspace(0, 1, 21)) {
      const vec3 p = t.evaluate(u, v);
      const double q = std::hypot(p.x, p.y) - 2.0;
      CHECK(std::fabs(std::hypot(q, p.z) - 0.5) < 1e-14);
    }
  // Outward normal at the outer equator.
  const vec3 p = t.evaluate(0.0, 0.0);
  CHECK(p.x == Approx(2.5));
  CHECK(t.normal(0.0, 0.0).x == Approx(1.0));
  // Quarter revolution of a line segment: a quarter cone.
  const BSplineCurve seg({{1, 0, 0}, {2, 0, 1}}, 1);
  const auto cone = revolve(seg, {0, 0, 0}, {0, 0, 1}, kPi / 2);
  test::require_near(cone.evaluate(1.0, 1.0), {0, 2, 1}, 1e-14);
  CHECK(glm::length(vec2(cone.evaluate(0.5, 0.5))) == Approx(1.5).epsilon(1e-14));
  // Only the axis direction matters, at any scale (the length of (0, 0, 1e-300) underflows).
  const auto tiny = revolve(seg, {0, 0, 0}, {0, 0, 1e-300}, kPi / 2);
  test::require_near(tiny.evaluate(0.5, 0.5), cone.evaluate(0.5, 0.5), 1e-15);
  CHECK_GEOM_ERROR(revolve(seg, {0, 0, 0}, {NAN, 0, 1}), InvalidArgument, "revolve: axis_dir must be non-zero and finite");
}

TEST_CASE("ruled, extrude, sweep, coons", "[surface]") {
  const BSplineCurve c0({{0, 0, 0}, {1, 1, 0}, {2, 0, 0}, {3, 1, 0}}, 3);
  const BSplineCurve c1({{0, 0, 2}, {1.5, 0, 2}, {3, 0, 2}}, 2, KnotStyle::Clamped, {1, 2, 1});
  const auto r = ruled(c0, c1);
  for (double u : test::linspace(0, 1, 11)) {
    test::require_near(r.evaluate(u, 0.0), c0.evaluate(u), 1e-13);
    test::require_near(r.evaluate(u, 1.0), c1.evaluate(u), 1e-13);
    // Straight rulings: the midpoint lies on the segment.
    const vec3 a = c0.evaluate(u), b = c1.evaluate(u), m = r.evaluate(u, 0.5);
    CHECK(glm::length(glm::cross(m - a, b - a)) < 1e-12);
  }
  const auto e = extrude(circle({0, 0, 0}, 1.0), {0, 0, 3});
  for (double u : test::linspace(0, 1, 9)) {
    const vec3 p = e.evaluate(u, 0.5);
    CHECK(glm::length(vec2(p)) == Approx(1.0).epsilon(1e-14));
    CHECK(p.z == Approx(1.5));
  }
  const auto sw = sweep(arc({0, 0, 0}, 1.0, 0, kPi / 2), c0);
  for (double u : test::linspace(0, 1, 5))
    for (double v : test::linspace(0, 1, 5))
      test::require_near(sw.evaluate(u, v), arc({0, 0, 0}, 1.0, 0, kPi / 2).evaluate(u) + c0.evaluate(v) - c0.evaluate(0.0), 1e-13);
  // Coons patch from four boundary curves reproduces them.
  const BSplineCurve b0({{0, 0, 0}, {1, 0, 0.5}, {2, 0, 0}}, 2);
  const BSplineCurve b1({{0, 2, 0}, {0.7, 2, 1}, {1.4, 2, -1}, {2, 2, 0}}, 3);
  const BSplineCurve d0({{0, 0, 0}, {0, 1, 0.3}, {0, 2, 0}}, 2);
  const BSplineCurve d1({{2, 0, 0}, {2, 2, 0}}, 1);
  const auto co = coons(b0, b1, d0, d1);
  for (double t : test::linspace(0, 1, 11)) {
    test::require_near(co.evaluate(t, 0.0), b0.evaluate(t), 1e-13);
    test::require_near(co.evaluate(t, 1.0), b1.evaluate(t), 1e-13);
    test::require_near(co.evaluate(0.0, t), d0.evaluate(t), 1e-13);
    test::require_near(co.evaluate(1.0, t), d1.evaluate(t), 1e-13);
  }
}

TEST_CASE("interpolate_surface passes through the grid", "[surface]") {
  const int nu = 6, nv = 5;
  const auto g = surftest::wavy_grid(nu, nv);
  const auto s = interpolate_surface(g, nu, nv, 3, 2);
  // Parameters: chord lengths averaged over the lines (recomputed here).
  auto params = [&](int n, int m, bool along_u) {
    std::vector<double> ub(static_cast<std::size_t>(n), 0.0);
    for (int l = 0; l < m; ++l) {
      std::vector<double> d(static_cast<std::size_t>(n), 0.0);
      double tot = 0.0;
      for (int k = 1; k < n; ++k) {
        const vec3 a = along_u ? g[static_cast<std::size_t>(k * nv + l)] : g[static_cast<std::size_t>(l * nv + k)];
        const vec3 b = along_u ? g[static_cast<std::size_t>((k - 1) * nv + l)] : g[static_cast<std::size_t>(l * nv + k - 1)];
        tot += glm::length(a - b);
        d[static_cast<std::size_t>(k)] = tot;
      }
      for (int k = 0; k < n; ++k) ub[static_cast<std::size_t>(k)] += d[static_cast<std::size_t>(k)] / tot / m;
    }
    return ub;
  };
  const auto ub = params(nu, nv, true), vb = params(nv, nu, false);
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j)
      CHECK(rel_err(s.evaluate(std::min(1.0, ub[static_cast<std::size_t>(i)]), std::min(1.0, vb[static_cast<std::size_t>(j)])),
                    g[static_cast<std::size_t>(i * nv + j)]) < 1e-12);
}

TEST_CASE("surface constructors: invalid input", "[surface]") {
  const BSplineCurve c({{0, 0, 0}, {1, 0, 0}}, 1);
  CHECK_GEOM_ERROR(extrude(c, {0, 0, 0}), InvalidArgument, "extrude: vector must be non-zero and finite (vector=(0, 0, 0))");
  CHECK_GEOM_ERROR(revolve(c, {0, 0, 0}, {0, 0, 0}), InvalidArgument, "revolve: axis_dir must be non-zero and finite");
  CHECK_GEOM_ERROR(revolve(c, {0, 0, 0}, {0, 0, 1}, 0.0), InvalidArgument, "revolve: angle must satisfy 0 < angle <= 2*pi (angle=0)");
  const BSplineCurve far({{5, 5, 5}, {6, 5, 5}}, 1);
  CHECK_GEOM_ERROR(coons(c, far, c, far), InvalidArgument, "coons: boundary curves must meet at the corners (c0(1) vs d1(0): (1, 0, 0) != (5, 5, 5))");
  CHECK_GEOM_ERROR(coons(circle({0, 0, 0}, 1), c, c, c), Unsupported, "coons: the bilinear Coons patch of rational boundary curves is not a NURBS surface");
  const auto g = surftest::wavy_grid(3, 3);
  CHECK_GEOM_ERROR(interpolate_surface(g, 3, 2), InvalidArgument,
                   "interpolate_surface: points must have rows_u*cols_v entries (rows_u=3, cols_v=2, points=9)");
  CHECK_GEOM_ERROR(interpolate_surface(g, 3, 3, 3, 2), InvalidArgument, "need at least degree+1 points per direction");
  CHECK_GEOM_ERROR(interpolate_surface(g, 3, 3, 0, 2), InvalidArgument, "degrees must be >= 1 (degree_u=0, degree_v=2)");
  std::vector<vec3> same(9, vec3(1, 2, 3));
  CHECK_GEOM_ERROR(interpolate_surface(same, 3, 3, 2, 2), InvalidArgument, "every line of points is degenerate");
}

TEST_CASE("sweep with a rotation-minimizing frame: pipes, no spurious twist, twist", "[surface]") {
  // A tube of radius 0.5 about a quarter circle of radius 3: the profile is a
  // circle about the path's start in the plane normal to its start tangent (+y).
  const BSplineCurve path = arc({0, 0, 0}, 3.0, 0.0, kPi / 2);
  const BSplineCurve profile = circle({3, 0, 0}, 0.5, {0, 1, 0});
  SweepOptions o;
  o.sections = 24;
  const BSplineSurface pipe = sweep(profile, path, o);
  double worst = 0.0;
  for (double u : test::linspace(0, 1, 17))
    for (double v : test::linspace(0, 1, 47)) {
      const vec3 p = pipe.evaluate(u, v);
      const double d = glm::length(vec2(glm::length(vec2(p)) - 3.0, p.z));
      worst = std::max(worst, std::fabs(d - 0.5));
    }
  CHECK(worst < 2e-5);  // between sections: the cubic skinning error
  for (int k = 0; k < o.sections; ++k) {  // on the sections: exact rigid copies
    const double s = static_cast<double>(k) / (o.sections - 1);
    for (double u : test::linspace(0, 1, 9)) {
      const vec3 p = pipe.evaluate(u, s);
      CHECK(glm::length(vec2(glm::length(vec2(p)) - 3.0, p.z)) == Approx(0.5).margin(1e-12));
    }
  }
  // More sections: the error falls fast (about sections^-4).
  o.sections = 48;
  const BSplineSurface finer = sweep(profile, path, o);
  double worst2 = 0.0;
  for (double u : test::linspace(0, 1, 17))
    for (double v : test::linspace(0, 1, 95)) {
      const vec3 p = finer.evaluate(u, v);
      worst2 = std::max(worst2, std::fabs(glm::length(vec2(glm::length(vec2(p)) - 3.0, p.z)) - 0.5));
    }
  CHECK(worst2 < worst / 8);

  // A vertical segment swept along a planar arc stays vertical (a rotation-
  // minimizing frame does not twist about a planar path); a twist of π/2 lays
  // the end section flat.
  const BSplineCurve seg({{3, 0, -0.5}, {3, 0, 0.5}}, 1);
  o.sections = 16;
  const BSplineSurface band = sweep(seg, path, o);
  for (double v : test::linspace(0, 1, 13)) {
    CHECK(band.evaluate(0.0, v).z == Approx(-0.5).margin(1e-9));
    CHECK(band.evaluate(1.0, v).z == Approx(0.5).margin(1e-9));
    CHECK(glm::length(vec2(band.evaluate(0.5, v))) == Approx(3.0).margin(1e-4));
  }
  o.twist = kPi / 2;
  const BSplineSurface twisted = sweep(seg, path, o);
  CHECK(twisted.evaluate(0.0, 1.0).z == Approx(0.0).margin(1e-9));
  CHECK(std::fabs(glm::length(vec2(twisted.evaluate(0.0, 1.0))) - 3.0) == Approx(0.5).margin(1e-9));
  CHECK(twisted.evaluate(0.0, 0.0).z == Approx(-0.5).margin(1e-12));

  // A non-planar path (a helix through interpolated points): every section is
  // perpendicular to the path and keeps the profile's radius.
  std::vector<vec3> hp;
  for (int i = 0; i <= 24; ++i) {
    const double a = i * kPi / 8;
    hp.push_back({2 * std::cos(a), 2 * std::sin(a), 0.4 * a});
  }
  const BSplineCurve helix = interpolate(hp);
  const vec3 h0 = helix.evaluate(helix.domain().lo);
  const BSplineCurve ring = circle(h0, 0.3, helix.tangent(helix.domain().lo));
  o.twist = 0.0;
  o.sections = 40;
  const BSplineSurface tube = sweep(ring, helix, o);
  for (int k = 0; k < o.sections; k += 3) {
    const double s = static_cast<double>(k) / (o.sections - 1);
    const double t = helix.domain().lo + s * (helix.domain().hi - helix.domain().lo);
    const vec3 c = helix.evaluate(t), tan = helix.tangent(t);
    for (double u : test::linspace(0, 1, 7)) {
      const vec3 p = tube.evaluate(u, s);
      CHECK(glm::length(p - c) == Approx(0.3).margin(1e-9));
      CHECK(glm::dot(p - c, tan) == Approx(0.0).margin(1e-6));
    }
  }

  // A straight path: the same surface as the translational sweep.
  const BSplineCurve line({{3, 0, 0}, {3, 4, 0}}, 1);
  o.sections = 4;
  const BSplineSurface a = sweep(profile, line, o), b = sweep(profile, line);
  for (double u : test::linspace(0, 1, 5))
    for (double v : test::linspace(0, 1, 5)) test::require_near(a.evaluate(u, v), b.evaluate(u, v), 1e-12);

  SweepOptions bad;
  bad.sections = 1;
  CHECK_GEOM_ERROR(sweep(profile, path, bad), InvalidArgument, "sections must be 0 (automatic) or in [2, 10000], got 1");
  bad.sections = 0;
  bad.twist = NAN;
  CHECK_GEOM_ERROR(sweep(profile, path, bad), InvalidArgument, "twist must be finite");
  bad.twist = 1.0;
  bad.frame = SweepOptions::Frame::Translation;
  CHECK_GEOM_ERROR(sweep(profile, path, bad), InvalidArgument, "a twist needs the rotation-minimizing frame");
}

TEST_CASE("coons of rational boundaries within a tolerance", "[surface]") {
  // A patch bounded by two quarter circles (rational) and two segments.
  const BSplineCurve c0 = arc({0, 0, 0}, 1.0, 0.0, kPi / 2);          // (1,0,0) -> (0,1,0)
  const BSplineCurve c1 = arc({0, 0, 1}, 2.0, 0.0, kPi / 2);          // (2,0,1) -> (0,2,1)
  const BSplineCurve d0({{1, 0, 0}, {2, 0, 1}}, 1);
  const BSplineCurve d1({{0, 1, 0}, {0, 2, 1}}, 1);
  CHECK_GEOM_ERROR(coons(c0, c1, d0, d1), Unsupported, "pass a tolerance > 0");
  CHECK_GEOM_ERROR(coons(c0, c1, d0, d1, -1.0), InvalidArgument, "tolerance must be a finite number >= 0");
  for (double tol : {1e-5, 1e-9}) {
    INFO("tolerance " << tol);
    const BSplineSurface s = coons(c0, c1, d0, d1, tol);
    CHECK_FALSE(s.is_rational());
    double worst = 0.0;
    for (double t : test::linspace(0, 1, 101)) {
      // Boundaries: on the circles (radius 1 at z = 0, radius 2 at z = 1), and the exact segments.
      const vec3 a = s.evaluate(t, 0.0), b = s.evaluate(t, 1.0);
      worst = std::max({worst, std::fabs(glm::length(vec2(a)) - 1.0), std::fabs(a.z),
                        std::fabs(glm::length(vec2(b)) - 2.0), std::fabs(b.z - 1.0)});
      test::require_near(s.evaluate(0.0, t), d0.evaluate(t), 1e-12);
      test::require_near(s.evaluate(1.0, t), d1.evaluate(t), 1e-12);
    }
    CHECK(worst <= tol);
    test::require_near(s.evaluate(0.0, 0.0), vec3(1, 0, 0), 1e-12);
    test::require_near(s.evaluate(1.0, 1.0), vec3(0, 2, 1), 1e-12);
  }
}
