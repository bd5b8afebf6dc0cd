#pragma once
// Sin and cos over arrays (the block evaluator's hot path for trigonometric
// fields such as the gyroid). Cody–Waite reduction by π/2 in four parts
// (the first three of at most 33 bits: exact products), then the classic
// minimax kernels on [−π/4, π/4] with the cancellation-free form of cos. Maximum error about 1 ulp for |x| < 2^20;
// larger arguments are recomputed with std::sin/std::cos, so the result is
// always within 2 ulps of the true value (checked in tests).

#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace geom::detail {

inline constexpr double kFastTrigLimit = 1048576.0;  // 2^20

// Shared reduction + kernels: sin into `s` and/or cos into `c` (null: not
// wanted; sin and cos of the same argument share the reduction).
inline void sincos_array(const double* __restrict a, double* __restrict s, double* __restrict c, std::size_t n) {
  constexpr double two_over_pi = 0.63661977236758134308;
  // π/2 in three parts of at most 33 significant bits (fdlibm's pio2_1,
  // pio2_2, pio2_3) and a fourth: k · p1, k · p2 and k · p3 are exact for
  // |k| < 2^20, so no fused multiply-add is needed (the baseline x86-64
  // target has no FMA instruction: std::fma is a library call there).
  constexpr double p1 = 1.57079632673412561417e+00;
  constexpr double p2 = 6.07710050630396597660e-11;
  constexpr double p3 = 2.02226624871116645580e-21;
  constexpr double p4 = 8.47842766036889956997e-32;  // π/2 − (p1 + p2 + p3) (pio2_3t)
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
    const std::int64_t q = std::bit_cast<std::int64_t>(km);
    double r = x - k * p1;  // exact (Sterbenz: |r| <= π/4 + small)
    r = r - k * p2;
    r = r - k * p3;  // exact too near a zero (Sterbenz again)
    r = r - k * p4;  // the remainder: sin and cos stay ~1 ulp near their zeros
    const double z = r * r;
    const double ps = s2 + z * (s3 + z * (s4 + z * (s5 + z * s6)));
    const double sn = r + r * z * (s1 + z * ps);
    const double pc = z * (c1 + z * (c2 + z * (c3 + z * (c4 + z * (c5 + z * c6)))));
    const double hz = 0.5 * z;
    const double w = 1.0 - hz;
    const double cs = w + (((1.0 - w) - hz) + z * pc);
    // Quadrant: sin(x) = (sin r, cos r, −sin r, −cos r)[q mod 4]; cos(x) = sin(x + π/2).
    if (s) {
      const double v = (q & 1) ? cs : sn;
      s[i] = (q & 2) ? -v : v;
    }
    if (c) {
      const std::int64_t qc = q + 1;
      const double v = (qc & 1) ? cs : sn;
      c[i] = (qc & 2) ? -v : v;
    }
  }
  if (large) {
    for (std::size_t i = 0; i < n; ++i)
      if (!(std::fabs(a[i]) < kFastTrigLimit)) {
        if (s) s[i] = std::sin(a[i]);
        if (c) c[i] = std::cos(a[i]);
      }
  }
}

// One of them; `want_cos` selects the function.
template <bool want_cos>
inline void trig_array(const double* __restrict a, double* __restrict o, std::size_t n) {
  sincos_array(a, want_cos ? nullptr : o, want_cos ? o : nullptr, n);
}

}  // namespace geom::detail
