#pragma once
/// @file
/// Small result types shared by the curve classes.

#include <vector>

#include <geom/core/types.hpp>

namespace geom {

/// How a B-spline knot vector is built when it is not given explicitly.
enum class KnotStyle {
  Clamped,  ///< end knots repeated p+1 times, uniform inside, domain [0, 1]
  Uniform,  ///< unclamped uniform knots 0, 1, ..., n+p (domain [p, n])
};

/// The point of a curve nearest to a query point.
struct CurvePoint {
  double t = 0.0;       ///< parameter
  vec3 point{0.0};      ///< curve point at t
  double distance = 0;  ///< |point - query|
};

/// A point where a curve meets a line or plane.
struct CurveHit {
  double t = 0.0;   ///< parameter
  vec3 point{0.0};  ///< curve point at t
};

/// Polyline approximation: points[i] = curve(params[i]), increasing params.
struct Polyline {
  std::vector<vec3> points;
  std::vector<double> params;
};

/// Options of the batch evaluators.
enum class Threads {
  Auto,    ///< TBB parallel over chunks when the input is large
  Single,  ///< always the calling thread
};

}  // namespace geom
