#include <geom/curve/fitting.hpp>

#include <algorithm>
#include <cmath>

#include <geom/curve/basis.hpp>

#include "curve_impl.hpp"

namespace geom {
namespace {

using detail::fail;

// Banded system without pivoting (the collocation matrices here are totally
// positive, the normal equations symmetric positive definite). Row i stores
// columns [i - bw, i + bw].
struct Band {
  int n, bw;
  std::vector<double> a;
  Band(int n_, int bw_) : n(n_), bw(bw_), a(static_cast<std::size_t>(n_) * static_cast<std::size_t>(2 * bw_ + 1), 0.0) {}
  double& at(int i, int j) {
    LIBGEOM_ASSERT(j - i >= -bw && j - i <= bw, "band width exceeded");
    return a[static_cast<std::size_t>(i) * static_cast<std::size_t>(2 * bw + 1) + static_cast<std::size_t>(j - i + bw)];
  }
  void solve(std::vector<vec3>& b) {
    for (int k = 0; k < n; ++k) {
      const double piv = at(k, k);
      if (!(std::fabs(piv) > 0.0))
        fail(ErrorCode::InvalidArgument, "interpolate: singular system (the parameters violate the Schoenberg-Whitney condition)");
      for (int i = k + 1; i <= std::min(n - 1, k + bw); ++i) {
        const double f = at(i, k) / piv;
        if (f == 0.0) continue;
        for (int j = k; j <= std::min(n - 1, k + bw); ++j) at(i, j) -= f * at(k, j);
        b[static_cast<std::size_t>(i)] -= f * b[static_cast<std::size_t>(k)];
      }
    }
    for (int k = n - 1; k >= 0; --k) {
      vec3 s = b[static_cast<std::size_t>(k)];
      for (int j = k + 1; j <= std::min(n - 1, k + bw); ++j) s -= at(k, j) * b[static_cast<std::size_t>(j)];
      b[static_cast<std::size_t>(k)] = s / at(k, k);
    }
  }
};

std::vector<double> parameters(std::span<const vec3> Q, Parametrization par, const char* who) {
  const std::size_t n = Q.size();
  std::vector<double> u(n, 0.0);
  std::vector<double> d(n, 0.0);
  double total = 0.0;
  for (std::size_t k = 1; k < n; ++k) {
    const double l = glm::length(Q[k] - Q[k - 1]);
    if (!(l > 0.0))
      fail(ErrorCode::InvalidArgument, "{}: consecutive points must differ (points[{}] == points[{}] = {})", who, k - 1,
           k, detail::vstr(Q[k]));
    d[k] = par == Parametrization::ChordLength ? l : par == Parametrization::Centripetal ? std::sqrt(l) : 1.0;
    total += d[k];
  }
  for (std::size_t k = 1; k < n; ++k) u[k] = u[k - 1] + d[k] / total;
  u[n - 1] = 1.0;
  return u;
}

void basis_row(int p, const std::vector<double>& U, int ncp, double u, int& span, std::vector<double>& N) {
  std::vector<double> left(static_cast<std::size_t>(p + 1)), right(left.size());
  N.resize(left.size());
  span = detail::find_span_unchecked(ncp, p, U.data(), u);
  detail::basis_unchecked(span, u, p, U.data(), N.data(), left.data(), right.data());
}

}  // namespace

BSplineCurve interpolate(std::span<const vec3> Q, const InterpolationOptions& opt) {
  const char* who = "interpolate";
  const int p = opt.degree;
  if (p < 1) fail(ErrorCode::InvalidArgument, "{}: degree must be >= 1 (degree={})", who, p);
  const bool tangents = opt.start_tangent.has_value() || opt.end_tangent.has_value();
  if (tangents && !(opt.start_tangent && opt.end_tangent))
    fail(ErrorCode::InvalidArgument, "{}: give both end tangents or none", who);
  const std::size_t need = tangents ? std::max<std::size_t>(2, static_cast<std::size_t>(p) - 1) : static_cast<std::size_t>(p) + 1;
  if (Q.size() < need)
    fail(ErrorCode::InvalidArgument, "{}: need at least {} points for degree {}{} (got {})", who, need, p,
         tangents ? " with end tangents" : "", Q.size());
  detail::check_finite_points(Q, who, "points");
  if (tangents) {
    const vec3 t[2] = {*opt.start_tangent, *opt.end_tangent};
    detail::check_finite_points(t, who, "tangents");
  }
  const auto ub = parameters(Q, opt.parametrization, who);
  const int n = static_cast<int>(Q.size()) - 1;  // last point index
  const int ncp = tangents ? n + 3 : n + 1;
  std::vector<double> U(static_cast<std::size_t>(ncp + p + 1));
  for (int i = 0; i <= p; ++i) {
    U[static_cast<std::size_t>(i)] = 0.0;
    U[U.size() - 1 - static_cast<std::size_t>(i)] = 1.0;
  }
  if (!tangents) {
    for (int j = 1; j <= n - p; ++j) {
      double s = 0.0;
      for (int i = j; i <= j + p - 1; ++i) s += ub[static_cast<std::size_t>(i)];
      U[static_cast<std::size_t>(j + p)] = s / p;
    }
  } else {
    for (int j = 1; j <= n - p + 2; ++j) {
      double s = 0.0;
      for (int i = j - 1; i <= j + p - 2; ++i) s += ub[static_cast<std::size_t>(std::clamp(i, 0, n))];
      U[static_cast<std::size_t>(j + p)] = s / p;
    }
  }
  std::vector<vec3> P(static_cast<std::size_t>(ncp));
  std::vector<double> N;
  int span = 0;
  if (!tangents) {
    // Unknowns P0..Pn; rows at each parameter.
    Band A(n + 1, p + 1);
    std::vector<vec3> b(Q.begin(), Q.end());
    for (int k = 0; k <= n; ++k) {
      basis_row(p, U, ncp, ub[static_cast<std::size_t>(k)], span, N);
      for (int j = 0; j <= p; ++j) A.at(k, span - p + j) = N[static_cast<std::size_t>(j)];
    }
    A.solve(b);
    P = std::move(b);
  } else {
    // P0, P1, P_{n+1}, P_{n+2} follow from the end conditions; solve the
    // interior collocation system for P2..Pn (rows at ub[1..n-1]).
    P[0] = Q[0];
    P[1] = Q[0] + (U[static_cast<std::size_t>(p + 1)] / p) * *opt.start_tangent;
    P[static_cast<std::size_t>(n + 2)] = Q[static_cast<std::size_t>(n)];
    P[static_cast<std::size_t>(n + 1)] =
        Q[static_cast<std::size_t>(n)] - ((1.0 - U[static_cast<std::size_t>(ncp - 1)]) / p) * *opt.end_tangent;
    const int m = n - 1;  // unknowns P2..Pn
    if (m > 0) {
      Band A(m, p + 2);
      std::vector<vec3> b(static_cast<std::size_t>(m));
      for (int k = 1; k <= n - 1; ++k) {
        basis_row(p, U, ncp, ub[static_cast<std::size_t>(k)], span, N);
        vec3 rhs = Q[static_cast<std::size_t>(k)];
        for (int j = 0; j <= p; ++j) {
          const int col = span - p + j;
          const double v = N[static_cast<std::size_t>(j)];
          if (col < 2 || col > n) rhs -= v * P[static_cast<std::size_t>(col)];
          else A.at(k - 1, col - 2) = v;
        }
        b[static_cast<std::size_t>(k - 1)] = rhs;
      }
      A.solve(b);
      for (int i = 0; i < m; ++i) P[static_cast<std::size_t>(i + 2)] = b[static_cast<std::size_t>(i)];
    }
  }
  return BSplineCurve(std::move(P), std::move(U), p);
}

BSplineCurve approximate(std::span<const vec3> Q, int n_control, int p, Parametrization par) {
  const char* who = "approximate";
  if (p < 1) fail(ErrorCode::InvalidArgument, "{}: degree must be >= 1 (degree={})", who, p);
  if (n_control < p + 1)
    fail(ErrorCode::InvalidArgument, "{}: n_control must be at least degree+1 (n_control={}, degree={})", who,
         n_control, p);
  if (static_cast<std::size_t>(n_control) > Q.size())
    fail(ErrorCode::InvalidArgument, "{}: n_control must not exceed the number of points (n_control={}, points={})",
         who, n_control, Q.size());
  detail::check_finite_points(Q, who, "points");
  if (static_cast<std::size_t>(n_control) == Q.size()) {
    InterpolationOptions o;
    o.degree = p;
    o.parametrization = par;
    return interpolate(Q, o);
  }
  const auto ub = parameters(Q, par, who);
  const int m = static_cast<int>(Q.size()) - 1, n = n_control - 1;
  std::vector<double> U(static_cast<std::size_t>(n + p + 2));
  for (int i = 0; i <= p; ++i) {
    U[static_cast<std::size_t>(i)] = 0.0;
    U[U.size() - 1 - static_cast<std::size_t>(i)] = 1.0;
  }
  const double d = static_cast<double>(m + 1) / static_cast<double>(n - p + 1);
  for (int j = 1; j <= n - p; ++j) {
    const int i = static_cast<int>(j * d);
    const double alpha = j * d - i;
    U[static_cast<std::size_t>(p + j)] = (1 - alpha) * ub[static_cast<std::size_t>(i - 1)] + alpha * ub[static_cast<std::size_t>(i)];
  }
  std::vector<vec3> P(static_cast<std::size_t>(n + 1));
  P[0] = Q[0];
  P[static_cast<std::size_t>(n)] = Q[static_cast<std::size_t>(m)];
  if (n >= 2) {
    Band A(n - 1, p);
    std::vector<vec3> R(static_cast<std::size_t>(n - 1), vec3(0.0));
    std::vector<double> N;
    int span = 0;
    for (int k = 1; k < m; ++k) {
      basis_row(p, U, n + 1, ub[static_cast<std::size_t>(k)], span, N);
      // Residual after the fixed end points.
      vec3 Rk = Q[static_cast<std::size_t>(k)];
      for (int j = 0; j <= p; ++j) {
        const int col = span - p + j;
        if (col == 0) Rk -= N[static_cast<std::size_t>(j)] * Q[0];
        if (col == n) Rk -= N[static_cast<std::size_t>(j)] * Q[static_cast<std::size_t>(m)];
      }
      for (int a = 0; a <= p; ++a) {
        const int ca = span - p + a;
        if (ca < 1 || ca > n - 1) continue;
        R[static_cast<std::size_t>(ca - 1)] += N[static_cast<std::size_t>(a)] * Rk;
        for (int b = 0; b <= p; ++b) {
          const int cb = span - p + b;
          if (cb < 1 || cb > n - 1) continue;
          A.at(ca - 1, cb - 1) += N[static_cast<std::size_t>(a)] * N[static_cast<std::size_t>(b)];
        }
      }
    }
    A.solve(R);
    for (int i = 1; i < n; ++i) P[static_cast<std::size_t>(i)] = R[static_cast<std::size_t>(i - 1)];
  }
  return BSplineCurve(std::move(P), std::move(U), p);
}

}  // namespace geom

namespace geom::detail {

std::vector<double> averaged_knots(std::span<const double> ub, int p) {
  const int n = static_cast<int>(ub.size()) - 1;
  std::vector<double> U(static_cast<std::size_t>(n + p + 2));
  for (int i = 0; i <= p; ++i) {
    U[static_cast<std::size_t>(i)] = 0.0;
    U[U.size() - 1 - static_cast<std::size_t>(i)] = 1.0;
  }
  for (int j = 1; j <= n - p; ++j) {
    double s = 0.0;
    for (int i = j; i <= j + p - 1; ++i) s += ub[static_cast<std::size_t>(i)];
    U[static_cast<std::size_t>(j + p)] = s / p;
  }
  return U;
}

std::vector<vec3> interpolate_with(std::span<const vec3> Q, std::span<const double> params,
                                   const std::vector<double>& U, int p) {
  const int n = static_cast<int>(Q.size());
  Band A(n, p + 1);
  std::vector<vec3> b(Q.begin(), Q.end());
  std::vector<double> N;
  int span = 0;
  for (int k = 0; k < n; ++k) {
    basis_row(p, U, n, params[static_cast<std::size_t>(k)], span, N);
    for (int j = 0; j <= p; ++j) A.at(k, span - p + j) = N[static_cast<std::size_t>(j)];
  }
  A.solve(b);
  return b;
}

}  // namespace geom::detail
