#include <algorithm>
#include <random>

#include <geom/curve/basis.hpp>
#include <geom/surface/bspline_surface.hpp>

#include "support/test_support.hpp"
#include "surface_test_util.hpp"

using namespace geom;
using surftest::rel_err;

namespace {
BSplineSurface sample_surface(int pu, int pv, bool rational) {
  const int nu = pu + 5, nv = pv + 3;
  const auto g = surftest::wavy_grid(nu, nv);
  BSplineSurface::Spec s;
  s.degree_u = pu;
  s.degree_v = pv;
  // Non-uniform knots in u, clamped uniform in v.
  for (int i = 0; i <= pu; ++i) s.knots_u.push_back(0.0);
  for (double k : {0.2, 0.45, 0.45, 0.7}) s.knots_u.push_back(k);
  for (int i = 0; i <= pu; ++i) s.knots_u.push_back(1.0);
  if (rational) s.weights = surftest::some_weights(g.size());
  return BSplineSurface(g, nu, nv, s);
}
void same_shape(const BSplineSurface& a, const BSplineSurface& b, double tol = 1e-12) {
  for (double u : test::linspace(b.domain_u().lo, b.domain_u().hi, 13))
    for (double v : test::linspace(b.domain_v().lo, b.domain_v().hi, 11)) {
      INFO("u=" << u << " v=" << v);
      CHECK(rel_err(a.evaluate(u, v), b.evaluate(u, v)) < tol);
    }
}
}  // namespace

TEST_CASE("BSplineSurface: corners and batch evaluators equal the scalar one", "[surface]") {
  const int pu = GENERATE(1, 2, 3), pv = GENERATE(2, 3);
  const bool rational = GENERATE(false, true);
  const auto s = sample_surface(pu, pv, rational);
  const int nu = s.rows(), nv = s.cols();
  test::require_near(s.evaluate(0, 0), s.control_grid()[0], 1e-14);
  test::require_near(s.evaluate(1, 1), s.control_grid()[static_cast<std::size_t>(nu * nv - 1)], 1e-14);
  test::require_near(s.evaluate(1, 0), s.control_grid()[static_cast<std::size_t>((nu - 1) * nv)], 1e-14);
  const auto us = test::linspace(0, 1, 23), vs = test::linspace(0, 1, 17);
  std::vector<vec3> g(us.size() * vs.size());
  s.evaluate_grid(us, vs, g);
  std::vector<double> su, sv;
  for (double u : us)
    for (double v : vs) {
      su.push_back(u);
      sv.push_back(v);
    }
  std::vector<std::size_t> perm(su.size());
  for (std::size_t k = 0; k < perm.size(); ++k) perm[k] = k;
  std::shuffle(perm.begin(), perm.end(), test::rng());
  std::vector<double> pu_(su.size()), pv_(sv.size());
  for (std::size_t k = 0; k < perm.size(); ++k) {
    pu_[k] = su[perm[k]];
    pv_[k] = sv[perm[k]];
  }
  std::vector<vec3> sc(su.size()), nn(su.size());
  s.evaluate(pu_, pv_, sc);
  s.normals(pu_, pv_, nn);
  for (std::size_t k = 0; k < perm.size(); ++k) {
    const vec3 ref = s.evaluate(pu_[k], pv_[k]);
    CHECK(rel_err(g[perm[k]], ref) < 1e-14);
    CHECK(rel_err(sc[k], ref) < 1e-14);
    CHECK(glm::length(nn[k]) == Approx(1.0));
  }
  // Through the exposed basis functions of each direction.
  const double u = 0.33, v = 0.61;
  const int a = find_span(pu, s.knots_u(), u), b = find_span(pv, s.knots_v(), v);
  const auto Nu = basis_functions(pu, s.knots_u(), u), Nv = basis_functions(pv, s.knots_v(), v);
  vec4 acc(0.0);
  for (int i = 0; i <= pu; ++i)
    for (int j = 0; j <= pv; ++j) {
      const auto idx = static_cast<std::size_t>((a - pu + i) * nv + b - pv + j);
      const double w = rational ? s.weights()[idx] : 1.0;
      acc += Nu[static_cast<std::size_t>(i)] * Nv[static_cast<std::size_t>(j)] * vec4(s.control_grid()[idx] * w, w);
    }
  CHECK(rel_err(vec3(acc) / acc.w, s.evaluate(u, v)) < 1e-14);
}

TEST_CASE("BSplineSurface: derivatives equal finite differences, normals", "[surface]") {
  const bool rational = GENERATE(false, true);
  const auto s = sample_surface(3, 2, rational);
  const double h = 1e-5;
  for (double u : {0.1, 0.3, 0.6, 0.9})
    for (double v : {0.15, 0.5, 0.8}) {
      const auto d = s.derivatives(u, v, 2);  // [k*3 + l]
      const auto dup = s.derivatives(u + h, v, 1), dum = s.derivatives(u - h, v, 1);
      const auto dvp = s.derivatives(u, v + h, 1), dvm = s.derivatives(u, v - h, 1);
      CHECK(rel_err(d[3], (dup[0] - dum[0]) / (2 * h)) < 1e-7);   // Su
      CHECK(rel_err(d[1], (dvp[0] - dvm[0]) / (2 * h)) < 1e-7);   // Sv
      CHECK(rel_err(d[6], (dup[2] - dum[2]) / (2 * h)) < 1e-5);   // Suu
      CHECK(rel_err(d[4], (dvp[2] - dvm[2]) / (2 * h)) < 1e-5);   // Suv
      CHECK(rel_err(d[2], (dvp[1] - dvm[1]) / (2 * h)) < 1e-5);   // Svv
      const vec3 n = s.normal(u, v);
      CHECK(glm::length(n) == Approx(1.0).epsilon(1e-14));
      CHECK(std::fabs(glm::dot(n, d[3])) < 1e-12 * glm::length(d[3]));
      CHECK(std::fabs(glm::dot(n, d[1])) < 1e-12 * glm::length(d[1]));
    }
  // Normals do not depend on the scale: the same grid scaled by 2^±500 (the
  // cross product of the derivatives would overflow or underflow).
  const int nu = 3 + 5, nv = 2 + 3;
  for (double k : {std::ldexp(1.0, 500), std::ldexp(1.0, -500)}) {
    std::vector<vec3> g = surftest::wavy_grid(nu, nv);
    for (auto& p : g) p *= k;
    BSplineSurface::Spec spec;
    spec.degree_u = 3;
    spec.degree_v = 2;
    const BSplineSurface big(g, nu, nv, spec), unit(surftest::wavy_grid(nu, nv), nu, nv, spec);
    for (double u : {0.1, 0.5, 0.9})
      for (double v : {0.2, 0.7}) test::require_near(big.normal(u, v), unit.normal(u, v), 1e-14);
  }
}

TEST_CASE("BSplineSurface: knot insertion, refinement, split, elevation, Bezier patches", "[surface]") {
  const bool rational = GENERATE(false, true);
  const auto s = sample_surface(3, 2, rational);
  const auto a = s.insert_knot_u(0.3, 2);
  CHECK(a.rows() == s.rows() + 2);
  same_shape(a, s);
  const auto b = s.insert_knot_v(0.55);
  CHECK(b.cols() == s.cols() + 1);
  same_shape(b, s);
  same_shape(s.refine_knots_u(std::vector<double>{0.1, 0.2, 0.8}).refine_knots_v(std::vector<double>{0.25, 0.75}), s);
  const auto e = s.elevate_degree(1, 2);
  CHECK(e.degree_u() == 4);
  CHECK(e.degree_v() == 4);
  same_shape(e, s, 1e-11);
  const auto [l, r] = s.split_u(0.6);
  for (double u : test::linspace(0, 0.6, 7))
    for (double v : test::linspace(0, 1, 7)) CHECK(rel_err(l.evaluate(u, v), s.evaluate(u, v)) < 1e-12);
  const auto [lo, hi] = s.split_v(0.4);
  for (double u : test::linspace(0, 1, 7))
    for (double v : test::linspace(0.4, 1, 7)) CHECK(rel_err(hi.evaluate(u, v), s.evaluate(u, v)) < 1e-12);
  const auto patches = s.to_bezier();
  const std::vector<double> bu = {0, 0.2, 0.45, 0.7, 1};
  const std::vector<double> bv = {0, 1.0 / 3, 2.0 / 3, 1};
  REQUIRE(patches.size() == 4);
  REQUIRE(patches[0].size() == 3);
  for (std::size_t i = 0; i < 4; ++i)
    for (std::size_t j = 0; j < 3; ++j)
      for (double x : {0.0, 0.4, 1.0})
        for (double y : {0.0, 0.7, 1.0}) {
          const double u = bu[i] + x * (bu[i + 1] - bu[i]), v = bv[j] + y * (bv[j + 1] - bv[j]);
          CHECK(rel_err(patches[i][j].evaluate(x, y), s.evaluate(u, v)) < 1e-12);
        }
  // Iso-curves.
  for (double t : test::linspace(0, 1, 9)) {
    CHECK(rel_err(s.iso_curve_u(0.37).evaluate(t), s.evaluate(t, 0.37)) < 1e-13);
    CHECK(rel_err(s.iso_curve_v(0.52).evaluate(t), s.evaluate(0.52, t)) < 1e-13);
  }
}

TEST_CASE("BSplineSurface: periodic directions", "[surface]") {
  const auto g = surftest::wavy_grid(6, 5);
  BSplineSurface::Spec sp;
  sp.degree_u = 3;
  sp.degree_v = 2;
  sp.periodic_u = true;
  const BSplineSurface s(g, 6, 5, sp);
  CHECK(s.is_periodic_u());
  CHECK(s.rows() == 9);
  for (double v : test::linspace(0, 1, 7)) {
    const auto d0 = s.derivatives(0.0, v, 2), d1 = s.derivatives(1.0, v, 2);
    for (std::size_t k = 0; k < d0.size(); ++k) CHECK(rel_err(d0[k], d1[k]) < 1e-12);
    test::require_near(s.evaluate(1.25, v), s.evaluate(0.25, v), 1e-13);
  }
  same_shape(s.insert_knot_u(0.4), s);
  same_shape(s.clamped(), s);
  sp.periodic_v = true;
  const BSplineSurface t(g, 6, 5, sp);
  CHECK(t.cols() == 7);
  test::require_near(t.evaluate(0.3, 0.0), t.evaluate(0.3, 1.0), 1e-13);
}

TEST_CASE("BSplineSurface: closest point", "[surface]") {
  const auto s = sample_surface(3, 3, true);
  for (const vec3 q : {vec3(2, 1, 3), vec3(0.5, 0.5, -1), vec3(4, 3, 0.5)}) {
    const auto cp = s.closest_point(q);
    double best = 1e9;
    const auto us = test::linspace(0, 1, 301);
    std::vector<vec3> g(us.size() * us.size());
    s.evaluate_grid(us, us, g);
    for (const vec3& p : g) best = std::min(best, glm::length(p - q));
    CHECK(cp.distance <= best + 1e-12);
    CHECK(cp.distance >= best - 1e-3);
    test::require_near(cp.point, s.evaluate(cp.u, cp.v), 1e-14);
  }
}

TEST_CASE("BSplineSurface: closest point of points on strongly twisted surfaces", "[surface]") {
  // Random control grids with random knots (the best-of-a-uniform-grid
  // seeding missed these: 0.125 and 0.088 away): a bilinear surface whose
  // point lies in a short knot span next to a C0 crease, and a cubic one
  // folded close to itself near its end. The point of the surface must be
  // found (distance 0 to rounding).
  struct Case {
    int nu, nv, pu, pv;
    std::vector<vec3> grid;
    std::vector<double> ku, kv, weights;
    double u, v;
  };
  const std::vector<Case> cases = {
      {4, 4, 1, 1,
       {{-0.769, -0.907, 0.663}, {0.086, 0.947, 0.77}, {-0.32, -0.976, 0.778}, {0.333, -0.277, -0.983},
        {-0.898, 0.115, 0.592}, {0.808, -0.02, 0.87}, {0.805, -0.932, 0.84}, {-0.879, -0.52, -0.06},
        {0.757, 0.945, 0.197}, {-0.305, 0.691, 0.044}, {0.307, -0.663, -0.634}, {-0.656, 0.067, -0.296},
        {-0.324, 0.043, -0.55}, {0.545, -0.22, 0.542}, {0.556, -0.041, 0.713}, {0.18, -0.71, 0.871}},
       {0, 0, 0.124, 0.366, 1, 1},
       {0, 0, 0.029, 0.69, 1, 1},
       {},
       0.094,
       0.232},
      {5, 4, 3, 3,
       {{0.158, 0.555, 0.104}, {-0.978, 0.811, -0.344}, {0.153, -0.053, 0.118}, {0.464, 0.407, 0.032},
        {-0.774, 0.269, -0.173}, {0.774, 0.32, 0.324}, {0.229, -0.521, -0.426}, {0.326, -0.366, 0.622},
        {0.153, 0.842, 0.301}, {-0.935, 0.153, -0.218}, {0.709, -0.42, 0.62}, {0.019, 0.699, 0.035},
        {-0.811, -0.392, 0.217}, {0.152, 0.236, -0.034}, {0.99, 0.558, 0.238}, {0.729, -0.952, 0.26},
        {0.634, -0.044, -0.842}, {0.738, -0.832, 0.573}, {0.156, 0.048, 0.617}, {0.961, 0.522, -0.865}},
       {0, 0, 0, 0, 0.984, 1, 1, 1, 1},
       {0, 0, 0, 0, 1, 1, 1, 1},
       {},
       0.996,
       0.301},
      // The pair-by-pair seeding (the local minima of 6 (degree + 1)
      // samples a side of each pair of spans) missed these by 0.004,
      // 0.0014, 0.034 and 0.012: random surfaces folded back to near
      // themselves, two of them rational.
      {8, 3, 4, 2,
       {
        {-0.426, 0.206, 0.231}, {0.217, 0.302, 0.229}, {-0.931, 0.31, 0.168}, {-0.564, -0.161, -0.525},
        {0.736, -0.442, -0.674}, {0.593, 0.522, 0.704}, {0.355, -0.166, -0.049}, {0.11, 0.192, 0.89},
        {-0.469, 0.537, -0.966}, {-0.62, 0.889, -0.498}, {0.022, 0.833, 0.309}, {-0.023, 0.404, 0.957},
        {0.882, -0.637, -0.72}, {-0.424, -0.71, 0.528}, {0.668, -0.719, -0.854}, {-0.353, 0.374, 0.54},
        {-0.079, 0.278, 0.835}, {0.76, -0.765, 0.426}, {0.553, 0.815, -0.164}, {-0.688, -0.052, -0.26},
        {-0.213, 0.606, 0.304}, {0.36, 0.305, -0.717}, {-0.883, -0.21, 0.699}, {0.297, 0.583, 0.245}},
       {0.0, 0.0, 0.0, 0.0, 0.0, 0.713, 0.784, 0.996, 1.0, 1.0, 1.0, 1.0, 1.0},
       {0.0, 0.0, 0.0, 1.0, 1.0, 1.0},
       {},
       0.589,
       0.293},
      {5, 2, 2, 1,
       {
        {-0.086, -0.146, 0.481}, {-0.49, 0.246, 0.95}, {-0.674, 0.955, -0.481}, {0.625, -0.306, 0.682},
        {0.503, 0.712, 0.801}, {0.81, -0.025, 0.186}, {-0.57, -0.814, -0.393}, {-0.462, 0.481, 0.712},
        {0.528, -0.681, -0.164}, {-0.951, -0.257, -0.681}},
       {0.0, 0.0, 0.0, 0.034, 0.146, 1.0, 1.0, 1.0},
       {0.0, 0.0, 1.0, 1.0},
       {2.99, 1.02, 2.7, 2.85, 0.36, 0.92, 2.05, 1.68, 3.0, 0.43},
       0.15,
       0.741},
      {5, 5, 2, 3,
       {
        {0.589, 0.002, 0.991}, {-0.761, -0.163, -0.878}, {0.896, -0.955, 0.342}, {-0.85, 0.98, 0.639},
        {-0.783, 0.059, 0.423}, {0.826, 0.448, -0.381}, {-0.331, 0.348, -0.857}, {-0.973, -0.989, -0.606},
        {-0.072, 0.522, -0.755}, {0.16, 0.511, -0.638}, {-0.596, 0.891, -0.329}, {0.208, 0.067, -0.4},
        {0.756, -0.192, 0.822}, {0.553, 0.609, -0.697}, {0.479, 0.521, 0.915}, {0.887, 0.709, 0.6},
        {-0.246, -0.258, -0.818}, {0.954, -0.877, -0.147}, {-0.979, -0.436, 0.151}, {0.698, -0.906, 0.132},
        {0.249, -0.046, -0.52}, {-0.394, 0.377, 0.062}, {-0.575, -0.727, 0.193}, {0.862, -0.245, 0.835},
        {0.259, 0.641, -0.938}},
       {0.0, 0.0, 0.0, 0.839, 0.975, 1.0, 1.0, 1.0},
       {0.0, 0.0, 0.0, 0.0, 0.702, 1.0, 1.0, 1.0, 1.0},
       {},
       0.819,
       0.598},
      {4, 4, 1, 1,
       {
        {0.791, -0.788, -0.55}, {0.054, -0.484, -0.717}, {-0.737, 0.663, -0.554}, {-0.385, -0.543, 0.167},
        {0.481, 0.776, -0.214}, {-0.958, 0.063, -0.494}, {0.755, 0.101, 0.977}, {0.688, 0.198, 0.217},
        {-0.875, 0.378, -0.649}, {0.523, -0.687, 0.846}, {-0.583, -0.23, 0.545}, {0.057, -0.641, 0.142},
        {0.181, -0.922, -0.546}, {0.659, 0.89, 0.261}, {-0.969, 0.85, -0.132}, {-0.794, 0.071, 0.365}},
       {0.0, 0.0, 0.786, 0.973, 1.0, 1.0},
       {0.0, 0.0, 0.484, 0.528, 1.0, 1.0},
       {2.86, 1.87, 2.93, 2.86, 2.87, 1.81, 1.22, 2.47, 2.1, 2.15, 0.97, 1.75, 2.66, 1.65, 1.96, 2.35},
       0.951,
       0.443}};
  for (const Case& c : cases) {
    BSplineSurface::Spec spec;
    spec.degree_u = c.pu;
    spec.degree_v = c.pv;
    spec.knots_u = c.ku;
    spec.knots_v = c.kv;
    spec.weights = c.weights;
    const BSplineSurface s(c.grid, c.nu, c.nv, spec);
    const vec3 q = s.evaluate(c.u, c.v);
    const auto cp = s.closest_point(q);
    INFO("degrees " << c.pu << ", " << c.pv << ": found (" << cp.u << ", " << cp.v << ") at " << cp.distance);
    CHECK(cp.distance <= 1e-9);
  }
}

TEST_CASE("BSplineSurface: closest point on random surfaces", "[surface]") {
  // Property: random control grids in a cube (far more twisted than a
  // modelled surface), degrees 1-4, random clamped knots or periodic
  // directions, half of them rational. A point of the surface is its own
  // closest point (distance 0 to rounding), and a point off it is never
  // farther than the nearest sample of a 101 x 101 grid. (Before the Bezier
  // branch and bound, 0.07 % of on-surface points were missed, on surfaces
  // folded back to near themselves.)
  std::mt19937_64 gen(424242);
  const auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(gen); };
  const auto integer = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(gen); };
  int periodic = 0, rational = 0;
  for (int it = 0; it < 300; ++it) {
    BSplineSurface::Spec spec;
    spec.degree_u = integer(1, 4);
    spec.degree_v = integer(1, 4);
    const int nu = integer(spec.degree_u + 1, spec.degree_u + 5), nv = integer(spec.degree_v + 1, spec.degree_v + 5);
    std::vector<vec3> grid(static_cast<std::size_t>(nu * nv));
    for (vec3& q : grid) q = {uni(-1, 1), uni(-1, 1), uni(-1, 1)};
    const auto knots = [&](int n, int p) {
      std::vector<double> inner(static_cast<std::size_t>(n - p - 1));
      for (double& k : inner) k = uni(0, 1);
      std::sort(inner.begin(), inner.end());
      std::vector<double> k(static_cast<std::size_t>(p + 1), 0.0);
      k.insert(k.end(), inner.begin(), inner.end());
      k.insert(k.end(), static_cast<std::size_t>(p + 1), 1.0);
      return k;
    };
    spec.periodic_u = uni(0, 1) < 0.25;
    spec.periodic_v = uni(0, 1) < 0.25;
    if (!spec.periodic_u) spec.knots_u = knots(nu, spec.degree_u);
    if (!spec.periodic_v) spec.knots_v = knots(nv, spec.degree_v);
    if (uni(0, 1) < 0.5) {
      spec.weights.resize(grid.size());
      for (double& w : spec.weights) w = uni(0.3, 3.0);
    }
    periodic += spec.periodic_u || spec.periodic_v ? 1 : 0;
    rational += spec.weights.empty() ? 0 : 1;
    const BSplineSurface s(grid, nu, nv, spec);
    const Interval du = s.domain_u(), dv = s.domain_v();
    INFO("surface " << it << ": degrees " << spec.degree_u << ", " << spec.degree_v << ", " << nu << " x " << nv);
    for (int k = 0; k < 8; ++k) {
      const double u = uni(du.lo, du.hi), v = uni(dv.lo, dv.hi);
      const auto cp = s.closest_point(s.evaluate(u, v));
      INFO("on the surface at (" << u << ", " << v << "): found (" << cp.u << ", " << cp.v << ") at " << cp.distance);
      CHECK(cp.distance <= 1e-9);
    }
    const auto us = test::linspace(du.lo, du.hi, 101), vs = test::linspace(dv.lo, dv.hi, 101);
    std::vector<vec3> samples(us.size() * vs.size());
    s.evaluate_grid(us, vs, samples);
    for (int k = 0; k < 2; ++k) {
      const vec3 q(uni(-1.5, 1.5), uni(-1.5, 1.5), uni(-1.5, 1.5));
      double nearest = 1e300;
      for (const vec3& x : samples) nearest = std::min(nearest, glm::length(x - q));
      const auto cp = s.closest_point(q);
      CHECK(cp.distance <= nearest + 1e-12);
      CHECK(std::fabs(glm::length(cp.point - q) - cp.distance) <= 1e-12 * (1.0 + cp.distance));
      test::require_near(cp.point, s.evaluate(cp.u, cp.v), 1e-13);
    }
  }
  CHECK(periodic > 50);
  CHECK(rational > 100);
}

TEST_CASE("BSplineSurface: invalid input", "[surface]") {
  const auto g = surftest::wavy_grid(4, 4);
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 3, 2, 2), InvalidArgument,
                   "BSplineSurface: the grid must have rows_u*cols_v points (rows_u=4, cols_v=3, points=16)");
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, 0, 2), InvalidArgument, "BSplineSurface: degree_u must be >= 1 (degree_u=0)");
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, 2, 4), InvalidArgument,
                   "need at least degree_v+1 control points along v (degree_v=4, points=4)");
  BSplineSurface::Spec s;
  s.degree_u = 2;
  s.degree_v = 2;
  s.knots_u = {0, 0, 0, 1, 1, 1};
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, s), InvalidArgument,
                   "knots_u count must equal points along u + degree_u + 1 (expected 7, got 6)");
  s.knots_u = {0, 0, 0, 0.7, 0.5, 1, 1};
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, s), InvalidArgument,
                   "knots_u must be non-decreasing (knots_u[3]=0.7 > knots_u[4]=0.5)");
  s.knots_u = {};
  s.knots_v = {0, 0, 0, 0, 1, 1, 1};
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, s), InvalidArgument,
                   "knots_v multiplicity must not exceed degree_v+1 (knot 0 has multiplicity 4, degree_v=2)");
  s.knots_v = {0, 0, 0, NAN, 1, 1, 1};
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, s), InvalidArgument, "knots_v must be finite (knots_v[3]=nan)");
  s.knots_v = {0, 0, 1, 1, 1, 2, 2};
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, s), InvalidArgument, "the v domain [1, 1] must not be empty");
  s.knots_v = {};
  s.weights = std::vector<double>(16, 1.0);
  s.weights[5] = -1;
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, s), InvalidArgument, "weights must be positive and finite (weights[5]=-1)");
  s.weights = {};
  s.periodic_u = true;
  s.knots_u = {0, 1, 2};
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, s), InvalidArgument,
                   "periodic knots_u are the breakpoints of one period: need points along u + 1 values (expected 5, got 3)");
  s.knots_u = {0, 1, 1, 2, 3};
  CHECK_GEOM_ERROR(BSplineSurface(g, 4, 4, s), InvalidArgument, "periodic knots_u must be strictly increasing");
  const BSplineSurface ok(g, 4, 4, 3, 3);
  CHECK_GEOM_ERROR(ok.evaluate(0.5, 1.5), DomainError, "BSplineSurface::evaluate: v=1.5 outside the domain [0, 1]");
  CHECK_GEOM_ERROR(ok.derivatives(-1, 0.5, 1), DomainError, "BSplineSurface::derivatives: u=-1 outside the domain [0, 1]");
  CHECK_GEOM_ERROR(ok.derivatives(0.5, 0.5, -1), InvalidArgument, "order must be in [0, 1024] (order=-1)");
  std::vector<double> a = {0.1, 0.2}, b = {0.1};
  std::vector<vec3> out(2);
  CHECK_GEOM_ERROR(ok.evaluate(a, b, out), InvalidArgument, "us, vs and out must have the same size (us=2, vs=1, out=2)");
  std::vector<vec3> out3(3);
  CHECK_GEOM_ERROR(ok.evaluate_grid(a, a, out3), InvalidArgument,
                   "evaluate_grid: out.size() must equal us.size()*vs.size() (us=2, vs=2, out=3)");
  CHECK_GEOM_ERROR(ok.normals(a, b, out), InvalidArgument, "normals: us, vs and out must have the same size");
  CHECK_GEOM_ERROR(ok.insert_knot_u(0.5, 4), InvalidArgument,
                   "BSplineSurface::insert_knot_u: multiplicity of t=0.5 would exceed the degree (0 + 4 > 3)");
  CHECK_GEOM_ERROR(ok.elevate_degree(0, -1), InvalidArgument, "times must be >= 0 (times_u=0, times_v=-1)");
  CHECK_GEOM_ERROR(ok.split_v(0.0), DomainError, "split: t must lie inside the domain (0, 1) (t=0)");
  CHECK_GEOM_ERROR(ok.iso_curve_u(2.0), DomainError, "iso_curve_u: v=2 outside the domain [0, 1]");
}
