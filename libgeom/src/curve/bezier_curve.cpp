#include <geom/curve/bezier_curve.hpp>
#include <geom/core/error.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "curve_impl.hpp"

namespace geom {
namespace {

using detail::fail;

std::vector<vec4> homogeneous(const std::vector<vec3>& p, const std::vector<double>& w) {
  std::vector<vec4> h(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double wi = w.empty() ? 1.0 : w[i];
    h[i] = vec4(p[i] * wi, wi);
  }
  return h;
}

BezierCurve from_homogeneous(const std::vector<vec4>& h, bool rational) {
  std::vector<vec3> p(h.size());
  std::vector<double> w;
  if (rational) w.resize(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    p[i] = vec3(h[i]) / h[i].w;
    if (rational) w[i] = h[i].w;
  }
  return BezierCurve(std::move(p), std::move(w));
}

void check_t(double t, const char* who) {
  if (!(t >= 0.0 && t <= 1.0)) fail(ErrorCode::DomainError, "{}: t={} outside the domain [0, 1]", who, t);
}

// de Casteljau on a small fixed number of points (compile-time N) or any.
template <int N, class V>
inline V casteljau_fixed(const V* p, double t) {
  std::array<V, N> b;
  for (int i = 0; i < N; ++i) b[static_cast<std::size_t>(i)] = p[i];
  const double s = 1.0 - t;
  for (int r = 1; r < N; ++r)
    for (int i = 0; i < N - r; ++i)
      b[static_cast<std::size_t>(i)] = s * b[static_cast<std::size_t>(i)] + t * b[static_cast<std::size_t>(i) + 1];
  return b[0];
}

template <class V>
inline V casteljau_dyn(const V* p, std::size_t n, double t, V* b) {
  std::copy(p, p + n, b);
  const double s = 1.0 - t;
  for (std::size_t r = 1; r < n; ++r)
    for (std::size_t i = 0; i + r < n; ++i) b[i] = s * b[i] + t * b[i + 1];
  return b[0];
}

template <class V, class Out>
void eval_batch(const std::vector<V>& p, const double* ts, std::size_t count, Out&& store) {
  const std::size_t n = p.size();
  auto check = [](double t) { check_t(t, "BezierCurve::evaluate"); };
#define LIBGEOM_BEZ_CASE(K)                                          \
  case K:                                                            \
    for (std::size_t i = 0; i < count; ++i) {                        \
      const double t = ts[i];                                        \
      if (!(t >= 0.0 && t <= 1.0)) check(t);                         \
      store(i, casteljau_fixed<K>(p.data(), t));                     \
    }                                                                \
    return;
  switch (n) {
    LIBGEOM_BEZ_CASE(1)
    LIBGEOM_BEZ_CASE(2)
    LIBGEOM_BEZ_CASE(3)
    LIBGEOM_BEZ_CASE(4)
    LIBGEOM_BEZ_CASE(5)
    LIBGEOM_BEZ_CASE(6)
    LIBGEOM_BEZ_CASE(7)
    LIBGEOM_BEZ_CASE(8)
    default: {
      std::vector<V> b(n);
      for (std::size_t i = 0; i < count; ++i) {
        const double t = ts[i];
        if (!(t >= 0.0 && t <= 1.0)) check(t);
        store(i, casteljau_dyn(p.data(), n, t, b.data()));
      }
    }
  }
#undef LIBGEOM_BEZ_CASE
}

double binom(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

}  // namespace

BezierCurve::BezierCurve(std::vector<vec3> control_points, std::vector<double> weights)
    : points_(std::move(control_points)), weights_(std::move(weights)) {
  if (points_.empty())
    fail(ErrorCode::InvalidArgument, "BezierCurve: need at least 1 control point (got 0)");
  detail::check_finite_points(points_, "BezierCurve", "control_points");
  detail::check_weights(weights_, points_.size(), "BezierCurve");
}

vec3 BezierCurve::evaluate(double t) const {
  check_t(t, "BezierCurve::evaluate");
  const auto h = homogeneous(points_, weights_);
  std::vector<vec4> b(h.size());
  const vec4 r = casteljau_dyn(h.data(), h.size(), t, b.data());
  return vec3(r) / r.w;
}

void BezierCurve::evaluate(std::span<const double> ts, std::span<vec3> out, Threads threads) const {
  if (ts.size() != out.size())
    fail(ErrorCode::InvalidArgument,
         "BezierCurve::evaluate: out.size() must equal ts.size() (ts={}, out={})", ts.size(), out.size());
  if (!is_rational()) {
    detail::for_chunks(ts.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
      eval_batch(points_, ts.data() + b, e - b, [&](std::size_t i, const vec3& v) { out[b + i] = v; });
    });
  } else {
    const auto h = homogeneous(points_, weights_);
    detail::for_chunks(ts.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
      eval_batch(h, ts.data() + b, e - b,
                 [&](std::size_t i, const vec4& v) { out[b + i] = vec3(v) / v.w; });
    });
  }
}

namespace {
// Homogeneous derivatives A^(j)(t), j = 0..k, of the Bezier with points h.
void hom_derivs(const std::vector<vec4>& h, double t, int k, std::vector<vec4>& A,
                std::vector<vec4>& diff, std::vector<vec4>& buf) {
  const int n = static_cast<int>(h.size()) - 1;
  A.assign(static_cast<std::size_t>(k + 1), vec4(0.0));
  diff = h;
  buf.resize(h.size());
  double factor = 1.0;  // n (n-1) ... (n-j+1)
  for (int j = 0; j <= std::min(k, n); ++j) {
    const std::size_t m = static_cast<std::size_t>(n - j + 1);
    A[static_cast<std::size_t>(j)] = factor * casteljau_dyn(diff.data(), m, t, buf.data());
    for (std::size_t i = 0; i + 1 < m; ++i) diff[i] = diff[i + 1] - diff[i];
    factor *= (n - j);
  }
}

// Quotient rule (NURBS Book A4.2): C^(k) from homogeneous derivatives.
void rational_derivs(const std::vector<vec4>& A, std::vector<vec3>& C) {
  const std::size_t k = A.size() - 1;
  C.resize(k + 1);
  for (std::size_t j = 0; j <= k; ++j) {
    vec3 v = vec3(A[j]);
    for (std::size_t i = 1; i <= j; ++i)
      v -= binom(static_cast<int>(j), static_cast<int>(i)) * A[i].w * C[j - i];
    C[j] = v / A[0].w;
  }
}
}  // namespace

std::vector<vec3> BezierCurve::derivatives(double t, int k) const {
  check_t(t, "BezierCurve::derivatives");
  detail::check_derivative_order(k, "BezierCurve::derivatives");
  std::vector<vec4> A, diff, buf;
  hom_derivs(homogeneous(points_, weights_), t, k, A, diff, buf);
  std::vector<vec3> C;
  rational_derivs(A, C);
  return C;
}

void BezierCurve::derivatives(std::span<const double> ts, int k, std::span<vec3> out,
                              Threads threads) const {
  detail::check_derivative_order(k, "BezierCurve::derivatives");
  const std::size_t w = static_cast<std::size_t>(k) + 1;
  if (out.size() != ts.size() * w)
    fail(ErrorCode::InvalidArgument,
         "BezierCurve::derivatives: out.size() must equal ts.size()*(order+1) (ts={}, order={}, out={})",
         ts.size(), k, out.size());
  const auto h = homogeneous(points_, weights_);
  detail::for_chunks(ts.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
    std::vector<vec4> A, diff, buf;
    std::vector<vec3> C;
    for (std::size_t i = b; i < e; ++i) {
      check_t(ts[i], "BezierCurve::derivatives");
      hom_derivs(h, ts[i], k, A, diff, buf);
      rational_derivs(A, C);
      std::copy(C.begin(), C.end(), out.begin() + static_cast<std::ptrdiff_t>(i * w));
    }
  });
}

DeCasteljauArray BezierCurve::de_casteljau(double t) const {
  check_t(t, "BezierCurve::de_casteljau");
  auto level = homogeneous(points_, weights_);
  DeCasteljauArray arr;
  while (!level.empty()) {
    std::vector<vec3> p(level.size());
    std::vector<double> w(level.size());
    for (std::size_t i = 0; i < level.size(); ++i) {
      p[i] = vec3(level[i]) / level[i].w;
      w[i] = level[i].w;
    }
    arr.points.push_back(std::move(p));
    if (is_rational()) arr.weights.push_back(std::move(w));
    for (std::size_t i = 0; i + 1 < level.size(); ++i) level[i] = (1 - t) * level[i] + t * level[i + 1];
    level.pop_back();
  }
  return arr;
}

vec3 BezierCurve::tangent(double t) const {
  const auto d = derivatives(t, 1);
  const double l = glm::length(d[1]);
  return l > 0.0 ? d[1] / l : vec3(0.0);
}

double BezierCurve::curvature(double t) const {
  const auto d = derivatives(t, 2);
  const double l = glm::length(d[1]);
  return l > 0.0 ? glm::length(glm::cross(d[1], d[2])) / (l * l * l) : 0.0;
}

double BezierCurve::torsion(double t) const {
  const auto d = derivatives(t, 3);
  const vec3 c = glm::cross(d[1], d[2]);
  const double c2 = glm::dot(c, c);
  return c2 > 0.0 ? glm::dot(c, d[3]) / c2 : 0.0;
}

std::pair<BezierCurve, BezierCurve> BezierCurve::subdivide(double t) const {
  if (!(t > 0.0 && t < 1.0))
    fail(ErrorCode::DomainError, "BezierCurve::subdivide: t must satisfy 0 < t < 1 (t={})", t);
  auto level = homogeneous(points_, weights_);
  const std::size_t n = level.size();
  std::vector<vec4> l(n), r(n);
  l[0] = level[0];
  r[n - 1] = level[n - 1];
  for (std::size_t k = 1; k < n; ++k) {
    for (std::size_t i = 0; i + k < n; ++i) level[i] = (1 - t) * level[i] + t * level[i + 1];
    l[k] = level[0];
    r[n - 1 - k] = level[n - 1 - k];
  }
  return {from_homogeneous(l, is_rational()), from_homogeneous(r, is_rational())};
}

BezierCurve BezierCurve::segment(double a, double b) const {
  if (!(a >= 0.0 && a < b && b <= 1.0))
    fail(ErrorCode::DomainError, "BezierCurve::segment: need 0 <= a < b <= 1 (a={}, b={})", a, b);
  BezierCurve c = *this;
  if (a > 0.0) c = c.subdivide(a).second;
  const double s = (b - a) / (1.0 - a);
  if (s < 1.0) c = c.subdivide(s).first;
  return c;
}

std::vector<BezierCurve> BezierCurve::split(int pieces) const {
  if (pieces < 1) fail(ErrorCode::InvalidArgument, "BezierCurve::split: pieces must be >= 1 (pieces={})", pieces);
  if (pieces > detail::kMaxPieces)
    fail(ErrorCode::InvalidArgument, "BezierCurve::split: pieces must be at most {} (pieces={})", detail::kMaxPieces,
         pieces);
  std::vector<BezierCurve> out;
  BezierCurve rest = *this;
  for (int i = 0; i < pieces - 1; ++i) {
    auto [l, r] = rest.subdivide(1.0 / (pieces - i));
    out.push_back(std::move(l));
    rest = std::move(r);
  }
  out.push_back(std::move(rest));
  return out;
}

BezierCurve BezierCurve::derivative_curve() const {
  if (is_rational())
    fail(ErrorCode::Unsupported,
         "BezierCurve::derivative_curve: the derivative of a rational curve is not a Bezier "
         "curve of degree n-1 (use derivatives())");
  if (degree() < 1)
    fail(ErrorCode::Unsupported, "BezierCurve::derivative_curve: needs degree >= 1 (degree=0)");
  std::vector<vec3> d(points_.size() - 1);
  for (std::size_t i = 0; i < d.size(); ++i) d[i] = static_cast<double>(degree()) * (points_[i + 1] - points_[i]);
  return BezierCurve(std::move(d));
}

BezierCurve BezierCurve::elevate_degree(int times) const {
  if (times < 0) fail(ErrorCode::InvalidArgument, "BezierCurve::elevate_degree: times must be >= 0 (times={})", times);
  if (times > detail::kMaxElevatedDegree - degree())
    fail(ErrorCode::InvalidArgument, "BezierCurve::elevate_degree: the degree would be {}, more than {}",
         static_cast<long long>(degree()) + times, detail::kMaxElevatedDegree);
  auto h = homogeneous(points_, weights_);
  for (int k = 0; k < times; ++k) {
    const std::size_t n = h.size() - 1;  // degree
    std::vector<vec4> q(n + 2);
    q[0] = h[0];
    q[n + 1] = h[n];
    for (std::size_t i = 1; i <= n; ++i) {
      const double a = static_cast<double>(i) / static_cast<double>(n + 1);
      q[i] = a * h[i - 1] + (1 - a) * h[i];
    }
    h = std::move(q);
  }
  return from_homogeneous(h, is_rational());
}

BezierCurve BezierCurve::reverse() const {
  std::vector<vec3> p(points_.rbegin(), points_.rend());
  std::vector<double> w(weights_.rbegin(), weights_.rend());
  return BezierCurve(std::move(p), std::move(w));
}

BezierCurve BezierCurve::transform(const mat4& m) const {
  std::vector<vec3> p(points_.size());
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = vec3(m * vec4(points_[i], 1.0));
  return BezierCurve(std::move(p), weights_);
}

Box3 BezierCurve::bounding_box() const {
  Box3 box;
  box.expand(points_.front()).expand(points_.back());
  const int n = degree();
  if (n < 2) return box;
  const auto h = homogeneous(points_, weights_);
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> X(h.size()), W(h.size());
    for (std::size_t i = 0; i < h.size(); ++i) {
      X[i] = h[i][axis];
      W[i] = h[i].w;
    }
    std::vector<double> dX(static_cast<std::size_t>(n)), dW(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < dX.size(); ++i) {
      dX[i] = n * (X[i + 1] - X[i]);
      dW[i] = n * (W[i + 1] - W[i]);
    }
    std::vector<double> num;
    if (!is_rational()) {
      num = dX;
    } else {
      // (X/W)' = (X'W - XW') / W²: the numerator is a Bernstein polynomial.
      num = detail::bernstein_product(dX, W);
      const auto b = detail::bernstein_product(X, dW);
      for (std::size_t i = 0; i < num.size(); ++i) num[i] -= b[i];
    }
    for (double t : detail::bernstein_roots(num)) box.expand(evaluate(t));
  }
  return box;
}

std::vector<CurveHit> BezierCurve::intersect_plane(const vec3& origin, const vec3& normal) const {
  const double len = glm::length(normal);
  if (!(len > 0.0) || !std::isfinite(len))
    fail(ErrorCode::InvalidArgument, "BezierCurve::intersect_plane: normal must be non-zero and finite (normal={})",
         detail::vstr(normal));
  const vec3 nn = normal / len;
  std::vector<double> c(points_.size());
  for (std::size_t i = 0; i < c.size(); ++i)
    c[i] = (weights_.empty() ? 1.0 : weights_[i]) * glm::dot(points_[i] - origin, nn);
  std::vector<CurveHit> hits;
  for (double t : detail::bernstein_roots(std::move(c))) hits.push_back({t, evaluate(t)});
  return hits;
}

std::vector<CurveHit> BezierCurve::intersect_line(const vec2& origin, const vec2& direction) const {
  if (!(glm::length(direction) > 0.0))
    fail(ErrorCode::InvalidArgument, "BezierCurve::intersect_line: direction must be non-zero (direction=({}, {}))",
         direction.x, direction.y);
  std::vector<double> c(points_.size());
  const vec2 nn = glm::normalize(vec2(-direction.y, direction.x));
  for (std::size_t i = 0; i < c.size(); ++i)
    c[i] = (weights_.empty() ? 1.0 : weights_[i]) * glm::dot(vec2(points_[i]) - origin, nn);
  std::vector<CurveHit> hits;
  for (double t : detail::bernstein_roots(std::move(c))) hits.push_back({t, evaluate(t)});
  return hits;
}

CurvePoint BezierCurve::closest_point(const vec3& p) const {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
    throw Error(ErrorCode::InvalidArgument, "BezierCurve::closest_point: the point must be finite");
  // Seeds: local minima of the distance over a sampling fine enough for the
  // degree (and the ends), each polished by Newton.
  const int samples = 8 * (degree() + 1);
  std::vector<double> d(static_cast<std::size_t>(samples + 1));
  for (int i = 0; i <= samples; ++i)
    d[static_cast<std::size_t>(i)] = glm::length(evaluate(static_cast<double>(i) / samples) - p);
  auto derivs = [this](double t) {
    const auto v = derivatives(t, 2);
    return detail::CurveDerivs{v[0], v[1], v[2]};
  };
  CurvePoint best{0.0, points_.front(), glm::length(points_.front() - p)};
  auto consider = [&](double t) {
    const vec3 q = evaluate(t);
    const double dist = glm::length(q - p);
    if (dist < best.distance) best = {t, q, dist};
  };
  consider(1.0);
  for (int i = 0; i <= samples; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const bool lmin = (i == 0 || d[k] <= d[k - 1]) && (i == samples || d[k] <= d[k + 1]);
    if (lmin) consider(detail::newton_closest(derivs, p, 0.0, 1.0, static_cast<double>(i) / samples));
  }
  return best;
}

double BezierCurve::length(double a, double b, double tol) const {
  if (!(a >= 0.0 && a <= b && b <= 1.0))
    fail(ErrorCode::DomainError, "BezierCurve::length: need 0 <= a <= b <= 1 (a={}, b={})", a, b);
  if (!(tol > 0.0)) fail(ErrorCode::InvalidArgument, "BezierCurve::length: tol must be > 0 (tol={})", tol);
  const auto h = homogeneous(points_, weights_);
  std::vector<vec4> A, diff, buf;
  std::vector<vec3> C;
  return detail::integrate(
      [&](double t) {
        hom_derivs(h, t, 1, A, diff, buf);
        rational_derivs(A, C);
        return glm::length(C[1]);
      },
      a, b, tol);
}

namespace {
void flatten(const BezierCurve& c, double a, double b, double tol, int depth, Polyline& out) {
  const auto& p = c.control_points();
  const vec3 p0 = p.front(), p1 = p.back();
  const vec3 d = p1 - p0;
  const double l2 = glm::dot(d, d);
  double err = 0.0;
  for (const vec3& q : p) {
    const vec3 r = q - p0;
    const double s = l2 > 0.0 ? std::clamp(glm::dot(r, d) / l2, 0.0, 1.0) : 0.0;
    err = std::max(err, glm::length(r - s * d));
  }
  if ((err <= tol && depth >= 1) || depth > 40) {
    out.points.push_back(p1);
    out.params.push_back(b);
    return;
  }
  auto [l, r] = c.subdivide(0.5);
  const double m = 0.5 * (a + b);
  flatten(l, a, m, tol, depth + 1, out);
  flatten(r, m, b, tol, depth + 1, out);
}
}  // namespace

namespace detail {
void check_polyline_tolerance(const Box3& box, double tolerance, const char* who) {
  // Below ~1e-12 of the curve's size the chord errors are rounding, and the
  // flattening would run to its depth limit (2^40 points) instead.
  const double size = box.is_empty() ? 0.0 : glm::length(box.max - box.min);
  if (tolerance < kMinRelativeTolerance * size)
    fail(ErrorCode::InvalidArgument,
         "{}: tolerance {} is below what double precision resolves on a curve of size {} (at least {} of it)", who,
         tolerance, size, kMinRelativeTolerance);
}

void check_derivative_order(int order, const char* who) {
  if (order < 0 || order > kMaxDerivativeOrder)
    fail(ErrorCode::InvalidArgument, "{}: order must be in [0, {}] (order={})", who, kMaxDerivativeOrder, order);
}

// Appends the flattening of c over [a, b] (without its first point).
void append_polyline(const BezierCurve& c, double a, double b, double tol, Polyline& out) {
  flatten(c, a, b, tol, 0, out);
}
}  // namespace detail

Polyline BezierCurve::polyline(double tolerance) const {
  if (!(tolerance > 0.0))
    fail(ErrorCode::InvalidArgument, "BezierCurve::polyline: tolerance must be > 0 (tolerance={})", tolerance);
  detail::check_polyline_tolerance(bounding_box(), tolerance, "BezierCurve::polyline");
  Polyline out;
  out.points.push_back(points_.front());
  out.params.push_back(0.0);
  flatten(*this, 0.0, 1.0, tolerance, 0, out);
  return out;
}

}  // namespace geom
