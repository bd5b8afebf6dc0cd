#pragma once
// Shared fixtures of the surface tests.
#include <cmath>
#include <numbers>
#include <vector>

#include <geom/curve/conics.hpp>
#include <geom/surface/bspline_surface.hpp>
#include <geom/surface/constructors.hpp>

namespace surftest {

/// A wavy non-planar grid of nu × nv points.
inline std::vector<geom::vec3> wavy_grid(int nu, int nv) {
  std::vector<geom::vec3> g;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j)
      g.emplace_back(i + 0.1 * j, j - 0.05 * i * i, std::sin(0.9 * i) * std::cos(0.7 * j) + 0.1 * i * j);
  return g;
}

inline std::vector<double> some_weights(std::size_t n) {
  std::vector<double> w(n);
  for (std::size_t k = 0; k < n; ++k) w[k] = 0.6 + 0.3 * static_cast<double>((k * 5) % 7) / 6.0;
  return w;
}

/// Exact sphere of radius r about c: a semicircle from the south to the
/// north pole in the xz plane, revolved about z.
inline geom::BSplineSurface sphere(const geom::vec3& c, double r) {
  const auto prof = geom::ellipse(c, {r, 0, 0}, r, {0, -1, 0}, -std::numbers::pi / 2, std::numbers::pi / 2);
  return geom::revolve(prof, c, {0, 0, 1});
}

/// Torus with major radius R and minor radius r about the z axis.
inline geom::BSplineSurface torus(double R, double r) {
  // Circle in the xz plane about (R, 0, 0), counter-clockwise seen from -y so
  // that Su × Sv points outward.
  const auto prof = geom::ellipse({R, 0, 0}, {r, 0, 0}, r, {0, -1, 0});
  return geom::revolve(prof, {0, 0, 0}, {0, 0, 1});
}

inline double rel_err(const geom::vec3& a, const geom::vec3& b) {
  return glm::length(a - b) / std::max(1.0, glm::length(b));
}

}  // namespace surftest
