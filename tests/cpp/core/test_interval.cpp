#include <geom/core/interval.hpp>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>

#include "support/test_support.hpp"

using geom::Interval;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Random intervals, including the awkward ones: point, straddling zero,
// huge, tiny, one-sided infinite.
Interval random_interval(int kind) {
  const double a = test::uniform(-10, 10), b = test::uniform(-10, 10);
  switch (kind % 6) {
    case 0: return {std::min(a, b), std::max(a, b)};
    case 1: return Interval(a);
    case 2: return {-std::fabs(a), std::fabs(b)};
    case 3: return {std::min(a, b) * 1e-12, std::max(a, b) * 1e-12};
    case 4: return {std::min(a, b) * 1e12, std::max(a, b) * 1e12};
    default: return {std::min(a, b), std::max(a, b) + 1e-15};
  }
}

// Samples of x: both ends, and points between.
std::vector<double> samples(const Interval& x, int n = 25) {
  std::vector<double> v{x.lo, x.hi};
  for (int i = 0; i < n; ++i) v.push_back(x.lo + (x.hi - x.lo) * test::uniform(0, 1));
  return v;
}

void check_unary(const char* name, const std::function<Interval(Interval)>& fi,
                 const std::function<double(double)>& f,
                 const std::function<bool(double)>& in_domain = [](double) { return true; }) {
  for (int trial = 0; trial < 3000; ++trial) {
    const Interval x = random_interval(trial);
    const Interval r = fi(x);
    for (double v : samples(x)) {
      if (!in_domain(v)) continue;
      const double y = f(v);
      if (std::isnan(y)) continue;
      INFO(name << " on [" << x.lo << ", " << x.hi << "] at " << v << " = " << y
                << " not in [" << r.lo << ", " << r.hi << "]");
      REQUIRE(r.contains(y));
    }
  }
}

void check_binary(const char* name, const std::function<Interval(Interval, Interval)>& fi,
                  const std::function<double(double, double)>& f) {
  for (int trial = 0; trial < 3000; ++trial) {
    const Interval x = random_interval(trial), y = random_interval(trial / 6 + trial);
    const Interval r = fi(x, y);
    for (double a : samples(x, 8))
      for (double b : samples(y, 8)) {
        const double v = f(a, b);
        if (std::isnan(v) || std::isinf(v)) continue;
        INFO(name << " on [" << x.lo << ", " << x.hi << "] x [" << y.lo << ", " << y.hi
                  << "] at (" << a << ", " << b << ") = " << v << " not in [" << r.lo
                  << ", " << r.hi << "]");
        REQUIRE(r.contains(v));
      }
  }
}

}  // namespace

TEST_CASE("Interval: arithmetic contains every sampled result", "[core]") {
  check_binary("+", [](Interval a, Interval b) { return a + b; }, std::plus<>());
  check_binary("-", [](Interval a, Interval b) { return a - b; }, std::minus<>());
  check_binary("*", [](Interval a, Interval b) { return a * b; }, std::multiplies<>());
  check_binary("/", [](Interval a, Interval b) { return a / b; }, std::divides<>());
  check_binary("min", [](Interval a, Interval b) { return geom::min(a, b); },
               [](double a, double b) { return std::min(a, b); });
  check_binary("max", [](Interval a, Interval b) { return geom::max(a, b); },
               [](double a, double b) { return std::max(a, b); });
  check_binary("atan2", [](Interval a, Interval b) { return geom::atan2(a, b); },
               [](double a, double b) { return std::atan2(a, b); });
}

TEST_CASE("Interval: functions contain every sampled result", "[core]") {
  check_unary("neg", [](Interval a) { return -a; }, [](double v) { return -v; });
  check_unary("abs", [](Interval a) { return geom::abs(a); }, [](double v) { return std::fabs(v); });
  check_unary("square", [](Interval a) { return geom::square(a); }, [](double v) { return v * v; });
  check_unary("sqrt", [](Interval a) { return geom::sqrt(a); }, [](double v) { return std::sqrt(v); },
              [](double v) { return v >= 0; });
  check_unary("exp", [](Interval a) { return geom::exp(a); }, [](double v) { return std::exp(v); });
  check_unary("log", [](Interval a) { return geom::log(a); }, [](double v) { return std::log(v); },
              [](double v) { return v > 0; });
  check_unary("sin", [](Interval a) { return geom::sin(a); }, [](double v) { return std::sin(v); });
  check_unary("cos", [](Interval a) { return geom::cos(a); }, [](double v) { return std::cos(v); });
  for (int n : {-3, -2, -1, 0, 1, 2, 3, 4, 5, 7}) {
    check_unary("pow", [n](Interval a) { return geom::pow(a, n); },
                [n](double v) { return std::pow(v, n); });
  }
  check_unary("pow 2.5", [](Interval a) { return geom::pow(a, 2.5); },
              [](double v) { return std::pow(v, 2.5); }, [](double v) { return v >= 0; });
  check_unary("clamp", [](Interval a) { return geom::clamp(a, -1.0, 2.0); },
              [](double v) { return std::clamp(v, -1.0, 2.0); });
}

TEST_CASE("Interval: bounds are rounded outward", "[core]") {
  // 0.1 + 0.2 is not representable: the exact sum lies strictly between the
  // two neighbours of the rounded result, so the interval must not be a point.
  const Interval s = Interval(0.1) + Interval(0.2);
  CHECK(s.lo < 0.1 + 0.2);
  CHECK(s.hi > 0.1 + 0.2);
  CHECK(s.width() < 1e-15);
  const Interval q = Interval(1.0) / Interval(3.0);
  CHECK(q.lo < 1.0 / 3.0);
  CHECK(q.hi > 1.0 / 3.0);
}

TEST_CASE("Interval: tight results for monotone cases", "[core]") {
  const Interval a(1, 2), b(3, 5);
  CHECK((a + b).lo == Approx(4));
  CHECK((a + b).hi == Approx(7));
  CHECK((a - b).lo == Approx(-4));
  CHECK((a - b).hi == Approx(-1));
  CHECK((Interval(-2, 3) * Interval(-1, 4)).lo == Approx(-8));
  CHECK((Interval(-2, 3) * Interval(-1, 4)).hi == Approx(12));
  CHECK(geom::square(Interval(-2, 1)).lo == 0.0);
  CHECK(geom::square(Interval(-2, 1)).hi == Approx(4));
  CHECK(geom::abs(Interval(-3, 1)) == Interval(0, 3));
  CHECK(geom::sin(Interval(0, std::numbers::pi)).hi == 1.0);
  CHECK(geom::sin(Interval(0, std::numbers::pi)).lo == Approx(0).margin(1e-12));
  CHECK(geom::cos(Interval(0, 2 * std::numbers::pi + 1)) == Interval(-1, 1));
  CHECK(geom::sin(Interval(0.1, 0.2)).lo == Approx(std::sin(0.1)));
  CHECK(geom::sin(Interval(0.1, 0.2)).hi == Approx(std::sin(0.2)));
  CHECK(geom::pow(Interval(-2, 1), 3).lo == Approx(-8));
  CHECK(geom::pow(Interval(-2, 1), 4).hi == Approx(16));
  CHECK(geom::pow(Interval(-2, 1), 4).lo == 0.0);
}

TEST_CASE("Interval: division by an interval containing zero is the whole line", "[core]") {
  CHECK(Interval(1, 2) / Interval(-1, 1) == Interval::whole());
  CHECK(Interval(1, 2) / Interval(0, 1) == Interval::whole());
  CHECK(Interval(1, 2) / Interval(0.0) == Interval::whole());
  CHECK(geom::pow(Interval(-1, 1), -2) == Interval::whole());
  const Interval r = Interval(1, 2) / Interval(2, 4);
  CHECK(r.lo == Approx(0.25));
  CHECK(r.hi == Approx(1.0));
}

TEST_CASE("Interval: empty, infinite and zero-width edge cases", "[core]") {
  const Interval e = Interval::empty();
  CHECK(e.is_empty());
  CHECK((e + Interval(1, 2)).is_empty());
  CHECK((Interval(1, 2) * e).is_empty());
  CHECK((e / Interval(1, 2)).is_empty());
  CHECK(geom::sqrt(e).is_empty());
  CHECK(geom::sin(e).is_empty());
  CHECK(geom::min(e, Interval(0)).is_empty());
  CHECK(geom::hull(e, Interval(1, 2)) == Interval(1, 2));
  CHECK(geom::intersect(Interval(0, 1), Interval(2, 3)).is_empty());
  CHECK_FALSE(e.contains(0.0));
  CHECK(Interval(0, 1).contains(e));

  // Infinite bounds never produce NaN bounds.
  const Interval w = Interval::whole();
  const Interval p = w * Interval(0.0);
  CHECK(p.contains(0.0));
  CHECK(p.width() < 1e-300);  // only the outward rounding of an exact 0
  const Interval d = w - w;
  CHECK(d == Interval::whole());
  CHECK((Interval(0, kInf) * Interval(-1, 1)) == Interval::whole());
  CHECK(geom::exp(Interval(-kInf, 0)).lo == 0.0);
  CHECK(geom::sin(Interval(0, kInf)) == Interval(-1, 1));
  CHECK((Interval(kInf, kInf) / Interval(kInf, kInf)) == Interval::whole());

  // Zero width: the point itself is inside the result.
  const Interval z(2.0);
  CHECK(geom::sqrt(z).contains(std::sqrt(2.0)));
  CHECK(geom::exp(z).contains(std::exp(2.0)));
  CHECK(geom::sqrt(Interval(-4, -1)).is_empty());
  CHECK(geom::sqrt(Interval(-1, 4)).lo == 0.0);
  CHECK(geom::log(Interval(0, 1)).lo == -kInf);
}
