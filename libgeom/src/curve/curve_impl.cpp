#include "curve_impl.hpp"

#include <algorithm>
#include <array>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace geom::detail {

void check_finite_points(std::span<const vec3> pts, const char* who, const char* what) {
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (!std::isfinite(pts[i].x) || !std::isfinite(pts[i].y) || !std::isfinite(pts[i].z))
      fail(ErrorCode::InvalidArgument, "{}: {} must be finite ({}[{}]={})", who, what, what, i,
           vstr(pts[i]));
}

void check_finite_values(std::span<const double> v, const char* who, const char* what) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      fail(ErrorCode::InvalidArgument, "{}: {} must be finite ({}[{}]={})", who, what, what, i, v[i]);
}

void check_weights(std::span<const double> w, std::size_t n, const char* who) {
  if (w.empty()) return;
  if (w.size() != n)
    fail(ErrorCode::InvalidArgument,
         "{}: need one weight per control point (control points={}, weights={})", who, n, w.size());
  for (std::size_t i = 0; i < w.size(); ++i)
    if (!(w[i] > 0.0) || !std::isfinite(w[i]))
      fail(ErrorCode::InvalidArgument, "{}: weights must be positive and finite (weights[{}]={})",
           who, i, w[i]);
}

namespace {

double bern_eval(const std::vector<double>& c, double t) {
  // de Casteljau in place on a copy; degree is small.
  std::array<double, 64> buf{};
  std::vector<double> heap;
  double* b = buf.data();
  if (c.size() > buf.size()) {
    heap = c;
    b = heap.data();
  } else {
    std::copy(c.begin(), c.end(), b);
  }
  const std::size_t n = c.size();
  for (std::size_t r = 1; r < n; ++r)
    for (std::size_t i = 0; i + r < n; ++i) b[i] = (1 - t) * b[i] + t * b[i + 1];
  return b[0];
}

void bern_split(const std::vector<double>& c, std::vector<double>& l, std::vector<double>& r) {
  const std::size_t n = c.size();
  std::vector<double> b = c;
  l.resize(n);
  r.resize(n);
  l[0] = b[0];
  r[n - 1] = b[n - 1];
  for (std::size_t k = 1; k < n; ++k) {
    for (std::size_t i = 0; i + k < n; ++i) b[i] = 0.5 * (b[i] + b[i + 1]);
    l[k] = b[0];
    r[n - 1 - k] = b[n - 1 - k];
  }
}

// Derivative coefficients (degree n-1) of a Bernstein polynomial on [0,1].
std::vector<double> bern_deriv(const std::vector<double>& c) {
  const std::size_t n = c.size() - 1;
  std::vector<double> d(n > 0 ? n : 1, 0.0);
  for (std::size_t i = 0; i < n; ++i) d[i] = static_cast<double>(n) * (c[i + 1] - c[i]);
  return d;
}

int sign_changes(const std::vector<double>& c) {
  int s = 0, prev = 0;
  for (double v : c) {
    const int sg = v > 0 ? 1 : (v < 0 ? -1 : 0);
    if (sg == 0) continue;
    if (prev != 0 && sg != prev) ++s;
    prev = sg;
  }
  return s;
}

struct RootCtx {
  const std::vector<double>* orig;
  std::vector<double> deriv;
  double ftol;
  std::vector<double>* out;
};

// Safeguarded Newton/bisection for a bracketed simple root of the original
// polynomial on [a, b] (global parameters).
double polish_bracketed(const RootCtx& ctx, double a, double b) {
  double fa = bern_eval(*ctx.orig, a);
  double t = 0.5 * (a + b);
  for (int it = 0; it < 100; ++it) {
    const double f = bern_eval(*ctx.orig, t);
    if (f == 0.0) return t;
    if ((f < 0) == (fa < 0)) {
      a = t;
      fa = f;
    } else {
      b = t;
    }
    const double df = bern_eval(ctx.deriv, t);
    double tn = df != 0.0 ? t - f / df : 0.5 * (a + b);
    if (!(tn > a && tn < b)) tn = 0.5 * (a + b);
    if (std::fabs(tn - t) <= 1e-16 * std::max(1.0, std::fabs(t)) || b - a < 1e-17) return tn;
    t = tn;
  }
  return t;
}

void roots_rec(const RootCtx& ctx, const std::vector<double>& c, double a, double b, int depth) {
  const auto [mn, mx] = std::minmax_element(c.begin(), c.end());
  if (*mn > 0.0 || *mx < 0.0) return;  // convex hull misses zero
  const double fa = c.front(), fb = c.back();
  if (fa == 0.0) ctx.out->push_back(a);
  if (fb == 0.0) ctx.out->push_back(b);
  if (sign_changes(c) == 1 && fa != 0.0 && fb != 0.0 && (fa < 0) != (fb < 0)) {
    // Exactly one simple root inside (variation diminishing).
    ctx.out->push_back(polish_bracketed(ctx, a, b));
    return;
  }
  if (b - a < 1e-10 || depth > 60) {
    // Tangency (or a cluster): take the extremum of |f| near the middle.
    double t = 0.5 * (a + b);
    for (int it = 0; it < 30; ++it) {
      const double d1 = bern_eval(ctx.deriv, t);
      const double h = 1e-7 * (b - a) + 1e-12;
      const double d2 = (bern_eval(ctx.deriv, std::min(1.0, t + h)) -
                         bern_eval(ctx.deriv, std::max(0.0, t - h))) / (2 * h);
      if (d2 == 0.0) break;
      const double tn = std::clamp(t - d1 / d2, a, b);
      if (std::fabs(tn - t) < 1e-16) break;
      t = tn;
    }
    if (std::fabs(bern_eval(*ctx.orig, t)) <= ctx.ftol) ctx.out->push_back(t);
    return;
  }
  std::vector<double> l, r;
  bern_split(c, l, r);
  const double m = 0.5 * (a + b);
  roots_rec(ctx, l, a, m, depth + 1);
  roots_rec(ctx, r, m, b, depth + 1);
}

}  // namespace

std::vector<double> bernstein_roots(std::vector<double> c) {
  std::vector<double> out;
  if (c.empty()) return out;
  double scale = 0.0;
  for (double v : c) scale = std::max(scale, std::fabs(v));
  if (scale == 0.0) return out;  // identically zero: no isolated roots
  RootCtx ctx{&c, bern_deriv(c), 1e-12 * scale, &out};
  roots_rec(ctx, c, 0.0, 1.0, 0);
  std::sort(out.begin(), out.end());
  std::vector<double> merged;
  for (double t : out)
    if (merged.empty() || t - merged.back() > 1e-9) merged.push_back(t);
  return merged;
}

std::vector<double> bernstein_product(std::span<const double> f, std::span<const double> g) {
  const int m = static_cast<int>(f.size()) - 1, n = static_cast<int>(g.size()) - 1;
  auto binom = [](int N, int k) {
    double r = 1.0;
    for (int i = 1; i <= k; ++i) r = r * (N - k + i) / i;
    return r;
  };
  std::vector<double> h(static_cast<std::size_t>(m + n + 1), 0.0);
  for (int i = 0; i <= m; ++i)
    for (int j = 0; j <= n; ++j)
      h[static_cast<std::size_t>(i + j)] += binom(m, i) * binom(n, j) / binom(m + n, i + j) *
                                            f[static_cast<std::size_t>(i)] *
                                            g[static_cast<std::size_t>(j)];
  return h;
}

namespace {
// 15-point Gauss–Legendre nodes and weights on [-1, 1].
constexpr std::array<double, 8> kX = {0.0,
                                      0.2011940939974345223,
                                      0.3941513470775633699,
                                      0.5709721726085388475,
                                      0.7244177313601700475,
                                      0.8482065834104272162,
                                      0.9372733924007059043,
                                      0.9879925180204854285};
constexpr std::array<double, 8> kW = {0.2025782419255612729,
                                      0.1984314853271115765,
                                      0.1861610000155622110,
                                      0.1662692058169939336,
                                      0.1395706779261543144,
                                      0.1071592204671719350,
                                      0.0703660474881081247,
                                      0.0307532419961172684};

double gl15(const std::function<double(double)>& f, double a, double b) {
  const double h = 0.5 * (b - a), m = 0.5 * (a + b);
  double s = kW[0] * f(m);
  for (int i = 1; i < 8; ++i) s += kW[static_cast<std::size_t>(i)] *
                                   (f(m - h * kX[static_cast<std::size_t>(i)]) +
                                    f(m + h * kX[static_cast<std::size_t>(i)]));
  return s * h;
}

double integrate_rec(const std::function<double(double)>& f, double a, double b, double whole,
                     double tol, int depth) {
  const double m = 0.5 * (a + b);
  const double l = gl15(f, a, m), r = gl15(f, m, b);
  if (std::fabs(l + r - whole) <= tol || depth >= 40) return l + r;
  return integrate_rec(f, a, m, l, 0.5 * tol, depth + 1) +
         integrate_rec(f, m, b, r, 0.5 * tol, depth + 1);
}
}  // namespace

double integrate(const std::function<double(double)>& f, double a, double b, double tol) {
  if (!(b > a)) return 0.0;
  return integrate_rec(f, a, b, gl15(f, a, b), std::max(tol, 1e-16), 0);
}

void for_chunks(std::size_t n, bool parallel, const std::function<void(std::size_t, std::size_t)>& f) {
  constexpr std::size_t kChunk = 8192;
  if (!parallel || n < 4 * kChunk) {
    if (n) f(0, n);
    return;
  }
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kChunk),
                    [&](const tbb::blocked_range<std::size_t>& r) { f(r.begin(), r.end()); });
}

double newton_closest(const std::function<CurveDerivs(double)>& d, const vec3& p, double a, double b,
                      double seed) {
  double t = std::clamp(seed, a, b);
  for (int it = 0; it < 50; ++it) {
    const CurveDerivs c = d(t);
    const vec3 r = c.c - p;
    const double f = glm::dot(r, c.d1);
    const double df = glm::dot(c.d1, c.d1) + glm::dot(r, c.d2);
    if (df <= 0.0 || !std::isfinite(df)) break;
    const double tn = std::clamp(t - f / df, a, b);
    if (std::fabs(tn - t) <= 1e-16 * std::max(1.0, std::fabs(t))) {
      t = tn;
      break;
    }
    t = tn;
  }
  return t;
}

}  // namespace geom::detail
