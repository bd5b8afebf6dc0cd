#include <geom/curve/bspline_curve.hpp>
#include <geom/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include <geom/curve/basis.hpp>

#include "curve_impl.hpp"

namespace geom {
namespace {

using detail::fail;
constexpr const char* kWho = "BSplineCurve";

std::vector<vec4> homogeneous(const std::vector<vec3>& p, const std::vector<double>& w) {
  std::vector<vec4> h(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double wi = w.empty() ? 1.0 : w[i];
    h[i] = vec4(p[i] * wi, wi);
  }
  return h;
}

void project(const std::vector<vec4>& h, bool rational, std::vector<vec3>& p, std::vector<double>& w) {
  p.resize(h.size());
  w.clear();
  if (rational) w.resize(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    p[i] = vec3(h[i]) / h[i].w;
    if (rational) w[i] = h[i].w;
  }
}

void validate(const std::vector<vec3>& pts, const std::vector<double>& knots, int p,
              const std::vector<double>& w) {
  if (p < 1) fail(ErrorCode::InvalidArgument, "{}: degree must be >= 1 (degree={})", kWho, p);
  const std::size_t n = pts.size();
  if (n < static_cast<std::size_t>(p) + 1)
    fail(ErrorCode::InvalidArgument,
         "{}: need at least degree+1 control points (degree={}, control points={})", kWho, p, n);
  if (knots.size() != n + static_cast<std::size_t>(p) + 1)
    fail(ErrorCode::InvalidArgument,
         "{}: knot count must equal control points + degree + 1 (expected {}, got {})", kWho,
         n + static_cast<std::size_t>(p) + 1, knots.size());
  detail::check_finite_points(pts, kWho, "control_points");
  detail::check_finite_values(knots, kWho, "knots");
  detail::check_weights(w, n, kWho);
  for (std::size_t i = 0; i + 1 < knots.size(); ++i)
    if (knots[i] > knots[i + 1])
      fail(ErrorCode::InvalidArgument, "{}: knots must be non-decreasing (knots[{}]={} > knots[{}]={})",
           kWho, i, knots[i], i + 1, knots[i + 1]);
  for (std::size_t i = 0; i < knots.size();) {
    std::size_t j = i;
    while (j < knots.size() && knots[j] == knots[i]) ++j;
    if (j - i > static_cast<std::size_t>(p) + 1)
      fail(ErrorCode::InvalidArgument,
           "{}: knot multiplicity must not exceed degree+1 (knot {} has multiplicity {}, degree={})",
           kWho, knots[i], j - i, p);
    i = j;
  }
  if (!(knots[static_cast<std::size_t>(p)] < knots[n]))
    fail(ErrorCode::InvalidArgument, "{}: the domain [knots[{}], knots[{}]] = [{}, {}] must not be empty",
         kWho, p, n, knots[static_cast<std::size_t>(p)], knots[n]);
}

std::vector<double> make_knots(std::size_t n, int p, KnotStyle style) {
  const std::size_t m = n + static_cast<std::size_t>(p) + 1;
  std::vector<double> U(m);
  if (style == KnotStyle::Uniform) {
    for (std::size_t i = 0; i < m; ++i) U[i] = static_cast<double>(i);
    return U;
  }
  const std::size_t inner = n - static_cast<std::size_t>(p);  // number of spans
  for (std::size_t i = 0; i < m; ++i) {
    if (i <= static_cast<std::size_t>(p)) U[i] = 0.0;
    else if (i >= n) U[i] = 1.0;
    else U[i] = static_cast<double>(i - static_cast<std::size_t>(p)) / static_cast<double>(inner);
  }
  return U;
}

// ---- batch kernels --------------------------------------------------------

// Per-span reciprocals of the knot differences used by the Cox-de Boor
// triangle (they depend on the span only, not on u): sorted parameters
// recompute them only when the span changes, so the hot loop has no division.
template <int P>
struct SpanCache {
  int span = -1;
  double inv[P + 1][P + 1] = {};  // inv[j][r] = 1 / (U[span+r+1] - U[span+1-j+r])
  double dc[P + 1] = {};      // dc[i] = P / (U[span+i+1] - U[span-P+i+1])
  void update(int s, const double* U) {
    if (s == span) return;
    span = s;
    for (int j = 1; j <= P; ++j)
      for (int r = 0; r < j; ++r) inv[j][r] = 1.0 / (U[s + r + 1] - U[s + 1 - j + r]);
    for (int i = 0; i < P; ++i) dc[i] = P / (U[s + i + 1] - U[s - P + i + 1]);
  }
  // Basis (degree P) at u; when D is given also first derivatives.
  void basis(double u, const double* U, double* N, double* D = nullptr) const {
    double left[P + 1], right[P + 1];
    N[0] = 1.0;
    for (int j = 1; j <= P; ++j) {
      if (D != nullptr && j == P) {
        D[0] = -dc[0] * N[0];
        for (int i = 1; i < P; ++i) D[i] = dc[i - 1] * N[i - 1] - dc[i] * N[i];
        D[P] = dc[P - 1] * N[P - 1];
      }
      left[j] = u - U[span + 1 - j];
      right[j] = U[span + j] - u;
      double saved = 0.0;
      for (int r = 0; r < j; ++r) {
        const double temp = N[r] * inv[j][r];
        N[r] = saved + right[r + 1] * temp;
        saved = left[j - r] * temp;
      }
      N[j] = saved;
    }
  }
};

struct Domain {
  double a, b;
  bool periodic;
  double wrap(double t) const {
    if (t >= a && t <= b) return t;
    if (periodic && std::isfinite(t)) {
      const double per = b - a;
      double r = std::fmod(t - a, per);
      if (r < 0) r += per;
      return a + r;
    }
    fail(ErrorCode::DomainError, "BSplineCurve::evaluate: t={} outside the domain [{}, {}]", t, a, b);
  }
};

template <int P, class V, class Store>
void eval_fixed(const double* U, int n, const V* cp, Domain dom, const double* ts, std::size_t count,
                Store&& store) {
  SpanCache<P> cache;
  int span = P;
  double N[P + 1];
  for (std::size_t i = 0; i < count; ++i) {
    const double u = dom.wrap(ts[i]);
    span = detail::find_span_hint(n, P, U, u, span);
    cache.update(span, U);
    cache.basis(u, U, N);
    const V* q = cp + (span - P);
    V acc = N[0] * q[0];
    for (int j = 1; j <= P; ++j) acc += N[j] * q[j];
    store(i, acc);
  }
}

template <class V, class Store>
void eval_dyn(const double* U, int n, int p, const V* cp, Domain dom, const double* ts,
              std::size_t count, Store&& store) {
  std::vector<double> N(static_cast<std::size_t>(p + 1)), left(N.size()), right(N.size());
  int span = p;
  for (std::size_t i = 0; i < count; ++i) {
    const double u = dom.wrap(ts[i]);
    span = detail::find_span_hint(n, p, U, u, span);
    detail::basis_unchecked(span, u, p, U, N.data(), left.data(), right.data());
    const V* q = cp + (span - p);
    V acc = N[0] * q[0];
    for (int j = 1; j <= p; ++j) acc += N[static_cast<std::size_t>(j)] * q[j];
    store(i, acc);
  }
}

template <class V, class Store>
void eval_any(const double* U, int n, int p, const V* cp, Domain dom, const double* ts,
              std::size_t count, Store&& store) {
  switch (p) {
    case 1: return eval_fixed<1>(U, n, cp, dom, ts, count, store);
    case 2: return eval_fixed<2>(U, n, cp, dom, ts, count, store);
    case 3: return eval_fixed<3>(U, n, cp, dom, ts, count, store);
    case 4: return eval_fixed<4>(U, n, cp, dom, ts, count, store);
    case 5: return eval_fixed<5>(U, n, cp, dom, ts, count, store);
    default: return eval_dyn(U, n, p, cp, dom, ts, count, store);
  }
}

// First derivative: Store receives (value, derivative) in homogeneous form.
template <int P, class V, class Store>
void d1_fixed(const double* U, int n, const V* cp, Domain dom, const double* ts, std::size_t count,
              Store&& store) {
  SpanCache<P> cache;
  int span = P;
  double N[P + 1], D[P + 1];
  for (std::size_t i = 0; i < count; ++i) {
    const double u = dom.wrap(ts[i]);
    span = detail::find_span_hint(n, P, U, u, span);
    cache.update(span, U);
    cache.basis(u, U, N, D);
    const V* q = cp + (span - P);
    V c = N[0] * q[0], d = D[0] * q[0];
    for (int j = 1; j <= P; ++j) {
      c += N[j] * q[j];
      d += D[j] * q[j];
    }
    store(i, c, d);
  }
}

// All derivatives 0..k (homogeneous), any degree.
template <class V, class Store>
void derivs_dyn(const double* U, int n, int p, int k, const V* cp, Domain dom, const double* ts,
                std::size_t count, Store&& store) {
  const auto w = static_cast<std::size_t>(p + 1);
  std::vector<double> ders(w * static_cast<std::size_t>(k + 1));
  std::vector<double> scratch(static_cast<std::size_t>(detail::basis_derivs_scratch_size(p)));
  std::vector<V> A(static_cast<std::size_t>(k + 1));
  int span = p;
  for (std::size_t i = 0; i < count; ++i) {
    const double u = dom.wrap(ts[i]);
    span = detail::find_span_hint(n, p, U, u, span);
    detail::basis_derivs_unchecked(span, u, p, k, U, ders.data(), scratch.data());
    const V* q = cp + (span - p);
    for (int r = 0; r <= k; ++r) {
      const double* row = ders.data() + static_cast<std::size_t>(r) * w;
      V acc = row[0] * q[0];
      for (int j = 1; j <= p; ++j) acc += row[j] * q[j];
      A[static_cast<std::size_t>(r)] = acc;
    }
    store(i, A);
  }
}

double binom(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

// Quotient rule on homogeneous derivatives A (0..k) → C (0..k).
inline void rational_derivs(const std::vector<vec4>& A, vec3* C) {
  const std::size_t k = A.size() - 1;
  for (std::size_t j = 0; j <= k; ++j) {
    vec3 v = vec3(A[j]);
    for (std::size_t i = 1; i <= j; ++i)
      v -= binom(static_cast<int>(j), static_cast<int>(i)) * A[i].w * C[j - i];
    C[j] = v / A[0].w;
  }
}

// ---- knot algorithms on homogeneous points ---------------------------------

struct Hom {
  std::vector<vec4> P;
  std::vector<double> U;
  int p;
  int n() const { return static_cast<int>(P.size()); }
};

// A5.1: insert u r times (caller checked s + r <= p + 1 as needed).
Hom insert(const Hom& c, double u, int r) {
  if (r <= 0) return c;
  const int p = c.p, n = c.n();
  const auto& U = c.U;
  const auto& P = c.P;
  const int k = static_cast<int>(std::upper_bound(U.begin(), U.end(), u) - U.begin()) - 1;
  const int s = knot_multiplicity(U, u);
  Hom q;
  q.p = p;
  q.U.resize(U.size() + static_cast<std::size_t>(r));
  q.P.resize(static_cast<std::size_t>(n + r));
  for (int i = 0; i <= k; ++i) q.U[static_cast<std::size_t>(i)] = U[static_cast<std::size_t>(i)];
  for (int i = 1; i <= r; ++i) q.U[static_cast<std::size_t>(k + i)] = u;
  for (std::size_t i = static_cast<std::size_t>(k) + 1; i < U.size(); ++i) q.U[i + static_cast<std::size_t>(r)] = U[i];
  for (int i = 0; i <= k - p; ++i) q.P[static_cast<std::size_t>(i)] = P[static_cast<std::size_t>(i)];
  for (int i = k - s; i < n; ++i) q.P[static_cast<std::size_t>(i + r)] = P[static_cast<std::size_t>(i)];
  std::vector<vec4> R(static_cast<std::size_t>(p - s + 1));
  for (int i = 0; i <= p - s; ++i) R[static_cast<std::size_t>(i)] = P[static_cast<std::size_t>(k - p + i)];
  int L = 0;
  for (int j = 1; j <= r; ++j) {
    L = k - p + j;
    for (int i = 0; i <= p - j - s; ++i) {
      const double alpha = (u - U[static_cast<std::size_t>(L + i)]) /
                           (U[static_cast<std::size_t>(i + k + 1)] - U[static_cast<std::size_t>(L + i)]);
      R[static_cast<std::size_t>(i)] = alpha * R[static_cast<std::size_t>(i + 1)] + (1.0 - alpha) * R[static_cast<std::size_t>(i)];
    }
    q.P[static_cast<std::size_t>(L)] = R[0];
    q.P[static_cast<std::size_t>(k + r - j - s)] = R[static_cast<std::size_t>(p - j - s)];
  }
  for (int i = L + 1; i < k - s; ++i) q.P[static_cast<std::size_t>(i)] = R[static_cast<std::size_t>(i - L)];
  return q;
}

// A5.4: insert the sorted knots X (inside the domain).
Hom refine(const Hom& c, const std::vector<double>& X) {
  if (X.empty()) return c;
  const int p = c.p, n = c.n() - 1, m = n + p + 1, r = static_cast<int>(X.size()) - 1;
  const auto& U = c.U;
  const auto& P = c.P;
  const int a = detail::find_span_unchecked(n + 1, p, U.data(), X.front());
  const int b = detail::find_span_unchecked(n + 1, p, U.data(), X.back()) + 1;
  Hom q;
  q.p = p;
  q.P.resize(static_cast<std::size_t>(n + r + 2));
  q.U.resize(static_cast<std::size_t>(m + r + 2));
  auto Q = [&](int i) -> vec4& { return q.P[static_cast<std::size_t>(i)]; };
  auto Ub = [&](int i) -> double& { return q.U[static_cast<std::size_t>(i)]; };
  auto u_ = [&](int i) { return U[static_cast<std::size_t>(i)]; };
  for (int j = 0; j <= a - p; ++j) Q(j) = P[static_cast<std::size_t>(j)];
  for (int j = b - 1; j <= n; ++j) Q(j + r + 1) = P[static_cast<std::size_t>(j)];
  for (int j = 0; j <= a; ++j) Ub(j) = u_(j);
  for (int j = b + p; j <= m; ++j) Ub(j + r + 1) = u_(j);
  int i = b + p - 1, k = b + p + r;
  for (int j = r; j >= 0; --j) {
    const double x = X[static_cast<std::size_t>(j)];
    while (x <= u_(i) && i > a) {
      Q(k - p - 1) = P[static_cast<std::size_t>(i - p - 1)];
      Ub(k) = u_(i);
      --k;
      --i;
    }
    Q(k - p - 1) = Q(k - p);
    for (int l = 1; l <= p; ++l) {
      const int ind = k - p + l;
      double alfa = Ub(k + l) - x;
      if (std::fabs(alfa) == 0.0) {
        Q(ind - 1) = Q(ind);
      } else {
        alfa = alfa / (Ub(k + l) - u_(i - p + l));
        Q(ind - 1) = alfa * Q(ind - 1) + (1.0 - alfa) * Q(ind);
      }
    }
    Ub(k) = x;
    --k;
  }
  return q;
}

// A5.8: remove u (index r of its last occurrence, multiplicity s) up to num
// times within tol (homogeneous distance). Returns the number removed.
int remove(Hom& c, double u, int num, double tol) {
  const int p = c.p, n = c.n() - 1, m = n + p + 1, ord = p + 1;
  auto& U = c.U;
  auto& P = c.P;
  const int r = static_cast<int>(std::upper_bound(U.begin(), U.end(), u) - U.begin()) - 1;
  const int s = knot_multiplicity(U, u);
  const int fout = (2 * r - s - p) / 2;
  int first = r - p, last = r - s;
  std::vector<vec4> temp(static_cast<std::size_t>(2 * p + 1 + 2));
  auto T = [&](int i) -> vec4& { return temp[static_cast<std::size_t>(i)]; };
  auto Pw = [&](int i) -> vec4& { return P[static_cast<std::size_t>(i)]; };
  auto u_ = [&](int i) { return U[static_cast<std::size_t>(i)]; };
  int t = 0;
  for (t = 0; t < num; ++t) {
    const int off = first - 1;
    T(0) = Pw(off);
    T(last + 1 - off) = Pw(last + 1);
    int i = first, j = last, ii = 1, jj = last - off;
    bool remflag = false;
    while (j - i > t) {
      const double alfi = (u - u_(i)) / (u_(i + ord + t) - u_(i));
      const double alfj = (u - u_(j - t)) / (u_(j + ord) - u_(j - t));
      T(ii) = (Pw(i) - (1.0 - alfi) * T(ii - 1)) / alfi;
      T(jj) = (Pw(j) - alfj * T(jj + 1)) / (1.0 - alfj);
      ++i;
      ++ii;
      --j;
      --jj;
    }
    if (j - i < t) {
      if (glm::length(T(ii - 1) - T(jj + 1)) <= tol) remflag = true;
    } else {
      const double alfi = (u - u_(i)) / (u_(i + ord + t) - u_(i));
      if (glm::length(Pw(i) - (alfi * T(ii + t + 1) + (1.0 - alfi) * T(ii - 1))) <= tol) remflag = true;
    }
    if (!remflag) break;
    i = first;
    j = last;
    while (j - i > t) {
      Pw(i) = T(i - off);
      Pw(j) = T(j - off);
      ++i;
      --j;
    }
    --first;
    ++last;
  }
  if (t == 0) return 0;
  for (int k = r + 1; k <= m; ++k) U[static_cast<std::size_t>(k - t)] = u_(k);
  int j = fout, i = j;
  for (int k = 1; k < t; ++k) {
    if (k % 2 == 1) ++i;
    else --j;
  }
  for (int k = i + 1; k <= n; ++k) {
    Pw(j) = Pw(k);
    ++j;
  }
  U.resize(U.size() - static_cast<std::size_t>(t));
  P.resize(P.size() - static_cast<std::size_t>(t));
  return t;
}

}  // namespace

// ---- construction -----------------------------------------------------------

BSplineCurve::BSplineCurve(Unchecked, std::vector<vec3> pts, std::vector<double> knots, int degree,
                           std::vector<double> weights, bool periodic)
    : points_(std::move(pts)),
      knots_(std::move(knots)),
      weights_(std::move(weights)),
      degree_(degree),
      periodic_(periodic) {}

BSplineCurve::BSplineCurve(std::vector<vec3> control_points, int degree, KnotStyle style,
                           std::vector<double> weights)
    : points_(std::move(control_points)), weights_(std::move(weights)), degree_(degree) {
  if (degree_ < 1) fail(ErrorCode::InvalidArgument, "{}: degree must be >= 1 (degree={})", kWho, degree_);
  if (points_.size() < static_cast<std::size_t>(degree_) + 1)
    fail(ErrorCode::InvalidArgument,
         "{}: need at least degree+1 control points (degree={}, control points={})", kWho, degree_,
         points_.size());
  knots_ = make_knots(points_.size(), degree_, style);
  validate(points_, knots_, degree_, weights_);
}

BSplineCurve::BSplineCurve(std::vector<vec3> control_points, std::vector<double> knots, int degree,
                           std::vector<double> weights)
    : points_(std::move(control_points)),
      knots_(std::move(knots)),
      weights_(std::move(weights)),
      degree_(degree) {
  validate(points_, knots_, degree_, weights_);
}

BSplineCurve BSplineCurve::periodic(std::vector<vec3> control_points, int degree,
                                    std::vector<double> breakpoints, std::vector<double> weights) {
  const char* who = "BSplineCurve::periodic";
  if (degree < 1) fail(ErrorCode::InvalidArgument, "{}: degree must be >= 1 (degree={})", who, degree);
  const std::size_t n = control_points.size();
  const auto p = static_cast<std::size_t>(degree);
  if (n < p + 1)
    fail(ErrorCode::InvalidArgument,
         "{}: need at least degree+1 control points (degree={}, control points={})", who, degree, n);
  detail::check_finite_points(control_points, who, "control_points");
  detail::check_weights(weights, n, who);
  if (breakpoints.empty()) {
    breakpoints.resize(n + 1);
    for (std::size_t i = 0; i <= n; ++i) breakpoints[i] = static_cast<double>(i) / static_cast<double>(n);
  }
  if (breakpoints.size() != n + 1)
    fail(ErrorCode::InvalidArgument,
         "{}: need control points + 1 breakpoints (expected {}, got {})", who, n + 1, breakpoints.size());
  detail::check_finite_values(breakpoints, who, "breakpoints");
  for (std::size_t i = 0; i < n; ++i)
    if (!(breakpoints[i] < breakpoints[i + 1]))
      fail(ErrorCode::InvalidArgument,
           "{}: breakpoints must be strictly increasing (breakpoints[{}]={} >= breakpoints[{}]={})", who, i,
           breakpoints[i], i + 1, breakpoints[i + 1]);
  const double T = breakpoints[n] - breakpoints[0];
  std::vector<double> U(n + 2 * p + 1);
  for (std::size_t idx = 0; idx < U.size(); ++idx) {
    const long i = static_cast<long>(idx) - static_cast<long>(p);  // index into one period
    const long nn = static_cast<long>(n);
    if (i < 0) U[idx] = breakpoints[static_cast<std::size_t>(i + nn)] - T;
    else if (i > nn) U[idx] = breakpoints[static_cast<std::size_t>(i - nn)] + T;
    else U[idx] = breakpoints[static_cast<std::size_t>(i)];
  }
  std::vector<vec3> P = control_points;
  std::vector<double> W = weights;
  for (std::size_t i = 0; i < p; ++i) {
    P.push_back(control_points[i]);
    if (!W.empty()) W.push_back(weights[i]);
  }
  BSplineCurve c(std::move(P), std::move(U), degree, std::move(W));
  c.periodic_ = true;
  return c;
}

Interval BSplineCurve::domain() const noexcept {
  return {knots_[static_cast<std::size_t>(degree_)], knots_[points_.size()]};
}

double BSplineCurve::wrap(double t, const char* who) const {
  const Interval d = domain();
  if (t >= d.lo && t <= d.hi) return t;
  if (periodic_ && std::isfinite(t)) {
    double r = std::fmod(t - d.lo, d.hi - d.lo);
    if (r < 0) r += d.hi - d.lo;
    return d.lo + r;
  }
  fail(ErrorCode::DomainError, "{}: t={} outside the domain [{}, {}]", who, t, d.lo, d.hi);
}

// ---- evaluation -------------------------------------------------------------

vec3 BSplineCurve::evaluate(double t) const {
  const double u = wrap(t, "BSplineCurve::evaluate");
  const int p = degree_, n = static_cast<int>(points_.size());
  const int k = detail::find_span_unchecked(n, p, knots_.data(), u);
  // de Boor's algorithm on the p+1 homogeneous points of the span.
  std::vector<vec4> d(static_cast<std::size_t>(p + 1));
  for (int j = 0; j <= p; ++j) {
    const auto idx = static_cast<std::size_t>(k - p + j);
    const double w = weights_.empty() ? 1.0 : weights_[idx];
    d[static_cast<std::size_t>(j)] = vec4(points_[idx] * w, w);
  }
  const auto& U = knots_;
  for (int r = 1; r <= p; ++r)
    for (int j = p; j >= r; --j) {
      const double lo = U[static_cast<std::size_t>(j + k - p)];
      const double hi = U[static_cast<std::size_t>(j + 1 + k - r)];
      const double alpha = (u - lo) / (hi - lo);
      d[static_cast<std::size_t>(j)] = (1.0 - alpha) * d[static_cast<std::size_t>(j - 1)] + alpha * d[static_cast<std::size_t>(j)];
    }
  const vec4 h = d[static_cast<std::size_t>(p)];
  return vec3(h) / h.w;
}

void BSplineCurve::evaluate(std::span<const double> ts, std::span<vec3> out, Threads threads) const {
  if (ts.size() != out.size())
    fail(ErrorCode::InvalidArgument,
         "BSplineCurve::evaluate: out.size() must equal ts.size() (ts={}, out={})", ts.size(), out.size());
  const Interval d = domain();
  const Domain dom{d.lo, d.hi, periodic_};
  const int n = static_cast<int>(points_.size());
  const double* U = knots_.data();
  if (!is_rational()) {
    detail::for_chunks(ts.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
      vec3* o = out.data() + b;
      eval_any(U, n, degree_, points_.data(), dom, ts.data() + b, e - b,
               [o](std::size_t i, const vec3& v) { o[i] = v; });
    });
  } else {
    const auto h = homogeneous(points_, weights_);
    detail::for_chunks(ts.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
      vec3* o = out.data() + b;
      eval_any(U, n, degree_, h.data(), dom, ts.data() + b, e - b,
               [o](std::size_t i, const vec4& v) { o[i] = vec3(v) / v.w; });
    });
  }
}

std::vector<vec3> BSplineCurve::derivatives(double t, int k) const {
  detail::check_derivative_order(k, "BSplineCurve::derivatives");
  const double ts[1] = {t};
  std::vector<vec3> out(static_cast<std::size_t>(k + 1));
  derivatives(ts, k, out, Threads::Single);
  return out;
}

void BSplineCurve::derivatives(std::span<const double> ts, int k, std::span<vec3> out,
                               Threads threads) const {
  detail::check_derivative_order(k, "BSplineCurve::derivatives");
  const std::size_t w = static_cast<std::size_t>(k) + 1;
  if (out.size() != ts.size() * w)
    fail(ErrorCode::InvalidArgument,
         "BSplineCurve::derivatives: out.size() must equal ts.size()*(order+1) (ts={}, order={}, out={})",
         ts.size(), k, out.size());
  const Interval d = domain();
  const Domain dom{d.lo, d.hi, periodic_};
  const int n = static_cast<int>(points_.size());
  const auto h = homogeneous(points_, weights_);
  const bool rational = is_rational();
  detail::for_chunks(ts.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
    derivs_dyn(knots_.data(), n, degree_, k, h.data(), dom, ts.data() + b, e - b,
               [&](std::size_t i, const std::vector<vec4>& A) {
                 vec3* o = out.data() + (b + i) * w;
                 if (rational) {
                   rational_derivs(A, o);
                 } else {
                   for (std::size_t j = 0; j < w; ++j) o[j] = vec3(A[j]);
                 }
               });
  });
}

void BSplineCurve::evaluate_derivative(std::span<const double> ts, int k, std::span<vec3> out,
                                       Threads threads) const {
  detail::check_derivative_order(k, "BSplineCurve::evaluate_derivative");
  if (ts.size() != out.size())
    fail(ErrorCode::InvalidArgument,
         "BSplineCurve::evaluate_derivative: out.size() must equal ts.size() (ts={}, out={})", ts.size(),
         out.size());
  if (k == 0) return evaluate(ts, out, threads);
  const Interval d = domain();
  const Domain dom{d.lo, d.hi, periodic_};
  const int n = static_cast<int>(points_.size());
  const double* U = knots_.data();
  if (k == 1 && degree_ <= 5) {
    auto run = [&](auto P_, const auto* cp, auto store) {
      constexpr int P = decltype(P_)::value;
      detail::for_chunks(ts.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
        d1_fixed<P>(U, n, cp, dom, ts.data() + b, e - b,
                    [&](std::size_t i, const auto& c, const auto& dd) { store(b + i, c, dd); });
      });
    };
    auto dispatch = [&](const auto* cp, auto store) {
      switch (degree_) {
        case 1: return run(std::integral_constant<int, 1>{}, cp, store);
        case 2: return run(std::integral_constant<int, 2>{}, cp, store);
        case 3: return run(std::integral_constant<int, 3>{}, cp, store);
        case 4: return run(std::integral_constant<int, 4>{}, cp, store);
        default: return run(std::integral_constant<int, 5>{}, cp, store);
      }
    };
    if (!is_rational()) {
      vec3* o = out.data();
      dispatch(points_.data(), [o](std::size_t i, const vec3&, const vec3& dd) { o[i] = dd; });
    } else {
      const auto h = homogeneous(points_, weights_);
      vec3* o = out.data();
      dispatch(h.data(), [o](std::size_t i, const vec4& c, const vec4& dd) {
        o[i] = (vec3(dd) - dd.w * (vec3(c) / c.w)) / c.w;
      });
    }
    return;
  }
  const auto h = homogeneous(points_, weights_);
  const bool rational = is_rational();
  detail::for_chunks(ts.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
    std::vector<vec3> C(static_cast<std::size_t>(k + 1));
    derivs_dyn(U, n, degree_, k, h.data(), dom, ts.data() + b, e - b,
               [&](std::size_t i, const std::vector<vec4>& A) {
                 if (rational) {
                   rational_derivs(A, C.data());
                   out[b + i] = C[static_cast<std::size_t>(k)];
                 } else {
                   out[b + i] = vec3(A[static_cast<std::size_t>(k)]);
                 }
               });
  });
}

vec3 BSplineCurve::tangent(double t) const {
  const auto d = derivatives(t, 1);
  const double l = glm::length(d[1]);
  return l > 0.0 ? d[1] / l : vec3(0.0);
}

double BSplineCurve::curvature(double t) const {
  const auto d = derivatives(t, 2);
  const double l = glm::length(d[1]);
  return l > 0.0 ? glm::length(glm::cross(d[1], d[2])) / (l * l * l) : 0.0;
}

double BSplineCurve::torsion(double t) const {
  const auto d = derivatives(t, 3);
  const vec3 c = glm::cross(d[1], d[2]);
  const double c2 = glm::dot(c, c);
  return c2 > 0.0 ? glm::dot(c, d[3]) / c2 : 0.0;
}

// ---- structural edits -----------------------------------------------------

namespace {
Hom to_hom(const BSplineCurve& c) {
  return {homogeneous(c.control_points(), c.weights()), c.knots(), c.degree()};
}
}  // namespace

#define LIBGEOM_FROM_HOM(h, rational)                                                   \
  [&](const Hom& hh) {                                                                  \
    std::vector<vec3> pp;                                                               \
    std::vector<double> ww;                                                             \
    project(hh.P, rational, pp, ww);                                                    \
    return BSplineCurve(std::move(pp), hh.U, hh.p, std::move(ww));                      \
  }(h)

BSplineCurve BSplineCurve::insert_knot(double t, int times) const {
  const Interval d = domain();
  if (!(t >= d.lo && t <= d.hi))
    fail(ErrorCode::DomainError, "BSplineCurve::insert_knot: t={} outside the domain [{}, {}]", t, d.lo, d.hi);
  if (times < 0) fail(ErrorCode::InvalidArgument, "BSplineCurve::insert_knot: times must be >= 0 (times={})", times);
  const int s = knot_multiplicity(knots_, t);
  if (s + times > degree_)
    fail(ErrorCode::InvalidArgument,
         "BSplineCurve::insert_knot: multiplicity of t={} would exceed the degree ({} + {} > {})", t, s,
         times, degree_);
  if (times == 0) return *this;
  return LIBGEOM_FROM_HOM(insert(to_hom(*this), t, times), is_rational());
}

BSplineCurve BSplineCurve::refine_knots(std::span<const double> new_knots) const {
  const char* who = "BSplineCurve::refine_knots";
  if (new_knots.empty()) return *this;
  const Interval d = domain();
  for (std::size_t i = 0; i < new_knots.size(); ++i) {
    if (!(new_knots[i] >= d.lo && new_knots[i] <= d.hi))
      fail(ErrorCode::DomainError, "{}: knots[{}]={} outside the domain [{}, {}]", who, i, new_knots[i], d.lo, d.hi);
    if (i && new_knots[i - 1] > new_knots[i])
      fail(ErrorCode::InvalidArgument, "{}: knots must be non-decreasing (knots[{}]={} > knots[{}]={})", who,
           i - 1, new_knots[i - 1], i, new_knots[i]);
  }
  for (std::size_t i = 0; i < new_knots.size();) {
    std::size_t j = i;
    while (j < new_knots.size() && new_knots[j] == new_knots[i]) ++j;
    const int total = knot_multiplicity(knots_, new_knots[i]) + static_cast<int>(j - i);
    if (total > degree_)
      fail(ErrorCode::InvalidArgument, "{}: multiplicity of knot {} would exceed the degree ({} > {})", who,
           new_knots[i], total, degree_);
    i = j;
  }
  std::vector<double> X(new_knots.begin(), new_knots.end());
  return LIBGEOM_FROM_HOM(refine(to_hom(*this), X), is_rational());
}

KnotRemoval BSplineCurve::remove_knot(double t, int times, double tolerance) const {
  const char* who = "BSplineCurve::remove_knot";
  const Interval d = domain();
  const int s = knot_multiplicity(knots_, t);
  if (s == 0 || !(t > d.lo && t < d.hi))
    fail(ErrorCode::InvalidArgument, "{}: t={} is not an interior knot of the domain [{}, {}]", who, t, d.lo, d.hi);
  if (times < 1) fail(ErrorCode::InvalidArgument, "{}: times must be >= 1 (times={})", who, times);
  if (!(tolerance >= 0.0)) fail(ErrorCode::InvalidArgument, "{}: tolerance must be >= 0 (tolerance={})", who, tolerance);
  Hom h = to_hom(*this);
  // Homogeneous tolerance (NURBS Book eq. 5.30) so the projected curve moves at most `tolerance`.
  double wmin = 1.0, pmax = 0.0;
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (!weights_.empty()) wmin = std::min(wmin, weights_[i]);
    pmax = std::max(pmax, glm::length(points_[i]));
  }
  const double tol = is_rational() ? tolerance * wmin / (1.0 + pmax) : tolerance;
  const int removed = remove(h, t, std::min(times, s), tol);
  if (removed == 0) return {*this, 0};
  return {LIBGEOM_FROM_HOM(h, is_rational()), removed};
}

BSplineCurve BSplineCurve::clamped() const {
  Hom h = to_hom(*this);
  const int p = degree_;
  const Interval d = domain();
  // Start: raise the multiplicity of a to p, then drop what lies before it.
  {
    const int s = knot_multiplicity(h.U, d.lo);
    if (s < p + 1 || h.U.front() != d.lo) {
      if (s < p) h = insert(h, d.lo, p - s);
      const auto f = static_cast<std::size_t>(std::lower_bound(h.U.begin(), h.U.end(), d.lo) - h.U.begin());
      if (f > 0) {
        std::vector<double> U{d.lo};
        U.insert(U.end(), h.U.begin() + static_cast<std::ptrdiff_t>(f), h.U.end());
        h.U = std::move(U);
        h.P.erase(h.P.begin(), h.P.begin() + static_cast<std::ptrdiff_t>(f - 1));
      }
    }
  }
  {
    const int s = knot_multiplicity(h.U, d.hi);
    if (s < p + 1 || h.U.back() != d.hi) {
      if (s < p) h = insert(h, d.hi, p - s);
      const auto l = static_cast<std::size_t>(std::upper_bound(h.U.begin(), h.U.end(), d.hi) - h.U.begin()) - 1;
      if (l + 1 < h.U.size()) {
        h.U.resize(l + 1);
        h.U.push_back(d.hi);
        h.P.resize(l + 1 - static_cast<std::size_t>(p));
      }
    }
  }
  return LIBGEOM_FROM_HOM(h, is_rational());
}

std::vector<BezierCurve> BSplineCurve::to_bezier() const {
  const BSplineCurve c = clamped();
  const int p = degree_;
  std::vector<double> X;
  const auto& U = c.knots_;
  const Interval d = domain();
  for (std::size_t i = 0; i < U.size();) {
    std::size_t j = i;
    while (j < U.size() && U[j] == U[i]) ++j;
    if (U[i] > d.lo && U[i] < d.hi)
      for (std::size_t k = j - i; k < static_cast<std::size_t>(p); ++k) X.push_back(U[i]);
    i = j;
  }
  const Hom h = refine(to_hom(c), X);
  std::vector<BezierCurve> out;
  for (int k = p; k + 1 < static_cast<int>(h.U.size()) - p; ++k) {
    if (!(h.U[static_cast<std::size_t>(k)] < h.U[static_cast<std::size_t>(k + 1)])) continue;
    std::vector<vec3> pts(static_cast<std::size_t>(p + 1));
    std::vector<double> w;
    if (is_rational()) w.resize(pts.size());
    for (int j = 0; j <= p; ++j) {
      const vec4 q = h.P[static_cast<std::size_t>(k - p + j)];
      pts[static_cast<std::size_t>(j)] = vec3(q) / q.w;
      if (is_rational()) w[static_cast<std::size_t>(j)] = q.w;
    }
    out.emplace_back(std::move(pts), std::move(w));
  }
  return out;
}

BSplineCurve BSplineCurve::elevate_degree(int times) const {
  if (times < 0) fail(ErrorCode::InvalidArgument, "BSplineCurve::elevate_degree: times must be >= 0 (times={})", times);
  if (times > detail::kMaxElevatedDegree - degree_)
    fail(ErrorCode::InvalidArgument, "BSplineCurve::elevate_degree: the degree would be {}, more than {}",
         static_cast<long long>(degree_) + times, detail::kMaxElevatedDegree);
  if (times == 0) return *this;
  const BSplineCurve c = clamped();
  const int p = degree_, q = p + times;
  const Interval d = domain();
  // Distinct interior knots and their multiplicities.
  std::vector<std::pair<double, int>> inner;
  for (std::size_t i = 0; i < c.knots_.size();) {
    std::size_t j = i;
    while (j < c.knots_.size() && c.knots_[j] == c.knots_[i]) ++j;
    if (c.knots_[i] > d.lo && c.knots_[i] < d.hi) inner.emplace_back(c.knots_[i], static_cast<int>(j - i));
    i = j;
  }
  // Elevate every Bezier segment, join them with knots of multiplicity q,
  // then remove each joint knot back to multiplicity m + times (exact).
  const auto segs = c.to_bezier();
  Hom h;
  h.p = q;
  // A knot of multiplicity p+1 is a break (C^-1): it keeps q+1 copies and
  // its two segments share no control point.
  for (int i = 0; i <= q; ++i) h.U.push_back(d.lo);
  for (const auto& [u, m] : inner)
    for (int i = 0; i < (m > p ? q + 1 : q); ++i) h.U.push_back(u);
  for (int i = 0; i <= q; ++i) h.U.push_back(d.hi);
  for (std::size_t s = 0; s < segs.size(); ++s) {
    const BezierCurve e = segs[s].elevate_degree(times);
    const auto hp = homogeneous(e.control_points(), e.weights());
    const bool shared = s > 0 && inner[s - 1].second <= p;
    h.P.insert(h.P.end(), hp.begin() + (shared ? 1 : 0), hp.end());
  }
  for (const auto& [u, m] : inner) {
    const int excess = (m > p ? q + 1 : q) - (m + times);
    if (excess > 0) remove(h, u, excess, std::numeric_limits<double>::infinity());
  }
  return LIBGEOM_FROM_HOM(h, is_rational());
}

std::pair<BSplineCurve, BSplineCurve> BSplineCurve::split(double t) const {
  const Interval d = domain();
  if (!(t > d.lo && t < d.hi))
    fail(ErrorCode::DomainError, "BSplineCurve::split: t must lie inside the domain ({}, {}) (t={})", d.lo, d.hi, t);
  const int p = degree_;
  const int s = knot_multiplicity(knots_, t);
  Hom h = insert(to_hom(*this), t, std::max(0, p - s));
  // t now has multiplicity >= p; first index f of t.
  const auto f = static_cast<std::size_t>(std::lower_bound(h.U.begin(), h.U.end(), t) - h.U.begin());
  const auto l = static_cast<std::size_t>(std::upper_bound(h.U.begin(), h.U.end(), t) - h.U.begin());
  Hom a, b;
  a.p = b.p = p;
  a.U.assign(h.U.begin(), h.U.begin() + static_cast<std::ptrdiff_t>(f));
  for (int i = 0; i <= p; ++i) a.U.push_back(t);
  a.P.assign(h.P.begin(), h.P.begin() + static_cast<std::ptrdiff_t>(a.U.size() - static_cast<std::size_t>(p) - 1));
  for (int i = 0; i <= p; ++i) b.U.push_back(t);
  b.U.insert(b.U.end(), h.U.begin() + static_cast<std::ptrdiff_t>(l), h.U.end());
  const std::size_t nb = b.U.size() - static_cast<std::size_t>(p) - 1;
  b.P.assign(h.P.end() - static_cast<std::ptrdiff_t>(nb), h.P.end());
  return {LIBGEOM_FROM_HOM(a, is_rational()), LIBGEOM_FROM_HOM(b, is_rational())};
}

BSplineCurve BSplineCurve::reparametrize(double a, double b) const {
  if (!(a < b) || !std::isfinite(a) || !std::isfinite(b))
    fail(ErrorCode::InvalidArgument, "BSplineCurve::reparametrize: need finite a < b (a={}, b={})", a, b);
  const Interval d = domain();
  std::vector<double> U(knots_.size());
  const double s = (b - a) / (d.hi - d.lo);
  for (std::size_t i = 0; i < U.size(); ++i) U[i] = a + (knots_[i] - d.lo) * s;
  U[static_cast<std::size_t>(degree_)] = a;
  U[points_.size()] = b;
  for (std::size_t i = 0; i < U.size(); ++i) {
    if (knots_[i] == d.lo) U[i] = a;
    if (knots_[i] == d.hi) U[i] = b;
  }
  return BSplineCurve(Unchecked{}, points_, std::move(U), degree_, weights_, periodic_);
}

BSplineCurve BSplineCurve::reverse() const {
  const Interval d = domain();
  std::vector<double> U(knots_.size());
  for (std::size_t i = 0; i < U.size(); ++i) U[i] = d.lo + d.hi - knots_[knots_.size() - 1 - i];
  std::vector<vec3> P(points_.rbegin(), points_.rend());
  std::vector<double> W(weights_.rbegin(), weights_.rend());
  return BSplineCurve(Unchecked{}, std::move(P), std::move(U), degree_, std::move(W), periodic_);
}

BSplineCurve BSplineCurve::transform(const mat4& m) const {
  std::vector<vec3> P(points_.size());
  for (std::size_t i = 0; i < P.size(); ++i) P[i] = vec3(m * vec4(points_[i], 1.0));
  detail::check_finite_points(P, "BSplineCurve::transform", "control_points");
  return BSplineCurve(Unchecked{}, std::move(P), knots_, degree_, weights_, periodic_);
}

BSplineCurve BSplineCurve::derivative_curve() const {
  if (is_rational())
    fail(ErrorCode::Unsupported,
         "BSplineCurve::derivative_curve: the derivative of a rational curve is not a B-spline of "
         "degree p-1 (use derivatives())");
  if (degree_ < 2)
    fail(ErrorCode::Unsupported, "BSplineCurve::derivative_curve: needs degree >= 2 (degree={})", degree_);
  const int p = degree_;
  std::vector<vec3> Q(points_.size() - 1);
  for (std::size_t i = 0; i < Q.size(); ++i) {
    const double den = knots_[i + static_cast<std::size_t>(p) + 1] - knots_[i + 1];
    Q[i] = den > 0.0 ? (p / den) * (points_[i + 1] - points_[i]) : vec3(0.0);
  }
  std::vector<double> U(knots_.begin() + 1, knots_.end() - 1);
  return BSplineCurve(std::move(Q), std::move(U), p - 1);
}

// ---- geometry queries -----------------------------------------------------

namespace {
// Non-empty spans of the domain, in order (one per Bezier segment).
std::vector<Interval> spans(const std::vector<double>& U, Interval d) {
  std::vector<Interval> s;
  for (std::size_t i = 0; i + 1 < U.size(); ++i)
    if (U[i] >= d.lo && U[i + 1] <= d.hi && U[i] < U[i + 1]) s.emplace_back(U[i], U[i + 1]);
  return s;
}
}  // namespace

double BSplineCurve::length(double tol) const { return length(domain().lo, domain().hi, tol); }

double BSplineCurve::length(double a, double b, double tol) const {
  const Interval d = domain();
  if (!(a >= d.lo && a <= b && b <= d.hi))
    fail(ErrorCode::DomainError, "BSplineCurve::length: need {} <= a <= b <= {} (a={}, b={})", d.lo, d.hi, a, b);
  if (!(tol > 0.0)) fail(ErrorCode::InvalidArgument, "BSplineCurve::length: tol must be > 0 (tol={})", tol);
  const auto sp = spans(knots_, d);
  double total = 0.0;
  const double per = tol / static_cast<double>(sp.size());
  for (const Interval& s : sp) {
    const double lo = std::max(a, s.lo), hi = std::min(b, s.hi);
    if (!(hi > lo)) continue;
    // Evaluate inside the span: the midpoint's span is the right one.
    total += detail::integrate([this](double t) { return glm::length(derivatives(t, 1)[1]); }, lo, hi, per);
  }
  return total;
}

CurvePoint BSplineCurve::closest_point(const vec3& p) const {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
    throw Error(ErrorCode::InvalidArgument, "BSplineCurve::closest_point: the point must be finite");
  const auto segs = to_bezier();
  const auto sp = spans(knots_, domain());
  CurvePoint best{0.0, vec3(0.0), std::numeric_limits<double>::infinity()};
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const CurvePoint c = segs[i].closest_point(p);
    if (c.distance < best.distance) best = {sp[i].lo + c.t * (sp[i].hi - sp[i].lo), c.point, c.distance};
  }
  // Final Newton on the curve itself (the segment parameters map linearly).
  auto derivs = [this](double t) {
    const auto v = derivatives(t, 2);
    return detail::CurveDerivs{v[0], v[1], v[2]};
  };
  const double t = detail::newton_closest(derivs, p, domain().lo, domain().hi, best.t);
  const vec3 q = evaluate(t);
  if (glm::length(q - p) <= best.distance) best = {t, q, glm::length(q - p)};
  return best;
}

Box3 BSplineCurve::bounding_box() const {
  Box3 b;
  for (const auto& s : to_bezier()) b.expand(s.bounding_box());
  return b;
}

Polyline BSplineCurve::polyline(double tolerance) const {
  if (!(tolerance > 0.0))
    fail(ErrorCode::InvalidArgument, "BSplineCurve::polyline: tolerance must be > 0 (tolerance={})", tolerance);
  detail::check_polyline_tolerance(bounding_box(), tolerance, "BSplineCurve::polyline");
  const auto segs = to_bezier();
  const auto sp = spans(knots_, domain());
  Polyline out;
  out.points.push_back(segs.front().control_points().front());
  out.params.push_back(domain().lo);
  for (std::size_t i = 0; i < segs.size(); ++i) detail::append_polyline(segs[i], sp[i].lo, sp[i].hi, tolerance, out);
  return out;
}

namespace {
template <class F>
std::vector<CurveHit> hits_over_segments(const BSplineCurve& c, F&& seg_hits) {
  const auto segs = c.to_bezier();
  const auto sp = spans(c.knots(), c.domain());
  std::vector<CurveHit> out;
  const double eps = 1e-12 * (c.domain().hi - c.domain().lo);
  for (std::size_t i = 0; i < segs.size(); ++i)
    for (const CurveHit& h : seg_hits(segs[i])) {
      const double t = sp[i].lo + h.t * (sp[i].hi - sp[i].lo);
      if (!out.empty() && t - out.back().t <= eps) continue;  // shared segment end
      out.push_back({t, h.point});
    }
  if (c.is_periodic() && out.size() > 1 && out.back().t >= c.domain().hi - eps && out.front().t <= c.domain().lo + eps)
    out.pop_back();  // the seam of a closed curve counts once
  return out;
}
}  // namespace

std::vector<CurveHit> BSplineCurve::intersect_plane(const vec3& origin, const vec3& normal) const {
  if (!(glm::length(normal) > 0.0) || !std::isfinite(glm::length(normal)))
    fail(ErrorCode::InvalidArgument, "BSplineCurve::intersect_plane: normal must be non-zero and finite (normal={})",
         detail::vstr(normal));
  return hits_over_segments(*this, [&](const BezierCurve& b) { return b.intersect_plane(origin, normal); });
}

std::vector<CurveHit> BSplineCurve::intersect_line(const vec2& origin, const vec2& direction) const {
  if (!(glm::length(direction) > 0.0))
    fail(ErrorCode::InvalidArgument, "BSplineCurve::intersect_line: direction must be non-zero (direction=({}, {}))",
         direction.x, direction.y);
  return hits_over_segments(*this, [&](const BezierCurve& b) { return b.intersect_line(origin, direction); });
}

}  // namespace geom
