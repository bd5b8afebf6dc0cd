#pragma once
/// @file
/// Conservative interval arithmetic on doubles.
///
/// Every operation returns an interval that contains the exact range of the
/// operation over its arguments: bounds are rounded outward (by at least one
/// ulp, more for library functions whose error exceeds half an ulp), so the
/// results hold even though the hardware rounds to nearest.
///
/// Conventions: the empty interval has lo = +inf, hi = -inf and propagates
/// through every operation; a NaN bound never escapes (it widens to the whole
/// line); division by an interval that contains 0 gives the whole line; sqrt
/// and log clip their argument to their domain (sqrt of [-1, 4] is [0, 2],
/// sqrt of [-4, -1] is empty). Cost: O(1) per operation.

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace geom {

struct Interval {
  double lo = 0.0;
  double hi = 0.0;

  constexpr Interval() = default;
  /// The point interval [v, v].
  constexpr Interval(double v) : lo(v), hi(v) {}  // NOLINT: implicit by design
  constexpr Interval(double l, double h) : lo(l), hi(h) {}

  [[nodiscard]] static constexpr Interval empty() noexcept {
    return {std::numeric_limits<double>::infinity(),
            -std::numeric_limits<double>::infinity()};
  }
  [[nodiscard]] static constexpr Interval whole() noexcept {
    return {-std::numeric_limits<double>::infinity(),
            std::numeric_limits<double>::infinity()};
  }

  [[nodiscard]] constexpr bool is_empty() const noexcept { return !(lo <= hi); }
  [[nodiscard]] constexpr bool contains(double v) const noexcept {
    return lo <= v && v <= hi;
  }
  [[nodiscard]] constexpr bool contains(const Interval& o) const noexcept {
    return o.is_empty() || (lo <= o.lo && o.hi <= hi);
  }
  [[nodiscard]] constexpr double width() const noexcept {
    return is_empty() ? 0.0 : hi - lo;
  }
  [[nodiscard]] constexpr double mid() const noexcept { return 0.5 * (lo + hi); }
  /// True when every value is < 0 (resp. > 0).
  [[nodiscard]] constexpr bool negative() const noexcept { return hi < 0.0; }
  [[nodiscard]] constexpr bool positive() const noexcept { return lo > 0.0; }

  friend constexpr bool operator==(const Interval& a, const Interval& b) noexcept {
    return (a.is_empty() && b.is_empty()) || (a.lo == b.lo && a.hi == b.hi);
  }
};

namespace detail {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Step a bound outward by about `ulps` units in the last place. Relative step
// plus the smallest subnormal so that 0 moves too; infinities stay put.
inline double round_down(double x, double ulps = 1.0) noexcept {
  if (std::isinf(x)) return x;
  return x - (std::fabs(x) * (ulps * 0x1p-52) + 0x1p-1074);
}
inline double round_up(double x, double ulps = 1.0) noexcept {
  if (std::isinf(x)) return x;
  return x + (std::fabs(x) * (ulps * 0x1p-52) + 0x1p-1074);
}
inline Interval outward(double lo, double hi, double ulps = 1.0) noexcept {
  if (std::isnan(lo)) lo = -kInf;
  if (std::isnan(hi)) hi = kInf;
  return {round_down(lo, ulps), round_up(hi, ulps)};
}
// Product with the interval convention 0 * inf = 0.
inline double mul0(double a, double b) noexcept {
  return (a == 0.0 || b == 0.0) ? 0.0 : a * b;
}
}  // namespace detail

inline Interval hull(const Interval& a, const Interval& b) noexcept {
  if (a.is_empty()) return b;
  if (b.is_empty()) return a;
  return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}
inline Interval intersect(const Interval& a, const Interval& b) noexcept {
  const Interval r{std::max(a.lo, b.lo), std::min(a.hi, b.hi)};
  return r.is_empty() ? Interval::empty() : r;
}

inline Interval operator-(const Interval& a) noexcept {
  return a.is_empty() ? a : Interval{-a.hi, -a.lo};
}
inline Interval operator+(const Interval& a, const Interval& b) noexcept {
  if (a.is_empty() || b.is_empty()) return Interval::empty();
  return detail::outward(a.lo + b.lo, a.hi + b.hi);
}
inline Interval operator-(const Interval& a, const Interval& b) noexcept {
  if (a.is_empty() || b.is_empty()) return Interval::empty();
  return detail::outward(a.lo - b.hi, a.hi - b.lo);
}
inline Interval operator*(const Interval& a, const Interval& b) noexcept {
  using detail::mul0;
  if (a.is_empty() || b.is_empty()) return Interval::empty();
  const double p1 = mul0(a.lo, b.lo), p2 = mul0(a.lo, b.hi);
  const double p3 = mul0(a.hi, b.lo), p4 = mul0(a.hi, b.hi);
  return detail::outward(std::min({p1, p2, p3, p4}), std::max({p1, p2, p3, p4}));
}
inline Interval operator/(const Interval& a, const Interval& b) noexcept {
  if (a.is_empty() || b.is_empty()) return Interval::empty();
  if (b.lo <= 0.0 && b.hi >= 0.0) return Interval::whole();
  const double q1 = a.lo / b.lo, q2 = a.lo / b.hi;
  const double q3 = a.hi / b.lo, q4 = a.hi / b.hi;
  // inf/inf gives NaN, which outward() widens to the whole line.
  if (std::isnan(q1) || std::isnan(q2) || std::isnan(q3) || std::isnan(q4))
    return Interval::whole();
  return detail::outward(std::min({q1, q2, q3, q4}), std::max({q1, q2, q3, q4}));
}
inline Interval& operator+=(Interval& a, const Interval& b) noexcept { return a = a + b; }
inline Interval& operator-=(Interval& a, const Interval& b) noexcept { return a = a - b; }
inline Interval& operator*=(Interval& a, const Interval& b) noexcept { return a = a * b; }
inline Interval& operator/=(Interval& a, const Interval& b) noexcept { return a = a / b; }

inline Interval abs(const Interval& a) noexcept {
  if (a.is_empty()) return a;
  if (a.lo >= 0.0) return a;
  if (a.hi <= 0.0) return -a;
  return {0.0, std::max(-a.lo, a.hi)};
}
inline Interval square(const Interval& a) noexcept {
  if (a.is_empty()) return a;
  const Interval m = abs(a);
  return {std::max(0.0, detail::round_down(m.lo * m.lo)),
          detail::round_up(m.hi * m.hi)};
}
inline Interval sqrt(const Interval& a) noexcept {
  if (a.is_empty() || a.hi < 0.0) return Interval::empty();
  const double lo = std::max(a.lo, 0.0);
  return {std::max(0.0, detail::round_down(std::sqrt(lo))),
          detail::round_up(std::sqrt(a.hi))};
}
inline Interval min(const Interval& a, const Interval& b) noexcept {
  if (a.is_empty() || b.is_empty()) return Interval::empty();
  return {std::min(a.lo, b.lo), std::min(a.hi, b.hi)};
}
inline Interval max(const Interval& a, const Interval& b) noexcept {
  if (a.is_empty() || b.is_empty()) return Interval::empty();
  return {std::max(a.lo, b.lo), std::max(a.hi, b.hi)};
}
/// clamp(a, l, h) = min(max(a, l), h) for l <= h.
inline Interval clamp(const Interval& a, double l, double h) noexcept {
  return min(max(a, Interval(l)), Interval(h));
}
inline Interval exp(const Interval& a) noexcept {
  if (a.is_empty()) return a;
  return {std::max(0.0, detail::round_down(std::exp(a.lo), 2.0)),
          detail::round_up(std::exp(a.hi), 2.0)};
}
/// Natural log; the argument is clipped to [0, inf) and log(0) = -inf.
inline Interval log(const Interval& a) noexcept {
  if (a.is_empty() || a.hi < 0.0) return Interval::empty();
  const double lo = a.lo <= 0.0 ? -detail::kInf : detail::round_down(std::log(a.lo), 2.0);
  const double hi = a.hi == 0.0 ? -detail::kInf : detail::round_up(std::log(a.hi), 2.0);
  return {lo, hi};
}

namespace detail {
// Range of sin over [lo, hi] where `shift` turns the function into sin
// (0 for sin, pi/2 for cos, cos(x) = sin(x + pi/2)).
inline Interval sin_range(double lo, double hi, double shift) noexcept {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  if (!(hi - lo < two_pi) || !std::isfinite(lo) || !std::isfinite(hi))
    return {-1.0, 1.0};
  // Slack makes the extremum test conservative against rounding in the
  // shifted, scaled arguments: including an extremum only loosens the bound.
  const double slack = 1e-9 * (1.0 + std::max(std::fabs(lo), std::fabs(hi)));
  const double a = lo + shift - slack, b = hi + shift + slack;
  const auto has = [&](double phase) {  // some k with a <= phase + 2 pi k <= b
    return std::ceil((a - phase) / two_pi) <= std::floor((b - phase) / two_pi);
  };
  const double f1 = shift == 0.0 ? std::sin(lo) : std::cos(lo);
  const double f2 = shift == 0.0 ? std::sin(hi) : std::cos(hi);
  double l = std::min(f1, f2), h = std::max(f1, f2);
  l = round_down(l, 4.0) - 0x1p-60;
  h = round_up(h, 4.0) + 0x1p-60;
  if (has(std::numbers::pi / 2)) h = 1.0;
  if (has(-std::numbers::pi / 2)) l = -1.0;
  return {std::max(l, -1.0), std::min(h, 1.0)};
}
}  // namespace detail

inline Interval sin(const Interval& a) noexcept {
  if (a.is_empty()) return a;
  return detail::sin_range(a.lo, a.hi, 0.0);
}
inline Interval cos(const Interval& a) noexcept {
  if (a.is_empty()) return a;
  return detail::sin_range(a.lo, a.hi, std::numbers::pi / 2);
}

/// a^n for an integer n (n < 0 means 1 / a^|n|, with the division rules).
inline Interval pow(const Interval& a, int n) noexcept {
  if (a.is_empty()) return a;
  if (n == 0) return Interval(1.0);
  if (n < 0) return Interval(1.0) / pow(a, -n);
  const auto p = [n](double v) { return std::pow(v, n); };
  if (n % 2 == 1) return detail::outward(p(a.lo), p(a.hi), 4.0);
  const Interval m = abs(a);
  return {std::max(0.0, detail::round_down(p(m.lo), 4.0)),
          detail::round_up(p(m.hi), 4.0)};
}

/// a^p for real p with the base clipped to [0, inf) (as for sqrt).
inline Interval pow(const Interval& a, double p) noexcept {
  if (p == std::floor(p) && std::fabs(p) < 1 << 30) return pow(a, static_cast<int>(p));
  if (a.is_empty() || a.hi < 0.0) return Interval::empty();
  const double lo = std::max(a.lo, 0.0);
  double l = std::pow(lo, p), h = std::pow(a.hi, p);
  if (p < 0.0) std::swap(l, h);
  return {std::max(0.0, detail::round_down(l, 4.0)), detail::round_up(h, 4.0)};
}

/// atan2(y, x) over the box y × x, in [-pi, pi]. Exact up to rounding when the
/// box avoids the origin and the branch cut (x < 0, y = 0); [-pi, pi] otherwise.
inline Interval atan2(const Interval& y, const Interval& x) noexcept {
  if (y.is_empty() || x.is_empty()) return Interval::empty();
  constexpr double pi = std::numbers::pi;
  const Interval full = detail::outward(-pi, pi);
  if (x.lo <= 0.0 && y.lo <= 0.0 && y.hi >= 0.0) return full;  // origin or cut
  if (!std::isfinite(x.lo) || !std::isfinite(x.hi) || !std::isfinite(y.lo) ||
      !std::isfinite(y.hi))
    return full;
  const double c[4] = {std::atan2(y.lo, x.lo), std::atan2(y.lo, x.hi),
                       std::atan2(y.hi, x.lo), std::atan2(y.hi, x.hi)};
  return detail::outward(std::min({c[0], c[1], c[2], c[3]}),
                         std::max({c[0], c[1], c[2], c[3]}), 4.0);
}

}  // namespace geom
