#pragma once
// Point-triangle distance tests of the coarsening (flat nodes and
// collapses): header-only, on GLM alone.

#include <algorithm>
#include <cmath>

#include <geom/core/types.hpp>

namespace geom::detail {

/// Squared distance from p to the triangle abc (closest-point regions).
inline double dist2_point_triangle(const vec3& p, const vec3& a, const vec3& b, const vec3& c) {
  const auto len2 = [](const vec3& v) { return glm::dot(v, v); };
  const vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return len2(ap);
  const vec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return len2(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return len2(p - (a + (d1 / (d1 - d3)) * ab));
  const vec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return len2(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return len2(p - (a + (d2 / (d2 - d6)) * ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return len2(p - (b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)));
  const double denom = 1.0 / (va + vb + vc);
  return len2(p - (a + ab * (vb * denom) + ac * (vc * denom)));
}

/// A triangle prepared for many "is p within r of it?" questions, with the
/// answer of dist2_point_triangle(p, a, b, c) <= r2 but cheaper for most
/// points: a point farther than r from the triangle's plane is farther from
/// the triangle; one whose projection is well inside it is exactly its plane
/// distance away. Points within 1e-9 (relative) of either border, and every
/// point of a sliver (whose barycentric coordinates lose digits), get the
/// exact distance, so rounding cannot change an answer.
class NearTriangle {
 public:
  NearTriangle(const vec3& a, const vec3& b, const vec3& c) : a_(a), b_(b), c_(c) {
    e0_ = b - a;
    e1_ = c - a;
    n_ = glm::cross(e0_, e1_);
    const double nn = glm::dot(n_, n_);
    const double e2 = std::max({glm::dot(e0_, e0_), glm::dot(e1_, e1_), glm::dot(c - b, c - b)});
    d00_ = glm::dot(e0_, e0_);
    d01_ = glm::dot(e0_, e1_);
    d11_ = glm::dot(e1_, e1_);
    // (Well conditioned: area at least 1e-3 of the longest edge squared.)
    quick_ = nn >= 1e-6 * e2 * e2 && nn > 0.0 && std::isfinite(nn);
    inv_nn_ = quick_ ? 1.0 / nn : 0.0;
    inv_den_ = quick_ ? 1.0 / (d00_ * d11_ - d01_ * d01_) : 0.0;
  }

  bool within(const vec3& p, double r2) const {
    if (quick_) {
      constexpr double kTie = 1e-9;
      const vec3 ap = p - a_;
      const double s = glm::dot(n_, ap);
      const double plane2 = s * s * inv_nn_;
      if (plane2 > r2 * (1.0 + kTie)) return false;
      if (plane2 <= r2 * (1.0 - kTie)) {
        const double d20 = glm::dot(ap, e0_), d21 = glm::dot(ap, e1_);
        const double v = (d11_ * d20 - d01_ * d21) * inv_den_, w = (d00_ * d21 - d01_ * d20) * inv_den_;
        if (v >= kTie && w >= kTie && v + w <= 1.0 - kTie) return true;
      }
    }
    return dist2_point_triangle(p, a_, b_, c_) <= r2;
  }

 private:
  vec3 a_, b_, c_, e0_, e1_, n_;
  double inv_nn_ = 0.0, d00_ = 0.0, d01_ = 0.0, d11_ = 0.0, inv_den_ = 0.0;
  bool quick_ = false;
};

}  // namespace geom::detail
