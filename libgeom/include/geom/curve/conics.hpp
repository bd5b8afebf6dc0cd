#pragma once
/// @file
/// Exact conics as rational quadratic NURBS (The NURBS Book, A7.1): circles,
/// circular arcs, ellipses and elliptical arcs in any plane. Each uses
/// ceil(sweep / 90°) segments; the domain is [0, 1].

#include <geom/core/types.hpp>
#include <geom/curve/bspline_curve.hpp>

namespace geom {

/// Full circle of the given radius about center, counter-clockwise seen
/// from the tip of normal, starting on the reference axis (perpendicular to
/// normal: the x axis for normal z; in general normalize(cross(e, normal))
/// with e = y unless normal is near y, then x).
/// @throws Error(InvalidArgument) for radius <= 0, a zero or non-finite normal.
[[nodiscard]] BSplineCurve circle(const vec3& center, double radius,
                                  const vec3& normal = vec3(0, 0, 1));
/// Circular arc from start to end angle (radians, counter-clockwise from the
/// reference axis of circle(); end > start, sweep at most 2π).
[[nodiscard]] BSplineCurve arc(const vec3& center, double radius, double start_angle,
                               double end_angle, const vec3& normal = vec3(0, 0, 1));
/// Ellipse with semi-axis vectors major_axis (its length is the major radius)
/// and minor radius, in the plane with the given normal (major_axis must be
/// perpendicular to normal); angles counter-clockwise from the major axis.
[[nodiscard]] BSplineCurve ellipse(const vec3& center, const vec3& major_axis,
                                   double minor_radius, const vec3& normal = vec3(0, 0, 1),
                                   double start_angle = 0.0,
                                   double end_angle = 6.283185307179586);

}  // namespace geom
