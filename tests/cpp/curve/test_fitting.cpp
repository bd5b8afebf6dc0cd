#include <numbers>

#include <geom/curve/basis.hpp>
#include <geom/curve/fitting.hpp>

#include "curve_test_util.hpp"
#include "support/test_support.hpp"

using namespace geom;

namespace {
std::vector<double> chord_params(const std::vector<vec3>& Q, bool centripetal) {
  std::vector<double> u(Q.size(), 0.0);
  double tot = 0;
  for (std::size_t k = 1; k < Q.size(); ++k) {
    const double l = glm::length(Q[k] - Q[k - 1]);
    tot += centripetal ? std::sqrt(l) : l;
    u[k] = tot;
  }
  for (double& v : u) v /= tot;
  return u;
}
}  // namespace

TEST_CASE("interpolate: the curve passes through its points", "[curve]") {
  const int p = GENERATE(1, 2, 3, 5);
  const auto par = GENERATE(Parametrization::ChordLength, Parametrization::Centripetal, Parametrization::Uniform);
  const auto Q = curvetest::helix(12);
  InterpolationOptions o;
  o.degree = p;
  o.parametrization = par;
  const auto c = interpolate(Q, o);
  CHECK(c.control_points().size() == Q.size());
  std::vector<double> u;
  if (par == Parametrization::Uniform) u = test::linspace(0, 1, 12);
  else u = chord_params(Q, par == Parametrization::Centripetal);
  for (std::size_t k = 0; k < Q.size(); ++k) CHECK(curvetest::rel_err(c.evaluate(u[k]), Q[k]) < 1e-12);
}

TEST_CASE("interpolate: end tangents", "[curve]") {
  const auto Q = curvetest::helix(6);
  InterpolationOptions o;
  o.start_tangent = vec3(1, 2, 0);
  o.end_tangent = vec3(0, -1, 3);
  const auto c = interpolate(Q, o);
  CHECK(c.control_points().size() == Q.size() + 2);
  const auto u = chord_params(Q, false);
  for (std::size_t k = 0; k < Q.size(); ++k) CHECK(curvetest::rel_err(c.evaluate(u[k]), Q[k]) < 1e-12);
  test::require_near(c.derivatives(0.0, 1)[1], *o.start_tangent, 1e-11);
  test::require_near(c.derivatives(1.0, 1)[1], *o.end_tangent, 1e-11);
  // Two points with tangents give a cubic Hermite segment.
  const std::vector<vec3> two = {{0, 0, 0}, {1, 0, 0}};
  const auto h = interpolate(two, o);
  test::require_near(h.evaluate(1.0), two[1], 1e-15);
  test::require_near(h.derivatives(1.0, 1)[1], *o.end_tangent, 1e-12);
}

TEST_CASE("approximate: least squares through the end points", "[curve]") {
  // Samples of a smooth curve; the error drops as control points are added.
  std::vector<vec3> Q;
  for (int i = 0; i <= 200; ++i) {
    const double t = i / 200.0;
    Q.emplace_back(t, std::sin(3 * t), std::cos(2 * t));
  }
  double prev = 1e9;
  for (int n : {6, 10, 20}) {
    const auto c = approximate(Q, n, 3);
    CHECK(c.control_points().size() == static_cast<std::size_t>(n));
    test::require_near(c.evaluate(0.0), Q.front(), 1e-14);
    test::require_near(c.evaluate(1.0), Q.back(), 1e-14);
    const auto u = chord_params(Q, false);
    double err = 0;
    for (std::size_t k = 0; k < Q.size(); ++k) err = std::max(err, glm::length(c.evaluate(u[k]) - Q[k]));
    CHECK(err < prev);
    prev = err;
  }
  CHECK(prev < 1e-4);
  // A cubic polynomial curve is reproduced exactly by any cubic least-squares fit.
  std::vector<vec3> cub;
  for (int i = 0; i <= 30; ++i) cub.emplace_back(i / 30.0, 0.0, 0.0);
  const auto lc = approximate(cub, 5, 3);
  for (double t : test::linspace(0, 1, 11)) CHECK(std::fabs(lc.evaluate(t).y) < 1e-14);
  // n_control == number of points interpolates.
  const auto same = approximate(std::vector<vec3>(Q.begin(), Q.begin() + 8), 8, 3);
  CHECK(same.control_points().size() == 8);
}

TEST_CASE("fitting: invalid input", "[curve]") {
  const auto Q = curvetest::helix(5);
  InterpolationOptions o;
  o.degree = 0;
  CHECK_GEOM_ERROR(interpolate(Q, o), InvalidArgument, "interpolate: degree must be >= 1 (degree=0)");
  o.degree = 5;
  CHECK_GEOM_ERROR(interpolate(Q, o), InvalidArgument, "interpolate: need at least 6 points for degree 5 (got 5)");
  o.degree = 3;
  o.start_tangent = vec3(1, 0, 0);
  CHECK_GEOM_ERROR(interpolate(Q, o), InvalidArgument, "interpolate: give both end tangents or none");
  o.start_tangent.reset();
  std::vector<vec3> dup = Q;
  dup[2] = dup[1];
  CHECK_GEOM_ERROR(interpolate(dup, o), InvalidArgument, "interpolate: consecutive points must differ (points[1] == points[2]");
  std::vector<vec3> nan = Q;
  nan[3].z = NAN;
  CHECK_GEOM_ERROR(interpolate(nan, o), InvalidArgument, "interpolate: points must be finite (points[3]=");
  CHECK_GEOM_ERROR(approximate(Q, 3, 3), InvalidArgument, "approximate: n_control must be at least degree+1 (n_control=3, degree=3)");
  CHECK_GEOM_ERROR(approximate(Q, 9, 3), InvalidArgument, "n_control must not exceed the number of points (n_control=9, points=5)");
  CHECK_GEOM_ERROR(approximate(Q, 4, 0), InvalidArgument, "approximate: degree must be >= 1 (degree=0)");
}
