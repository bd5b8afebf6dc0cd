#pragma once
/// @file
/// Curve fitting: global interpolation and least-squares approximation
/// (The NURBS Book, chapter 9).

#include <optional>
#include <span>

#include <geom/core/types.hpp>
#include <geom/curve/bspline_curve.hpp>

namespace geom {

/// How interpolation parameters are spaced.
enum class Parametrization {
  ChordLength,  ///< proportional to the distance between points
  Centripetal,  ///< proportional to its square root
  Uniform,      ///< equally spaced
};

struct InterpolationOptions {
  int degree = 3;
  Parametrization parametrization = Parametrization::ChordLength;
  /// Optional end derivatives (dC/dt at t = 0 and t = 1); both or none.
  std::optional<vec3> start_tangent, end_tangent;
};

/// Clamped curve on [0, 1] through every point (averaged knots). O(n·p²).
/// @throws Error(InvalidArgument) for fewer than degree+1 points (fewer than
/// 2 with end tangents), degree < 1, repeated consecutive points, non-finite
/// values, or only one end tangent.
[[nodiscard]] BSplineCurve interpolate(std::span<const vec3> points,
                                       const InterpolationOptions& options = {});

/// Least-squares clamped curve with n_control control points through the
/// first and last point (NURBS Book A9.7).
/// @throws Error(InvalidArgument) unless degree >= 1, degree < n_control and
/// n_control <= points.size(), or for repeated consecutive points.
[[nodiscard]] BSplineCurve approximate(std::span<const vec3> points, int n_control,
                                       int degree = 3,
                                       Parametrization parametrization =
                                           Parametrization::ChordLength);

}  // namespace geom
