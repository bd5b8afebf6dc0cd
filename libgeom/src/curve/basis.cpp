#include <geom/curve/basis.hpp>

#include <algorithm>
#include <cmath>

#include "curve_impl.hpp"

namespace geom {
namespace detail {

int find_span_unchecked(int n, int p, const double* U, double u) noexcept {
  if (u >= U[n]) {
    int s = n - 1;
    while (s > p && U[s] == U[s + 1]) --s;
    return s;
  }
  const double* it = std::upper_bound(U + p + 1, U + n, u);
  return static_cast<int>(it - U) - 1;
}

int find_span_hint(int n, int p, const double* U, double u, int hint) noexcept {
  if (U[hint] <= u && u < U[hint + 1]) return hint;
  if (hint + 1 < n && U[hint + 1] <= u && u < U[hint + 2]) return hint + 1;
  return find_span_unchecked(n, p, U, u);
}

void basis_unchecked(int span, double u, int p, const double* U, double* N, double* left,
                     double* right) noexcept {
  N[0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = u - U[span + 1 - j];
    right[j] = U[span + j] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      const double temp = N[r] / (right[r + 1] + left[j - r]);
      N[r] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    N[j] = saved;
  }
}

void basis_derivs_unchecked(int span, double u, int p, int order, const double* U, double* ders,
                            double* scratch) noexcept {
  const int w = p + 1;
  double* ndu = scratch;            // w×w
  double* left = ndu + w * w;       // w
  double* right = left + w;         // w
  double* a = right + w;            // 2×w
  ndu[0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = u - U[span + 1 - j];
    right[j] = U[span + j] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j * w + r] = right[r + 1] + left[j - r];  // lower triangle: knot differences
      const double temp = ndu[r * w + j - 1] / ndu[j * w + r];
      ndu[r * w + j] = saved + right[r + 1] * temp;  // upper triangle: basis values
      saved = left[j - r] * temp;
    }
    ndu[j * w + j] = saved;
  }
  for (int j = 0; j <= p; ++j) ders[j] = ndu[j * w + p];
  for (int k = 1; k <= order; ++k)
    for (int j = 0; j <= p; ++j) ders[k * w + j] = 0.0;
  const int kmax = std::min(order, p);
  for (int r = 0; r <= p; ++r) {
    int s1 = 0, s2 = 1;
    a[0] = 1.0;
    for (int k = 1; k <= kmax; ++k) {
      double d = 0.0;
      const int rk = r - k, pk = p - k;
      if (r >= k) {
        a[s2 * w + 0] = a[s1 * w + 0] / ndu[(pk + 1) * w + rk];
        d = a[s2 * w + 0] * ndu[rk * w + pk];
      }
      const int j1 = rk >= -1 ? 1 : -rk;
      const int j2 = (r - 1 <= pk) ? k - 1 : p - r;
      for (int j = j1; j <= j2; ++j) {
        a[s2 * w + j] = (a[s1 * w + j] - a[s1 * w + j - 1]) / ndu[(pk + 1) * w + rk + j];
        d += a[s2 * w + j] * ndu[(rk + j) * w + pk];
      }
      if (r <= pk) {
        a[s2 * w + k] = -a[s1 * w + k - 1] / ndu[(pk + 1) * w + r];
        d += a[s2 * w + k] * ndu[r * w + pk];
      }
      ders[k * w + r] = d;
      std::swap(s1, s2);
    }
  }
  double f = p;
  for (int k = 1; k <= kmax; ++k) {
    for (int j = 0; j <= p; ++j) ders[k * w + j] *= f;
    f *= (p - k);
  }
}

}  // namespace detail

namespace {
void check_basis_args(const char* who, int degree, std::span<const double> knots, double u) {
  if (degree < 1) detail::fail(ErrorCode::InvalidArgument, "{}: degree must be >= 1 (degree={})", who, degree);
  const std::size_t need = 2 * static_cast<std::size_t>(degree) + 2;
  if (knots.size() < need)
    detail::fail(ErrorCode::InvalidArgument,
                 "{}: need at least 2*degree+2 knots (degree={}, knots={})", who, degree,
                 knots.size());
  detail::check_finite_values(knots, who, "knots");
  for (std::size_t i = 0; i + 1 < knots.size(); ++i)
    if (knots[i] > knots[i + 1])
      detail::fail(ErrorCode::InvalidArgument,
                   "{}: knots must be non-decreasing (knots[{}]={} > knots[{}]={})", who, i,
                   knots[i], i + 1, knots[i + 1]);
  const int n = static_cast<int>(knots.size()) - degree - 1;
  const double a = knots[static_cast<std::size_t>(degree)], b = knots[static_cast<std::size_t>(n)];
  if (!(u >= a && u <= b))
    detail::fail(ErrorCode::DomainError, "{}: u={} outside the domain [{}, {}]", who, u, a, b);
}
}  // namespace

int find_span(int degree, std::span<const double> knots, double u) {
  check_basis_args("find_span", degree, knots, u);
  const int n = static_cast<int>(knots.size()) - degree - 1;
  return detail::find_span_unchecked(n, degree, knots.data(), u);
}

std::vector<double> basis_functions(int degree, std::span<const double> knots, double u) {
  check_basis_args("basis_functions", degree, knots, u);
  const int n = static_cast<int>(knots.size()) - degree - 1;
  const int span = detail::find_span_unchecked(n, degree, knots.data(), u);
  const auto w = static_cast<std::size_t>(degree + 1);
  std::vector<double> N(w), left(w), right(w);
  detail::basis_unchecked(span, u, degree, knots.data(), N.data(), left.data(), right.data());
  return N;
}

std::vector<std::vector<double>> basis_function_derivatives(int degree,
                                                            std::span<const double> knots,
                                                            double u, int order) {
  check_basis_args("basis_function_derivatives", degree, knots, u);
  detail::check_derivative_order(order, "basis_function_derivatives");
  const int n = static_cast<int>(knots.size()) - degree - 1;
  const int span = detail::find_span_unchecked(n, degree, knots.data(), u);
  const auto w = static_cast<std::size_t>(degree + 1);
  std::vector<double> ders(w * static_cast<std::size_t>(order + 1));
  std::vector<double> scratch(static_cast<std::size_t>(detail::basis_derivs_scratch_size(degree)));
  detail::basis_derivs_unchecked(span, u, degree, order, knots.data(), ders.data(), scratch.data());
  std::vector<std::vector<double>> out(static_cast<std::size_t>(order + 1));
  for (std::size_t k = 0; k < out.size(); ++k)
    out[k].assign(ders.begin() + static_cast<std::ptrdiff_t>(k * w),
                  ders.begin() + static_cast<std::ptrdiff_t>((k + 1) * w));
  return out;
}

int knot_multiplicity(std::span<const double> knots, double u) noexcept {
  return static_cast<int>(std::count(knots.begin(), knots.end(), u));
}

}  // namespace geom
