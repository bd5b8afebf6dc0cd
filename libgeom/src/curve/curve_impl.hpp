#pragma once
// Private helpers of the curve and surface modules: 1D Bernstein root
// isolation, adaptive Gauss–Legendre quadrature, Newton closest point,
// chunked parallel loops and message formatting.

#include <cmath>
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <geom/core/box.hpp>
#include <geom/core/error.hpp>
#include <geom/core/types.hpp>

namespace geom::detail {

template <class... Args>
[[noreturn]] void fail(ErrorCode code, fmt::format_string<Args...> f, Args&&... args) {
  throw Error(code, fmt::format(f, std::forward<Args>(args)...));
}

inline std::string vstr(const vec3& v) { return fmt::format("({}, {}, {})", v.x, v.y, v.z); }

/// Checks every coordinate is finite; names `who`, `what` and the index.
void check_finite_points(std::span<const vec3> pts, const char* who, const char* what);
void check_finite_values(std::span<const double> v, const char* who, const char* what);
void check_weights(std::span<const double> w, std::size_t n, const char* who);

/// Roots in [0, 1] of the Bernstein polynomial with coefficients c (degree
/// c.size()-1), sorted, double roots once. Convex-hull rejection and
/// subdivision; simple roots bracketed and polished to full precision.
std::vector<double> bernstein_roots(std::vector<double> c);

/// Bernstein coefficients of the product f·g (degrees m and n → m+n).
std::vector<double> bernstein_product(std::span<const double> f, std::span<const double> g);

/// Integral of f over [a, b] by adaptive 15-point Gauss–Legendre (compared
/// with the two halves) to absolute accuracy tol.
double integrate(const std::function<double(double)>& f, double a, double b, double tol);

/// Runs f(begin, end) over [0, n) in chunks, in parallel (TBB) when
/// `parallel` and n is large.
void for_chunks(std::size_t n, bool parallel, const std::function<void(std::size_t, std::size_t)>& f);

/// Closest point on a parametric curve on [a, b] from seed parameters:
/// Newton on (C - p)·C' = 0 clamped to the interval, keeping the best.
/// d(t) returns C, C', C'' at t.
struct CurveDerivs {
  vec3 c, d1, d2;
};
double newton_closest(const std::function<CurveDerivs(double)>& d, const vec3& p, double a, double b,
                      double seed);

}  // namespace geom::detail

namespace geom {
class BezierCurve;
struct Polyline;
namespace detail {
/// Appends the flattening of c (parameters mapped onto [a, b]) to out,
/// without its first point.
void append_polyline(const BezierCurve& c, double a, double b, double tol, Polyline& out);
/// Guard rails against requests no double-precision result can meet (they
/// would run for minutes or exhaust memory): the finest polyline tolerance
/// relative to the curve's size, the highest elevated degree, the most
/// pieces of a split.
inline constexpr double kMinRelativeTolerance = 1e-12;
inline constexpr int kMaxElevatedDegree = 1024;
inline constexpr int kMaxPieces = 1 << 20;
/// The highest derivative order (rational derivatives cost O(order^2) a point).
inline constexpr int kMaxDerivativeOrder = 1024;
/// @throws Error(InvalidArgument) unless 0 <= order <= kMaxDerivativeOrder.
void check_derivative_order(int order, const char* who);
/// @throws Error(InvalidArgument) when tolerance < kMinRelativeTolerance ×
/// the diagonal of `box` (the curve's).
void check_polyline_tolerance(const Box3& box, double tolerance, const char* who);
}  // namespace detail
}  // namespace geom

namespace geom::detail {
/// Control points of the degree-p B-spline with knots U (n + p + 1 values,
/// n = Q.size()) through Q[k] at params[k] (a totally positive collocation
/// system, solved banded without pivoting).
std::vector<vec3> interpolate_with(std::span<const vec3> Q, std::span<const double> params,
                                   const std::vector<double>& U, int p);
/// Averaged knots (NURBS Book eq. 9.8) for parameters ub and degree p.
std::vector<double> averaged_knots(std::span<const double> ub, int p);
}  // namespace geom::detail
