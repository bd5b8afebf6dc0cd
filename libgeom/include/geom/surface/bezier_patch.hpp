#pragma once
/// @file
/// geom::BezierPatch: tensor-product Bezier patch of degrees (n, m) on
/// [0, 1]², rational when weighted.

#include <array>
#include <span>
#include <utility>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/types.hpp>
#include <geom/curve/bezier_curve.hpp>
#include <geom/surface/surface_types.hpp>

namespace geom {

class BSplineSurface;

/// Bezier patch with (n+1)×(m+1) control points stored row-major:
/// control_point(i, j) = grid[i*(m+1) + j], i along u, j along v. Immutable.
/// Construction checks the grid size (rows_u, cols_v >= 2), finite
/// coordinates and positive weights (one per point, or none).
class BezierPatch {
 public:
  /// @param grid (n+1)(m+1) points, row-major; @param weights empty or one per point
  BezierPatch(std::vector<vec3> grid, int rows_u, int cols_v, std::vector<double> weights = {});

  [[nodiscard]] int degree_u() const noexcept { return nu_ - 1; }
  [[nodiscard]] int degree_v() const noexcept { return nv_ - 1; }
  [[nodiscard]] int rows() const noexcept { return nu_; }
  [[nodiscard]] int cols() const noexcept { return nv_; }
  [[nodiscard]] const std::vector<vec3>& control_grid() const noexcept { return grid_; }
  [[nodiscard]] const std::vector<double>& weights() const noexcept { return weights_; }
  [[nodiscard]] bool is_rational() const noexcept { return !weights_.empty(); }
  [[nodiscard]] const vec3& control_point(int i, int j) const { return grid_[static_cast<std::size_t>(i * nv_ + j)]; }

  /// Point by nested de Casteljau: every row (along v) at v, then the
  /// resulting column at u. O(nm + n²). @throws Error(DomainError) outside [0,1]².
  [[nodiscard]] vec3 evaluate(double u, double v) const;
  /// The same point with the columns (along u) evaluated first.
  [[nodiscard]] vec3 evaluate_columns_first(double u, double v) const;
  /// Partial derivatives: result[k*(order+1)+l] = ∂^{k+l}S/∂u^k∂v^l, k, l <= order.
  [[nodiscard]] std::vector<vec3> derivatives(double u, double v, int order) const;
  /// Unit normal Su × Sv; at a degenerate point (collapsed edge) the limit
  /// normal from the interior.
  [[nodiscard]] vec3 normal(double u, double v) const;
  [[nodiscard]] SurfaceCurvature curvature(double u, double v) const;

  /// Four sub-patches [u0,u]×[v0,v], [u,u1]×[v0,v], [u0,u]×[v,v1], [u,u1]×[v,v1]
  /// (order: (low u, low v), (high u, low v), (low u, high v), (high u, high v)).
  /// @throws Error(DomainError) unless 0 < u < 1 and 0 < v < 1.
  [[nodiscard]] std::array<BezierPatch, 4> subdivide(double u, double v) const;
  [[nodiscard]] std::pair<BezierPatch, BezierPatch> split_u(double u) const;
  [[nodiscard]] std::pair<BezierPatch, BezierPatch> split_v(double v) const;
  [[nodiscard]] BezierPatch elevate_degree(int times_u, int times_v) const;
  /// Curve along u at fixed v, and along v at fixed u.
  [[nodiscard]] BezierCurve iso_curve_u(double v) const;
  [[nodiscard]] BezierCurve iso_curve_v(double u) const;
  /// Boundary curves: 0: v = 0, 1: u = 1, 2: v = 1, 3: u = 0 (each in its
  /// parameter's increasing direction).
  [[nodiscard]] BezierCurve boundary(int side) const;
  /// Box of the control points (contains the patch: convex hull property).
  [[nodiscard]] Box3 bounding_box() const;
  /// Largest distance of a control point from the bilinear patch through the
  /// four corners at its Greville parameters; 0 for a bilinear patch.
  [[nodiscard]] double flatness() const;
  [[nodiscard]] BezierPatch transform(const mat4& m) const;
  /// The same patch as a B-spline surface (clamped knots on [0,1]²).
  [[nodiscard]] BSplineSurface to_bspline() const;

 private:
  std::vector<vec4> homogeneous() const;
  static BezierPatch from_homogeneous(const std::vector<vec4>& h, int nu, int nv, bool rational);

  std::vector<vec3> grid_;
  std::vector<double> weights_;
  int nu_ = 0, nv_ = 0;
};

}  // namespace geom
