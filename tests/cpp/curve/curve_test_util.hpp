#pragma once
// Shared fixtures of the curve tests.
#include <cmath>
#include <vector>

#include <geom/core/types.hpp>

namespace curvetest {

/// n points on a helix (non-planar, so torsion and 3D cases are exercised).
inline std::vector<geom::vec3> helix(int n) {
  std::vector<geom::vec3> p;
  for (int i = 0; i < n; ++i) {
    const double a = 0.7 * i;
    p.emplace_back(std::cos(a) * (1 + 0.1 * i), std::sin(a), 0.3 * i);
  }
  return p;
}

inline double rel_err(const geom::vec3& a, const geom::vec3& b) {
  return glm::length(a - b) / std::max(1.0, glm::length(b));
}

}  // namespace curvetest
