#pragma once
/// @file
/// geom::BSplineCurve: B-spline curve of degree p; NURBS when weighted.

#include <span>
#include <utility>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/interval.hpp>
#include <geom/core/types.hpp>
#include <geom/curve/bezier_curve.hpp>
#include <geom/curve/curve_types.hpp>

namespace geom {

class BSplineCurve;

/// Result of BSplineCurve::remove_knot: the curve and how many times the
/// knot could be removed within the tolerance (0 leaves the curve as is).
struct KnotRemoval;

/// B-spline curve of degree p with n control points; rational when weights
/// are given (NURBS). Immutable. Defined on domain() = [knots[p], knots[n]].
///
/// Construction checks 1 <= p < n, knots.size() == n + p + 1, non-decreasing
/// knots, no knot of multiplicity above p + 1, a non-empty domain, finite
/// values and one positive weight per control point, and throws
/// Error(InvalidArgument) naming the condition and the values.
///
/// Periodic curves (BSplineCurve::periodic) store their wrapped control
/// points: the n given points followed by the first p again, over a knot
/// vector that repeats the period, so control_points() has n + p entries.
/// They evaluate any t by wrapping it into the domain. Structural edits
/// (knot insertion, split, elevation, ...) of a periodic curve return a
/// non-periodic curve with the same shape on the domain.
class BSplineCurve {
 public:
  /// Knots built by `style` (Clamped: domain [0, 1]).
  BSplineCurve(std::vector<vec3> control_points, int degree,
               KnotStyle style = KnotStyle::Clamped, std::vector<double> weights = {});
  /// Explicit knots (n + p + 1 values).
  BSplineCurve(std::vector<vec3> control_points, std::vector<double> knots, int degree,
               std::vector<double> weights = {});
  /// Closed C^{p-1} curve through the periodic sequence of n > p control
  /// points. `breakpoints` empty gives the uniform period [0, 1]; otherwise
  /// n + 1 strictly increasing values, the knots of one period.
  [[nodiscard]] static BSplineCurve periodic(std::vector<vec3> control_points, int degree,
                                             std::vector<double> breakpoints = {},
                                             std::vector<double> weights = {});

  [[nodiscard]] int degree() const noexcept { return degree_; }
  [[nodiscard]] const std::vector<vec3>& control_points() const noexcept { return points_; }
  [[nodiscard]] const std::vector<double>& knots() const noexcept { return knots_; }
  /// Weights, empty for a polynomial curve.
  [[nodiscard]] const std::vector<double>& weights() const noexcept { return weights_; }
  [[nodiscard]] bool is_rational() const noexcept { return !weights_.empty(); }
  [[nodiscard]] bool is_periodic() const noexcept { return periodic_; }
  [[nodiscard]] Interval domain() const noexcept;

  /// Point at t (de Boor, O(p²)). @throws Error(DomainError) if t is
  /// outside domain() (periodic curves wrap t instead).
  [[nodiscard]] vec3 evaluate(double t) const;
  /// out[i] = evaluate(ts[i]); out.size() must equal ts.size(). O(p²) per
  /// point with the basis computed once per parameter; sorted parameters
  /// reuse the previous span (no search). Parallel over chunks for large
  /// inputs unless threads == Single.
  void evaluate(std::span<const double> ts, std::span<vec3> out,
                Threads threads = Threads::Auto) const;
  /// Derivatives 0..k at t (k >= 0); exact for rational curves (quotient rule).
  [[nodiscard]] std::vector<vec3> derivatives(double t, int k) const;
  /// out[i*(k+1)+j] = j-th derivative at ts[i]; out.size() == ts.size()*(k+1).
  void derivatives(std::span<const double> ts, int k, std::span<vec3> out,
                   Threads threads = Threads::Auto) const;
  /// out[i] = k-th derivative at ts[i] only (k >= 0).
  void evaluate_derivative(std::span<const double> ts, int k, std::span<vec3> out,
                           Threads threads = Threads::Auto) const;

  /// Unit tangent, curvature and torsion at t (as for BezierCurve).
  [[nodiscard]] vec3 tangent(double t) const;
  [[nodiscard]] double curvature(double t) const;
  [[nodiscard]] double torsion(double t) const;

  /// Boehm knot insertion of t, `times` times (the shape does not change).
  /// @throws Error(DomainError) for t outside the domain, Error(InvalidArgument)
  /// if the multiplicity of t would exceed the degree.
  [[nodiscard]] BSplineCurve insert_knot(double t, int times = 1) const;
  /// Inserts all of `new_knots` (non-decreasing, inside the domain) at once.
  [[nodiscard]] BSplineCurve refine_knots(std::span<const double> new_knots) const;
  /// Removes the interior knot t up to `times` times while the curve moves
  /// by at most tolerance (NURBS Book A5.8).
  /// @throws Error(InvalidArgument) if t is not an interior knot.
  [[nodiscard]] KnotRemoval remove_knot(double t, int times = 1, double tolerance = 1e-9) const;
  /// Same curve with degree p + times (times >= 0).
  [[nodiscard]] BSplineCurve elevate_degree(int times = 1) const;
  /// Pieces on [a, t] and [t, b]. @throws Error(DomainError) unless a < t < b.
  [[nodiscard]] std::pair<BSplineCurve, BSplineCurve> split(double t) const;
  /// The Bezier segments, one per non-empty knot span, in order.
  [[nodiscard]] std::vector<BezierCurve> to_bezier() const;
  /// Same curve with the domain mapped linearly onto [a, b] (a < b).
  [[nodiscard]] BSplineCurve reparametrize(double a, double b) const;
  /// reparametrize(0, 1).
  [[nodiscard]] BSplineCurve normalize() const { return reparametrize(0.0, 1.0); }
  /// Same curve traversed backwards on the same domain.
  [[nodiscard]] BSplineCurve reverse() const;
  /// Control points mapped by the affine matrix m.
  [[nodiscard]] BSplineCurve transform(const mat4& m) const;
  /// The derivative curve (degree p-1) of a polynomial curve.
  /// @throws Error(Unsupported) for rational curves and degree 1.
  [[nodiscard]] BSplineCurve derivative_curve() const;
  /// The same curve with clamped end knots (periodic/unclamped → clamped).
  [[nodiscard]] BSplineCurve clamped() const;

  /// Arc length on [a, b] (default: the domain) by adaptive Gauss–Legendre
  /// per knot span to absolute accuracy tol.
  [[nodiscard]] double length(double tol = 1e-12) const;
  [[nodiscard]] double length(double a, double b, double tol = 1e-12) const;
  /// Nearest point: seeded by subdividing every Bezier segment, then Newton.
  [[nodiscard]] CurvePoint closest_point(const vec3& p) const;
  /// Tight bounding box (union over the Bezier segments).
  [[nodiscard]] Box3 bounding_box() const;
  /// Polyline within the chord tolerance (> 0), parameters increasing.
  [[nodiscard]] Polyline polyline(double tolerance) const;
  /// Every intersection with a plane, sorted by t (see BezierCurve).
  [[nodiscard]] std::vector<CurveHit> intersect_plane(const vec3& origin, const vec3& normal) const;
  /// 2D intersections with a line in the xy plane.
  [[nodiscard]] std::vector<CurveHit> intersect_line(const vec2& origin,
                                                     const vec2& direction) const;

 private:
  struct Unchecked {};
  BSplineCurve(Unchecked, std::vector<vec3> pts, std::vector<double> knots, int degree,
               std::vector<double> weights, bool periodic);
  double wrap(double t, const char* who) const;

  std::vector<vec3> points_;
  std::vector<double> knots_, weights_;
  int degree_ = 1;
  bool periodic_ = false;
};

struct KnotRemoval {
  BSplineCurve curve;
  int removed = 0;
};

}  // namespace geom
