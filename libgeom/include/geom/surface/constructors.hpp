#pragma once
/// @file
/// Surfaces built from curves: ruled, extruded, revolved, Coons, swept and
/// interpolated surfaces. Each result is an exact B-spline surface.

#include <numbers>
#include <span>

#include <geom/core/types.hpp>
#include <geom/curve/bspline_curve.hpp>
#include <geom/surface/bspline_surface.hpp>

namespace geom {

/// S(u, v) = (1 - v) c0(u) + v c1(u) after making the curves compatible
/// (same degree, domain [0, 1] and knots; weights multiply through). u along
/// the curves, v across (degree 1).
[[nodiscard]] BSplineSurface ruled(const BSplineCurve& c0, const BSplineCurve& c1);
/// S(u, v) = c(u) + v · vector, v in [0, 1]. @throws for a zero vector.
[[nodiscard]] BSplineSurface extrude(const BSplineCurve& c, const vec3& vector);
/// Surface of revolution of profile about the axis through axis_point along
/// axis_dir, by `angle` radians (0 < angle <= 2π) counter-clockwise about
/// axis_dir: u around the axis (rational quadratic arcs, exact), v along the
/// profile. Profile points on the axis give poles. A profile going in the
/// +axis direction on the side of the axis gives outward normals (Su × Sv).
[[nodiscard]] BSplineSurface revolve(const BSplineCurve& profile, const vec3& axis_point,
                                     const vec3& axis_dir, double angle = 2 * std::numbers::pi);
/// Bilinear Coons patch: S(u,0) = c0, S(u,1) = c1, S(0,v) = d0, S(1,v) = d1,
/// for curves whose corners meet (to 1e-9 relative). The patch of NURBS
/// boundaries is not a NURBS surface of the same degrees, so rational curves
/// need a `tolerance` > 0: each is first replaced by a polynomial cubic
/// B-spline within that distance of it at the same parameters (least squares
/// on uniform samples, control points doubled until the bound holds at 8×
/// denser samples; corners kept exactly), and the patch then reproduces the
/// approximations exactly. Polynomial curves are used as they are.
/// @throws Error(InvalidArgument) if corners do not match or the tolerance is
/// negative or not finite; Error(Unsupported) for rational curves without a
/// tolerance, or when 2048 control points do not reach it.
[[nodiscard]] BSplineSurface coons(const BSplineCurve& c0, const BSplineCurve& c1, const BSplineCurve& d0,
                                   const BSplineCurve& d1, double tolerance = 0.0);
/// Translational sweep: S(u, v) = profile(u) + path(v) - path(start), exact
/// for rational curves too (weights multiply). u along the profile.
[[nodiscard]] BSplineSurface sweep(const BSplineCurve& profile, const BSplineCurve& path);

/// How the profile is carried along the path by sweep(profile, path, options).
struct SweepOptions {
  enum class Frame {
    Translation,         ///< the profile keeps its orientation (exact; the 2-argument sweep)
    RotationMinimizing,  ///< the profile turns with the path's rotation-minimizing frame
  };
  Frame frame = Frame::RotationMinimizing;
  /// Profile copies skinned along the path (RotationMinimizing); 0 picks
  /// max(16, 4 × the path's control points, |twist| / (π/16) + 1) (a twist
  /// needing more than 10000 is an error). At least 2, at most 10000.
  int sections = 0;
  /// Extra rotation about the path tangent from start to end, in radians,
  /// growing linearly with the path parameter (RotationMinimizing).
  double twist = 0.0;
};

/// Sweep with a moving frame: the profile is given relative to the path's
/// start point and start frame (e.g. a circle about path(start) in the plane
/// normal to the path there gives a pipe). The frame is the rotation-
/// minimizing frame of the path (the double-reflection method of Wang,
/// Jüttler, Zheng and Liu 2008, on 64 steps per section), optionally
/// twisted. Each section is an exact rigid copy of the profile (NURBS
/// weights kept); the sections are interpolated along v (cubic, v in [0, 1]
/// uniform in the path parameter), so between sections the surface
/// approximates the exact sweep with an error falling as sections⁻⁴.
/// @throws Error(InvalidArgument) for bad sections or twist, a twist with the
/// Translation frame, or a path with a zero tangent at a section.
[[nodiscard]] BSplineSurface sweep(const BSplineCurve& profile, const BSplineCurve& path,
                                   const SweepOptions& options);
/// Global interpolation of a rows_u × cols_v grid of points (row-major):
/// chord-length parameters averaged over rows / columns, averaged knots.
/// @throws Error(InvalidArgument) for too few points for the degrees.
[[nodiscard]] BSplineSurface interpolate_surface(std::span<const vec3> points, int rows_u, int cols_v,
                                                 int degree_u = 3, int degree_v = 3);

}  // namespace geom
