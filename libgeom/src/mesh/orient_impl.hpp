#pragma once
// Certified floating-point orientation signs (Shewchuk's first error bound):
// the sign of the 2-D orientation determinant when rounding cannot have
// changed it, else 0 (the caller then decides with exact predicates).

#include <cmath>

#include <geom/core/types.hpp>

namespace geom::detail {

/// Sign of det[b − a, c − a] for the 2-D points a, b, c, or 0 when not
/// certified (also for products so small that they may have underflowed:
/// the bound assumes none).
inline int orient2d_sign(const vec2& a, const vec2& b, const vec2& c) {
  const double l = (b.x - a.x) * (c.y - a.y), r = (b.y - a.y) * (c.x - a.x);
  const double det = l - r, bound = 3.3306690738754716e-16 * (std::fabs(l) + std::fabs(r));
  if (!(bound > 1e-290)) return 0;
  return det > bound ? 1 : det < -bound ? -1 : 0;
}

/// The same for 3-D points projected onto the plane of axes (i, j).
inline int orient2d_sign(const vec3& a, const vec3& b, const vec3& c, int i, int j) {
  return orient2d_sign(vec2(a[i], a[j]), vec2(b[i], b[j]), vec2(c[i], c[j]));
}

}  // namespace geom::detail
