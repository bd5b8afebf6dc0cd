#pragma once
/// @file
/// geom::BSplineSurface: tensor-product B-spline surface of degrees (p, q);
/// NURBS when weighted.

#include <optional>
#include <span>
#include <utility>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/interval.hpp>
#include <geom/core/types.hpp>
#include <geom/curve/bspline_curve.hpp>
#include <geom/surface/bezier_patch.hpp>
#include <geom/surface/surface_types.hpp>

namespace geom {

/// Control grid of rows_u × cols_v points stored row-major
/// (point(i, j) = grid[i*cols_v + j], i along u). Immutable.
///
/// Construction checks, per direction, 1 <= degree < count, knot count ==
/// count + degree + 1, non-decreasing knots, multiplicity <= degree + 1, a
/// non-empty domain; finite values and positive weights; it throws
/// Error(InvalidArgument) naming the direction, the condition and the values.
///
/// A periodic direction (make(..., periodic_u = true)) stores its wrapped
/// rows (the first degree rows repeated), as BSplineCurve::periodic does, and
/// evaluation wraps the parameter. Structural edits return a surface that is
/// not periodic in the edited direction but has the same shape.
class BSplineSurface {
 public:
  /// Knots per direction: explicit (count + degree + 1 values) or, when
  /// empty, clamped uniform on [0, 1] (or the uniform period for periodic).
  struct Spec {
    int degree_u = 3, degree_v = 3;
    std::vector<double> knots_u, knots_v;
    std::vector<double> weights;
    bool periodic_u = false, periodic_v = false;
  };
  BSplineSurface(std::vector<vec3> grid, int rows_u, int cols_v, const Spec& spec);
  /// Clamped uniform knots.
  BSplineSurface(std::vector<vec3> grid, int rows_u, int cols_v, int degree_u, int degree_v,
                 std::vector<double> weights = {});

  [[nodiscard]] int degree_u() const noexcept { return pu_; }
  [[nodiscard]] int degree_v() const noexcept { return pv_; }
  [[nodiscard]] int rows() const noexcept { return nu_; }
  [[nodiscard]] int cols() const noexcept { return nv_; }
  [[nodiscard]] const std::vector<vec3>& control_grid() const noexcept { return grid_; }
  [[nodiscard]] const std::vector<double>& knots_u() const noexcept { return ku_; }
  [[nodiscard]] const std::vector<double>& knots_v() const noexcept { return kv_; }
  [[nodiscard]] const std::vector<double>& weights() const noexcept { return w_; }
  [[nodiscard]] bool is_rational() const noexcept { return !w_.empty(); }
  [[nodiscard]] bool is_periodic_u() const noexcept { return periodic_u_; }
  [[nodiscard]] bool is_periodic_v() const noexcept { return periodic_v_; }
  [[nodiscard]] Interval domain_u() const noexcept;
  [[nodiscard]] Interval domain_v() const noexcept;

  /// Point at (u, v) (tensor de Boor through the basis, O(pq)).
  /// @throws Error(DomainError) outside the domain (periodic directions wrap).
  [[nodiscard]] vec3 evaluate(double u, double v) const;
  /// Scattered pairs: out[i] = evaluate(us[i], vs[i]). Span reuse between
  /// consecutive points, TBB for large inputs.
  void evaluate(std::span<const double> us, std::span<const double> vs, std::span<vec3> out,
                Threads threads = Threads::Auto) const;
  /// Tensor grid: out[i*vs.size() + j] = evaluate(us[i], vs[j]). Basis
  /// functions once per u and once per v; each u contracts the grid rows once,
  /// then each v costs q+1 multiply-adds.
  void evaluate_grid(std::span<const double> us, std::span<const double> vs, std::span<vec3> out,
                     Threads threads = Threads::Auto) const;
  /// out[i] = normal(us[i], vs[i]) for scattered pairs.
  void normals(std::span<const double> us, std::span<const double> vs, std::span<vec3> out,
               Threads threads = Threads::Auto) const;
  /// result[k*(order+1)+l] = ∂^{k+l}S/∂u^k∂v^l at (u, v); rational surfaces
  /// by the quotient rule (NURBS Book A4.4).
  [[nodiscard]] std::vector<vec3> derivatives(double u, double v, int order) const;
  /// Unit normal Su × Sv; where it vanishes (a pole or collapsed edge) the
  /// limit of the normal from the interior of the domain.
  [[nodiscard]] vec3 normal(double u, double v) const;
  [[nodiscard]] SurfaceCurvature curvature(double u, double v) const;

  [[nodiscard]] BSplineSurface insert_knot_u(double u, int times = 1) const;
  [[nodiscard]] BSplineSurface insert_knot_v(double v, int times = 1) const;
  [[nodiscard]] BSplineSurface refine_knots_u(std::span<const double> knots) const;
  [[nodiscard]] BSplineSurface refine_knots_v(std::span<const double> knots) const;
  [[nodiscard]] std::pair<BSplineSurface, BSplineSurface> split_u(double u) const;
  [[nodiscard]] std::pair<BSplineSurface, BSplineSurface> split_v(double v) const;
  [[nodiscard]] BSplineSurface elevate_degree(int times_u, int times_v) const;
  /// Clamped in both directions (periodic or unclamped → clamped), same shape.
  [[nodiscard]] BSplineSurface clamped() const;
  /// Bezier patches, patches[a][b] on the a-th non-empty u span × b-th v span.
  [[nodiscard]] std::vector<std::vector<BezierPatch>> to_bezier() const;
  /// Curve along u at fixed v (degree p, knots_u), and along v at fixed u.
  [[nodiscard]] BSplineCurve iso_curve_u(double v) const;
  [[nodiscard]] BSplineCurve iso_curve_v(double u) const;
  [[nodiscard]] BSplineSurface transform(const mat4& m) const;
  /// Box of the control points (contains the surface).
  [[nodiscard]] Box3 bounding_box() const;
  /// Nearest point: branch and bound over pairs of knot spans (samples, four
  /// or more per span, bound the distance from above, the boxes of the
  /// pairs' control points from below), then over the Bezier nets of the
  /// pairs that can still hold a nearer point, halved (de Casteljau) while
  /// their control box is nearer than the best distance; Newton on the two
  /// tangential residuals, kept inside a pair's spans, from the nearest
  /// samples and from each net small against the best distance.
  [[nodiscard]] SurfacePoint closest_point(const vec3& p) const;

 private:
  struct Unchecked {};
  BSplineSurface(Unchecked, std::vector<vec3> grid, int nu, int nv, int pu, int pv, std::vector<double> ku,
                 std::vector<double> kv, std::vector<double> w, bool periodic_u, bool periodic_v);
  double wrap_u(double u) const;
  double wrap_v(double v) const;
  // Columns (curves along u) and rows (curves along v) as curves.
  std::vector<BSplineCurve> columns() const;
  std::vector<BSplineCurve> row_curves() const;
  static BSplineSurface from_columns(const std::vector<BSplineCurve>& cols, const BSplineSurface& like);
  static BSplineSurface from_rows(const std::vector<BSplineCurve>& rows, const BSplineSurface& like);

  std::vector<vec3> grid_;
  std::vector<double> ku_, kv_, w_;
  int nu_ = 0, nv_ = 0, pu_ = 1, pv_ = 1;
  bool periodic_u_ = false, periodic_v_ = false;
};

}  // namespace geom
