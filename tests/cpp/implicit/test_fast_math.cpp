// The vectorized sin/cos of the point evaluator stay within 2 ulps of libm.
#include <cmath>
#include <limits>
#include <vector>

#include <geom/implicit/implicit.hpp>

#include "support/test_support.hpp"

using namespace geom;

namespace {
double ulps(double a, double b) {
  if (a == b) return 0.0;
  const double scale = std::max(std::fabs(b), std::numeric_limits<double>::min());
  return std::fabs(a - b) / (scale * std::numeric_limits<double>::epsilon());
}
}  // namespace

TEST_CASE("PointEvaluator: sin and cos match libm to 2 ulps", "[implicit]") {
  PointEvaluator s(compile(sin(x())));
  PointEvaluator c(compile(cos(x())));
  std::vector<double> xs;
  for (double scale : {1e-300, 1e-8, 1.0, 10.0, 1e3, 1e5, 1e6, 1e7, 1e12}) {
    for (int i = 0; i < 4000; ++i) xs.push_back(test::uniform(-scale, scale));
  }
  for (double v : {0.0, -0.0, 1.5707963267948966, 3.141592653589793, 1e6 + 0.5, 1048576.0})
    xs.push_back(v);
  std::vector<double> zeros(xs.size(), 0.0), os(xs.size()), oc(xs.size());
  s.eval(xs.data(), zeros.data(), zeros.data(), os.data(), xs.size());
  c.eval(xs.data(), zeros.data(), zeros.data(), oc.data(), xs.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    // Near a zero of the function relative ulps blow up: measure in units of
    // the argument's magnitude there (absolute error ~ ulp(1)).
    const double rs = std::sin(xs[i]), rc = std::cos(xs[i]);
    const double es = std::fabs(rs) > 1e-3 ? ulps(os[i], rs) : std::fabs(os[i] - rs) / 2.2e-16;
    const double ec = std::fabs(rc) > 1e-3 ? ulps(oc[i], rc) : std::fabs(oc[i] - rc) / 2.2e-16;
    worst = std::max({worst, es, ec});
    INFO("x = " << xs[i] << " sin " << os[i] << " vs " << rs << ", cos " << oc[i] << " vs " << rc);
    REQUIRE(es <= 2.0);
    REQUIRE(ec <= 2.0);
  }
  // Next to the zeros (doubles nearest k·π/2), relative to the tiny values
  // themselves: the reduction must carry π/2 to well beyond double precision
  // (a missing last part gave cos(321307.9594422229) 2.8e6 ulps off).
  std::vector<double> zs;
  for (double k : {1.0, 2.0, 3.0, 29.0, 1000.0, 204551.0, 204552.0, 667000.0})
    zs.push_back(k * 1.5707963267948966);
  zs.push_back(45.553093477052);
  zs.push_back(321307.9594422229);
  std::vector<double> zz(zs.size(), 0.0), zsin(zs.size()), zcos(zs.size());
  s.eval(zs.data(), zz.data(), zz.data(), zsin.data(), zs.size());
  c.eval(zs.data(), zz.data(), zz.data(), zcos.data(), zs.size());
  for (std::size_t i = 0; i < zs.size(); ++i) {
    INFO("x = " << zs[i] << " sin " << zsin[i] << " vs " << std::sin(zs[i]) << ", cos " << zcos[i] << " vs "
                << std::cos(zs[i]));
    CHECK(ulps(zsin[i], std::sin(zs[i])) <= 2.0);
    CHECK(ulps(zcos[i], std::cos(zs[i])) <= 2.0);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(std::isnan(s.eval(vec3(nan, 0, 0))));
  CHECK(std::isnan(c.eval(vec3(std::numeric_limits<double>::infinity(), 0, 0))));
}
