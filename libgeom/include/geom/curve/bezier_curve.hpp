#pragma once
/// @file
/// geom::BezierCurve: polynomial or rational Bezier curve of any degree.

#include <span>
#include <utility>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/types.hpp>
#include <geom/curve/curve_types.hpp>

namespace geom {

/// The triangular (systolic) de Casteljau array at one parameter: level r has
/// n+1-r points; level 0 is the control polygon and the last level is the
/// curve point. Its left leg (points[r][0]) and right leg (points[n-r][r])
/// are the control points of the two halves. For rational curves `points`
/// are the projected points of the homogeneous array and `weights` its
/// weights (same shape); `weights` is empty for polynomial curves.
struct DeCasteljauArray {
  std::vector<std::vector<vec3>> points;
  std::vector<std::vector<double>> weights;
};

/// Bezier curve of degree n = control_points.size() - 1 on [0, 1]; rational
/// when weights are given. Immutable: every edit returns a new curve.
/// Construction checks at least 1 control point (degree 0 is a constant), finite coordinates, one
/// positive finite weight per point, and throws Error(InvalidArgument).
class BezierCurve {
 public:
  /// @param control_points n+1 points; @param weights empty or n+1 positive
  BezierCurve(std::vector<vec3> control_points, std::vector<double> weights = {});

  [[nodiscard]] int degree() const noexcept { return static_cast<int>(points_.size()) - 1; }
  [[nodiscard]] const std::vector<vec3>& control_points() const noexcept { return points_; }
  /// Weights, empty for a polynomial curve.
  [[nodiscard]] const std::vector<double>& weights() const noexcept { return weights_; }
  [[nodiscard]] bool is_rational() const noexcept { return !weights_.empty(); }

  /// Point at t in [0, 1] (de Casteljau, O(n²)).
  /// @throws Error(DomainError) for t outside [0, 1].
  [[nodiscard]] vec3 evaluate(double t) const;
  /// out[i] = evaluate(ts[i]); out.size() must equal ts.size(). O(n²) per
  /// point, parallel over chunks for large inputs unless threads == Single.
  /// @throws Error(InvalidArgument) on size mismatch, Error(DomainError) for
  /// a parameter outside [0, 1].
  void evaluate(std::span<const double> ts, std::span<vec3> out,
                Threads threads = Threads::Auto) const;
  /// Derivatives 0..k at t (k >= 0), exact for rational curves (quotient rule).
  [[nodiscard]] std::vector<vec3> derivatives(double t, int k) const;
  /// out[i*(k+1)+j] = j-th derivative at ts[i]; out.size() == ts.size()*(k+1).
  void derivatives(std::span<const double> ts, int k, std::span<vec3> out,
                   Threads threads = Threads::Auto) const;
  /// The whole triangular de Casteljau array at t.
  [[nodiscard]] DeCasteljauArray de_casteljau(double t) const;

  /// Unit tangent at t (zero vector where the derivative vanishes).
  [[nodiscard]] vec3 tangent(double t) const;
  /// Curvature |C' × C''| / |C'|³ at t.
  [[nodiscard]] double curvature(double t) const;
  /// Torsion (C' × C'') · C''' / |C' × C''|² at t (0 where undefined).
  [[nodiscard]] double torsion(double t) const;

  /// The two halves [0, t] and [t, 1], from the legs of the de Casteljau array.
  /// @throws Error(DomainError) unless 0 < t < 1.
  [[nodiscard]] std::pair<BezierCurve, BezierCurve> subdivide(double t) const;
  /// n >= 1 pieces of equal parameter length.
  [[nodiscard]] std::vector<BezierCurve> split(int pieces) const;
  /// The sub-curve on [a, b] reparametrized to [0, 1] (0 <= a < b <= 1).
  [[nodiscard]] BezierCurve segment(double a, double b) const;
  /// The hodograph (derivative curve, degree n-1) of a polynomial curve.
  /// @throws Error(Unsupported) for rational curves (their derivative is not
  /// a Bezier curve of degree n-1) and for degree 0.
  [[nodiscard]] BezierCurve derivative_curve() const;
  /// Same curve with degree raised by times >= 0.
  [[nodiscard]] BezierCurve elevate_degree(int times = 1) const;
  /// Same curve traversed from 1 to 0.
  [[nodiscard]] BezierCurve reverse() const;
  /// Control points mapped by the affine matrix m (weights kept).
  [[nodiscard]] BezierCurve transform(const mat4& m) const;

  /// Tight axis-aligned bounding box (end points and roots of the
  /// derivative of each coordinate).
  [[nodiscard]] Box3 bounding_box() const;
  /// Every t where the curve meets the plane through origin with the given
  /// normal, sorted; tangencies appear once. Recursive subdivision with
  /// convex-hull rejection, then Newton polish to ~1e-15 in t.
  /// @throws Error(InvalidArgument) for a zero normal.
  [[nodiscard]] std::vector<CurveHit> intersect_plane(const vec3& origin, const vec3& normal) const;
  /// 2D: intersections with the line through origin along direction in the
  /// xy plane (z ignored). @throws Error(InvalidArgument) for a zero direction.
  [[nodiscard]] std::vector<CurveHit> intersect_line(const vec2& origin,
                                                     const vec2& direction) const;
  /// Nearest curve point to p (subdivision seeding, then Newton).
  [[nodiscard]] CurvePoint closest_point(const vec3& p) const;
  /// Arc length on [a, b] by adaptive Gauss–Legendre to absolute accuracy tol.
  [[nodiscard]] double length(double a = 0.0, double b = 1.0, double tol = 1e-12) const;
  /// Polyline whose chords stay within tolerance of the curve (guaranteed by
  /// the convex hull of each subdivided piece). @throws for tolerance <= 0.
  [[nodiscard]] Polyline polyline(double tolerance) const;

 private:
  std::vector<vec3> points_;
  std::vector<double> weights_;
};

}  // namespace geom
