#pragma once
/// @file
/// B-spline basis functions (Cox–de Boor): span search, the p+1 nonzero
/// basis values at a parameter and their derivatives. The NURBS Book
/// algorithms A2.1–A2.3; all O(p²) or better per parameter.

#include <span>
#include <vector>

namespace geom {

/// Index i of the knot span with knots[i] <= u < knots[i+1], restricted to
/// [p, n-1] where n = knots.size() - p - 1 (u == knots[n] gives the last
/// non-empty span). O(log n).
/// @throws Error(InvalidArgument) for degree < 1, fewer than 2p+2 knots or
/// decreasing knots; Error(DomainError) if u lies outside [knots[p], knots[n]].
[[nodiscard]] int find_span(int degree, std::span<const double> knots, double u);

/// The p+1 basis functions N_{span-p..span, p}(u) that may be nonzero at u,
/// span = find_span(degree, knots, u). They sum to 1. O(p²).
/// @throws as find_span.
[[nodiscard]] std::vector<double> basis_functions(int degree, std::span<const double> knots,
                                                  double u);

/// Derivatives of the nonzero basis functions: result[k][j] is the k-th
/// derivative of N_{span-p+j, p} at u, for k = 0..order (rows above p are 0).
/// O(p² + order·p²).
/// @throws as find_span, and Error(InvalidArgument) for order < 0.
[[nodiscard]] std::vector<std::vector<double>> basis_function_derivatives(
    int degree, std::span<const double> knots, double u, int order);

/// Number of knots exactly equal to u (0 if u is not a knot). O(n).
[[nodiscard]] int knot_multiplicity(std::span<const double> knots, double u) noexcept;

namespace detail {
// Unchecked kernels shared by the curve and surface evaluators. `U` has
// n + p + 1 knots; `left`/`right` are scratch arrays of p + 1 doubles.
int find_span_unchecked(int n, int p, const double* U, double u) noexcept;
// Span search that first tries `hint` and its successor (sorted input).
int find_span_hint(int n, int p, const double* U, double u, int hint) noexcept;
void basis_unchecked(int span, double u, int p, const double* U, double* N, double* left,
                     double* right) noexcept;
// ders is (order+1)×(p+1) row-major; scratch has at least
// (p+1)*(p+1) + 2*(p+1) + 2*(p+1) doubles (see basis_derivs_scratch_size).
void basis_derivs_unchecked(int span, double u, int p, int order, const double* U, double* ders,
                            double* scratch) noexcept;
inline int basis_derivs_scratch_size(int p) noexcept { return (p + 1) * (p + 1) + 4 * (p + 1); }
}  // namespace detail

}  // namespace geom
