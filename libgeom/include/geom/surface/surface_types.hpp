#pragma once
/// @file
/// Small result types shared by the surface classes.

#include <geom/core/types.hpp>

namespace geom {

/// Curvatures at a surface point (from the first and second fundamental
/// forms, with respect to normal()).
struct SurfaceCurvature {
  double gaussian = 0.0;  ///< K = k1 k2
  double mean = 0.0;      ///< H = (k1 + k2) / 2
  double k1 = 0.0;        ///< maximum principal curvature
  double k2 = 0.0;        ///< minimum principal curvature
  vec3 dir1{0.0};         ///< unit principal direction of k1 (tangent)
  vec3 dir2{0.0};         ///< unit principal direction of k2 (tangent)
};

/// The point of a surface nearest to a query point.
struct SurfacePoint {
  double u = 0.0, v = 0.0;
  vec3 point{0.0};
  double distance = 0.0;
};

}  // namespace geom
