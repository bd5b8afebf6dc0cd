#pragma once
// Branch-free sin and cos over arrays, written so that GCC vectorizes the
// loops (the block evaluator's hot path for trigonometric fields such as
// the gyroid). Cody–Waite reduction by π/2 in three parts with fused
// multiply-adds, then the classic minimax kernels on [−π/4, π/4] with the
// cancellation-free form of cos. Maximum error about 1 ulp for |x| < 2^20;
// larger arguments are recomputed with std::sin/std::cos, so the result is
// always within 2 ulps of the true value (checked in tests).

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace geom::detail {

inline constexpr double kFastTrigLimit = 1048576.0;  // 2^20

// Shared reduction + kernels; `want_cos` selects the function.
template <bool want_cos>
inline void trig_array(const double* __restrict a, double* __restrict o, std::size_t n) {
  constexpr double two_over_pi = 0.63661977236758134308;
  constexpr double p1 = 1.5707963267948966192;     // π/2 rounded
  constexpr double p2 = 6.123233995736766036e-17;  // π/2 − p1 rounded
  constexpr double p3 = -1.4973849048591698e-33;   // the next part
  constexpr double magic = 6755399441055744.0;     // 1.5 · 2^52: rounds to integer
  constexpr double s1 = -1.66666666666666324348e-01, s2 = 8.33333333332248946124e-03,
                   s3 = -1.98412698298579493134e-04, s4 = 2.75573137070700676789e-06,
                   s5 = -2.50507602534068634195e-08, s6 = 1.58969099521155010221e-10;
  constexpr double c1 = 4.16666666666666019037e-02, c2 = -1.38888888888741095749e-03,
                   c3 = 2.48015872894767294178e-05, c4 = -2.75573143513906633035e-07,
                   c5 = 2.08757232129817482790e-09, c6 = -1.13596475577881948265e-11;
  bool large = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = a[i];
    large |= !(std::fabs(x) < kFastTrigLimit);
    const double km = x * two_over_pi + magic;
    const double k = km - magic;
    const std::int64_t q = std::bit_cast<std::int64_t>(km) + (want_cos ? 1 : 0);
    double r = std::fma(-k, p1, x);
    r = std::fma(-k, p2, r);
    r = std::fma(-k, p3, r);
    const double z = r * r;
    const double ps = s2 + z * (s3 + z * (s4 + z * (s5 + z * s6)));
    const double sn = r + r * z * (s1 + z * ps);
    const double pc = z * (c1 + z * (c2 + z * (c3 + z * (c4 + z * (c5 + z * c6)))));
    const double hz = 0.5 * z;
    const double w = 1.0 - hz;
    const double cs = w + (((1.0 - w) - hz) + z * pc);
    // Quadrant: sin(x) = (sin r, cos r, −sin r, −cos r)[q mod 4]; cos(x) = sin(x + π/2).
    const double v = (q & 1) ? cs : sn;
    o[i] = (q & 2) ? -v : v;
  }
  if (large) {
    for (std::size_t i = 0; i < n; ++i)
      if (!(std::fabs(a[i]) < kFastTrigLimit)) o[i] = want_cos ? std::cos(a[i]) : std::sin(a[i]);
  }
}

}  // namespace geom::detail
