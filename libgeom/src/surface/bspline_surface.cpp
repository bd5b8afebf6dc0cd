#include <geom/surface/bspline_surface.hpp>
#include <geom/core/error.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <queue>

#include <geom/curve/basis.hpp>

#include "../curve/curve_impl.hpp"

namespace geom {
namespace {

using detail::fail;
constexpr const char* kWho = "BSplineSurface";

void check_direction(const char* dir, int n, int p, const std::vector<double>& U) {
  if (p < 1) fail(ErrorCode::InvalidArgument, "{}: degree_{} must be >= 1 (degree_{}={})", kWho, dir, dir, p);
  if (n < p + 1)
    fail(ErrorCode::InvalidArgument, "{}: need at least degree_{}+1 control points along {} (degree_{}={}, points={})",
         kWho, dir, dir, dir, p, n);
  const std::size_t need = static_cast<std::size_t>(n + p + 1);
  if (U.size() != need)
    fail(ErrorCode::InvalidArgument, "{}: knots_{} count must equal points along {} + degree_{} + 1 (expected {}, got {})",
         kWho, dir, dir, dir, need, U.size());
  for (std::size_t i = 0; i < U.size(); ++i)
    if (!std::isfinite(U[i])) fail(ErrorCode::InvalidArgument, "{}: knots_{} must be finite (knots_{}[{}]={})", kWho, dir, dir, i, U[i]);
  for (std::size_t i = 0; i + 1 < U.size(); ++i)
    if (U[i] > U[i + 1])
      fail(ErrorCode::InvalidArgument, "{}: knots_{} must be non-decreasing (knots_{}[{}]={} > knots_{}[{}]={})", kWho, dir,
           dir, i, U[i], dir, i + 1, U[i + 1]);
  for (std::size_t i = 0; i < U.size();) {
    std::size_t j = i;
    while (j < U.size() && U[j] == U[i]) ++j;
    if (j - i > static_cast<std::size_t>(p) + 1)
      fail(ErrorCode::InvalidArgument,
           "{}: knots_{} multiplicity must not exceed degree_{}+1 (knot {} has multiplicity {}, degree_{}={})", kWho, dir,
           dir, U[i], j - i, dir, p);
    i = j;
  }
  if (!(U[static_cast<std::size_t>(p)] < U[static_cast<std::size_t>(n)]))
    fail(ErrorCode::InvalidArgument, "{}: the {} domain [{}, {}] must not be empty", kWho, dir, U[static_cast<std::size_t>(p)],
         U[static_cast<std::size_t>(n)]);
}

std::vector<double> clamped_knots(int n, int p) {
  std::vector<double> U(static_cast<std::size_t>(n + p + 1));
  for (int i = 0; i < static_cast<int>(U.size()); ++i)
    U[static_cast<std::size_t>(i)] = i <= p ? 0.0 : i >= n ? 1.0 : static_cast<double>(i - p) / (n - p);
  return U;
}

// Knots of a periodic direction with n distinct points (wrapped to n + p).
std::vector<double> periodic_knots(const char* dir, int n, int p, std::vector<double> br) {
  if (br.empty()) {
    br.resize(static_cast<std::size_t>(n + 1));
    for (int i = 0; i <= n; ++i) br[static_cast<std::size_t>(i)] = static_cast<double>(i) / n;
  }
  if (br.size() != static_cast<std::size_t>(n + 1))
    fail(ErrorCode::InvalidArgument, "{}: periodic knots_{} are the breakpoints of one period: need points along {} + 1 values (expected {}, got {})",
         kWho, dir, dir, n + 1, br.size());
  for (std::size_t i = 0; i + 1 < br.size(); ++i)
    if (!(br[i] < br[i + 1]))
      fail(ErrorCode::InvalidArgument, "{}: periodic knots_{} must be strictly increasing (knots_{}[{}]={} >= knots_{}[{}]={})", kWho,
           dir, dir, i, br[i], dir, i + 1, br[i + 1]);
  const double T = br.back() - br.front();
  std::vector<double> U(static_cast<std::size_t>(n + 2 * p + 1));
  for (int idx = 0; idx < static_cast<int>(U.size()); ++idx) {
    const int i = idx - p;
    U[static_cast<std::size_t>(idx)] = i < 0 ? br[static_cast<std::size_t>(i + n)] - T
                                     : i > n ? br[static_cast<std::size_t>(i - n)] + T
                                             : br[static_cast<std::size_t>(i)];
  }
  return U;
}

double binom(int n, int k) {
  double r = 1.0;
  for (int i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

std::vector<double> bezier_refinement(const std::vector<double>& U, int p, Interval d) {
  std::vector<double> X;
  for (std::size_t i = 0; i < U.size();) {
    std::size_t j = i;
    while (j < U.size() && U[j] == U[i]) ++j;
    if (U[i] > d.lo && U[i] < d.hi)
      for (std::size_t k = j - i; k < static_cast<std::size_t>(p); ++k) X.push_back(U[i]);
    i = j;
  }
  return X;
}

inline double wrap_param(double t, Interval d, bool periodic, const char* who, const char* name) {
  if (t >= d.lo && t <= d.hi) return t;
  if (periodic && std::isfinite(t)) {
    double r = std::fmod(t - d.lo, d.hi - d.lo);
    if (r < 0) r += d.hi - d.lo;
    return d.lo + r;
  }
  fail(ErrorCode::DomainError, "{}: {}={} outside the domain [{}, {}]", who, name, t, d.lo, d.hi);
}

}  // namespace

BSplineSurface::BSplineSurface(Unchecked, std::vector<vec3> grid, int nu, int nv, int pu, int pv, std::vector<double> ku,
                               std::vector<double> kv, std::vector<double> w, bool periodic_u, bool periodic_v)
    : grid_(std::move(grid)),
      ku_(std::move(ku)),
      kv_(std::move(kv)),
      w_(std::move(w)),
      nu_(nu),
      nv_(nv),
      pu_(pu),
      pv_(pv),
      periodic_u_(periodic_u),
      periodic_v_(periodic_v) {}

BSplineSurface::BSplineSurface(std::vector<vec3> grid, int rows_u, int cols_v, int degree_u, int degree_v,
                               std::vector<double> weights)
    : BSplineSurface(std::move(grid), rows_u, cols_v, Spec{degree_u, degree_v, {}, {}, std::move(weights), false, false}) {}

BSplineSurface::BSplineSurface(std::vector<vec3> grid, int rows_u, int cols_v, const Spec& spec)
    : grid_(std::move(grid)), w_(spec.weights), nu_(rows_u), nv_(cols_v), pu_(spec.degree_u), pv_(spec.degree_v) {
  if (rows_u < 1 || cols_v < 1 || grid_.size() != static_cast<std::size_t>(rows_u) * static_cast<std::size_t>(cols_v))
    fail(ErrorCode::InvalidArgument, "{}: the grid must have rows_u*cols_v points (rows_u={}, cols_v={}, points={})", kWho,
         rows_u, cols_v, grid_.size());
  detail::check_finite_points(grid_, kWho, "control_grid");
  detail::check_weights(w_, grid_.size(), kWho);
  if (pu_ < 1) fail(ErrorCode::InvalidArgument, "{}: degree_u must be >= 1 (degree_u={})", kWho, pu_);
  if (pv_ < 1) fail(ErrorCode::InvalidArgument, "{}: degree_v must be >= 1 (degree_v={})", kWho, pv_);
  if (spec.periodic_u) {
    if (nu_ < pu_ + 1)
      fail(ErrorCode::InvalidArgument, "{}: need at least degree_u+1 control points along u (degree_u={}, points={})", kWho,
           pu_, nu_);
    ku_ = periodic_knots("u", nu_, pu_, spec.knots_u);
    for (int i = 0; i < pu_; ++i)
      for (int j = 0; j < nv_; ++j) {
        grid_.push_back(grid_[static_cast<std::size_t>(i * nv_ + j)]);
        if (!w_.empty()) w_.push_back(w_[static_cast<std::size_t>(i * nv_ + j)]);
      }
    nu_ += pu_;
    periodic_u_ = true;
  } else {
    ku_ = spec.knots_u.empty() && nu_ >= pu_ + 1 ? clamped_knots(nu_, pu_) : spec.knots_u;
  }
  if (spec.periodic_v) {
    if (nv_ < pv_ + 1)
      fail(ErrorCode::InvalidArgument, "{}: need at least degree_v+1 control points along v (degree_v={}, points={})", kWho,
           pv_, nv_);
    kv_ = periodic_knots("v", nv_, pv_, spec.knots_v);
    std::vector<vec3> g;
    std::vector<double> w;
    for (int i = 0; i < nu_; ++i)
      for (int j = 0; j < nv_ + pv_; ++j) {
        const auto src = static_cast<std::size_t>(i * nv_ + (j % nv_));
        g.push_back(grid_[src]);
        if (!w_.empty()) w.push_back(w_[src]);
      }
    grid_ = std::move(g);
    w_ = std::move(w);
    nv_ += pv_;
    periodic_v_ = true;
  } else {
    kv_ = spec.knots_v.empty() && nv_ >= pv_ + 1 ? clamped_knots(nv_, pv_) : spec.knots_v;
  }
  check_direction("u", nu_, pu_, ku_);
  check_direction("v", nv_, pv_, kv_);
}

Interval BSplineSurface::domain_u() const noexcept {
  return {ku_[static_cast<std::size_t>(pu_)], ku_[static_cast<std::size_t>(nu_)]};
}
Interval BSplineSurface::domain_v() const noexcept {
  return {kv_[static_cast<std::size_t>(pv_)], kv_[static_cast<std::size_t>(nv_)]};
}
double BSplineSurface::wrap_u(double u) const { return wrap_param(u, domain_u(), periodic_u_, "BSplineSurface::evaluate", "u"); }
double BSplineSurface::wrap_v(double v) const { return wrap_param(v, domain_v(), periodic_v_, "BSplineSurface::evaluate", "v"); }

namespace {

struct Basis1 {
  int p;
  std::vector<double> N, left, right;
  int span = -1;
  explicit Basis1(int p_) : p(p_), N(static_cast<std::size_t>(p_ + 1)), left(N.size()), right(N.size()) {}
  void at(int n, const double* U, double u) {
    span = detail::find_span_hint(n, p, U, u, span < 0 ? p : span);
    detail::basis_unchecked(span, u, p, U, N.data(), left.data(), right.data());
  }
};

std::vector<vec4> hom_grid(const std::vector<vec3>& g, const std::vector<double>& w) {
  std::vector<vec4> h(g.size());
  for (std::size_t i = 0; i < g.size(); ++i) h[i] = vec4(g[i] * w[i], w[i]);
  return h;
}
inline vec3 proj(const vec3& v) { return v; }
inline vec3 proj(const vec4& v) { return vec3(v) / v.w; }

// O(1) span search for scattered parameters: buckets over the domain point
// to the span at their start; a short forward scan finishes.
struct SpanLookup {
  const double* U;
  int n, p;
  double a, scale;
  std::vector<int> first;
  SpanLookup(const std::vector<double>& knots, int n_, int p_) : U(knots.data()), n(n_), p(p_) {
    a = U[p];
    const double b = U[n];
    const int nb = 4 * (n - p) + 1;
    scale = nb / (b - a);
    first.resize(static_cast<std::size_t>(nb));
    for (int k = 0; k < nb; ++k) first[static_cast<std::size_t>(k)] = detail::find_span_unchecked(n, p, U, a + k / scale);
  }
  int find(double u) const {
    int k = static_cast<int>((u - a) * scale);
    k = std::clamp(k, 0, static_cast<int>(first.size()) - 1);
    int s = first[static_cast<std::size_t>(k)];
    while (s > p && U[s] > u) --s;  // rounding in the bucket index
    while (s < n - 1 && U[s + 1] <= u) ++s;
    return s;
  }
};

// Reciprocal knot differences of the Cox-de Boor triangle for every span
// (they depend on the span only), so the per-point basis has no division.
template <int P>
struct InvTable {
  static constexpr int T = P * (P + 1) / 2;
  std::vector<double> inv;  // span s: inv[s*T + j(j-1)/2 + r] = 1/(U[s+r+1] - U[s+1-j+r])
  InvTable(const double* U, int n) : inv(static_cast<std::size_t>(n) * T, 0.0) {
    for (int s = P; s < n; ++s) {
      if (!(U[s] < U[s + 1])) continue;  // empty span: never used
      for (int j = 1; j <= P; ++j)
        for (int r = 0; r < j; ++r)
          inv[static_cast<std::size_t>(s * T + j * (j - 1) / 2 + r)] = 1.0 / (U[s + r + 1] - U[s + 1 - j + r]);
    }
  }
  void basis(int span, double u, const double* U, double* N) const {
    const double* iv = inv.data() + static_cast<std::size_t>(span) * T;
    double left[P + 1], right[P + 1];
    N[0] = 1.0;
    for (int j = 1; j <= P; ++j) {
      left[j] = u - U[span + 1 - j];
      right[j] = U[span + j] - u;
      double saved = 0.0;
      for (int r = 0; r < j; ++r) {
        const double temp = N[r] * iv[j * (j - 1) / 2 + r];
        N[r] = saved + right[r + 1] * temp;
        saved = left[j - r] * temp;
      }
      N[j] = saved;
    }
  }
};

template <int PU, int PV, class V, class Wrap>
void scattered_fixed(const SpanLookup& lu, const SpanLookup& lv, const V* H, int nv, const double* us, const double* vs,
                     vec3* out, std::size_t count, Wrap&& wrap) {
  const InvTable<PU> tu(lu.U, lu.n);
  const InvTable<PV> tv(lv.U, lv.n);
  double Nu[PU + 1], Nv[PV + 1];
  for (std::size_t k = 0; k < count; ++k) {
    const auto [u, v] = wrap(us[k], vs[k]);
    const int su = lu.find(u), sv = lv.find(v);
    tu.basis(su, u, lu.U, Nu);
    tv.basis(sv, v, lv.U, Nv);
    const V* base = H + static_cast<std::ptrdiff_t>(su - PU) * nv + (sv - PV);
    V acc(0.0);
    for (int a = 0; a <= PU; ++a) {
      const V* row = base + static_cast<std::ptrdiff_t>(a) * nv;
      V r = Nv[0] * row[0];
      for (int b = 1; b <= PV; ++b) r += Nv[b] * row[b];
      acc += Nu[a] * r;
    }
    out[k] = proj(acc);
  }
}

}  // namespace

vec3 BSplineSurface::evaluate(double u, double v) const {
  u = wrap_u(u);
  v = wrap_v(v);
  Basis1 bu(pu_), bv(pv_);
  bu.at(nu_, ku_.data(), u);
  bv.at(nv_, kv_.data(), v);
  vec4 acc(0.0);
  for (int a = 0; a <= pu_; ++a) {
    vec4 row(0.0);
    const int i = bu.span - pu_ + a;
    for (int b = 0; b <= pv_; ++b) {
      const auto idx = static_cast<std::size_t>(i * nv_ + bv.span - pv_ + b);
      const double w = w_.empty() ? 1.0 : w_[idx];
      row += bv.N[static_cast<std::size_t>(b)] * vec4(grid_[idx] * w, w);
    }
    acc += bu.N[static_cast<std::size_t>(a)] * row;
  }
  return vec3(acc) / acc.w;
}

void BSplineSurface::evaluate(std::span<const double> us, std::span<const double> vs, std::span<vec3> out,
                              Threads threads) const {
  if (us.size() != vs.size() || out.size() != us.size())
    fail(ErrorCode::InvalidArgument, "BSplineSurface::evaluate: us, vs and out must have the same size (us={}, vs={}, out={})",
         us.size(), vs.size(), out.size());
  const SpanLookup lu(ku_, nu_, pu_), lv(kv_, nv_, pv_);
  auto wrap = [this](double u, double v) { return std::pair{wrap_u(u), wrap_v(v)}; };
  auto run = [&](const auto& H) {
    detail::for_chunks(us.size(), threads == Threads::Auto, [&](std::size_t b0, std::size_t e) {
      using V = std::decay_t<decltype(H[0])>;
      const double* pu = us.data() + b0;
      const double* pv = vs.data() + b0;
      vec3* o = out.data() + b0;
      const std::size_t cnt = e - b0;
#define LIBGEOM_SCAT(A, B) \
  if (pu_ == A && pv_ == B) return scattered_fixed<A, B>(lu, lv, H.data(), nv_, pu, pv, o, cnt, wrap);
      LIBGEOM_SCAT(3, 3) LIBGEOM_SCAT(2, 2) LIBGEOM_SCAT(1, 1) LIBGEOM_SCAT(3, 2) LIBGEOM_SCAT(2, 3)
      LIBGEOM_SCAT(3, 1) LIBGEOM_SCAT(1, 3) LIBGEOM_SCAT(2, 1) LIBGEOM_SCAT(1, 2)
#undef LIBGEOM_SCAT
      Basis1 bu(pu_), bv(pv_);
      for (std::size_t k = 0; k < cnt; ++k) {
        const auto [u, v] = wrap(pu[k], pv[k]);
        bu.span = lu.find(u);
        bv.span = lv.find(v);
        detail::basis_unchecked(bu.span, u, pu_, ku_.data(), bu.N.data(), bu.left.data(), bu.right.data());
        detail::basis_unchecked(bv.span, v, pv_, kv_.data(), bv.N.data(), bv.left.data(), bv.right.data());
        V acc(0.0);
        for (int a = 0; a <= pu_; ++a) {
          const V* row = H.data() + static_cast<std::size_t>((bu.span - pu_ + a) * nv_ + bv.span - pv_);
          V r = bv.N[0] * row[0];
          for (int b = 1; b <= pv_; ++b) r += bv.N[static_cast<std::size_t>(b)] * row[b];
          acc += bu.N[static_cast<std::size_t>(a)] * r;
        }
        o[k] = proj(acc);
      }
    });
  };
  if (is_rational()) run(hom_grid(grid_, w_));
  else run(grid_);
}

void BSplineSurface::evaluate_grid(std::span<const double> us, std::span<const double> vs, std::span<vec3> out,
                                   Threads threads) const {
  if (out.size() != us.size() * vs.size())
    fail(ErrorCode::InvalidArgument,
         "BSplineSurface::evaluate_grid: out.size() must equal us.size()*vs.size() (us={}, vs={}, out={})", us.size(),
         vs.size(), out.size());
  // Basis once per v.
  const auto wv = static_cast<std::size_t>(pv_ + 1);
  std::vector<int> sv(vs.size());
  std::vector<double> Nv(vs.size() * wv);
  {
    Basis1 bv(pv_);
    for (std::size_t j = 0; j < vs.size(); ++j) {
      bv.at(nv_, kv_.data(), wrap_v(vs[j]));
      sv[j] = bv.span - pv_;
      std::copy(bv.N.begin(), bv.N.end(), Nv.begin() + static_cast<std::ptrdiff_t>(j * wv));
    }
  }
  for (double u : us) (void)wrap_u(u);  // domain errors before any work
  auto run = [&](const auto& H) {
    using V = std::decay_t<decltype(H[0])>;
    const std::size_t grain = std::max<std::size_t>(1, 8192 / std::max<std::size_t>(1, vs.size()));
    const std::size_t nchunks = (us.size() + grain - 1) / grain;
    detail::for_chunks(nchunks, threads == Threads::Auto && us.size() * vs.size() > 65536, [&](std::size_t c0, std::size_t c1) {
      Basis1 bu(pu_);
      std::vector<V> R(static_cast<std::size_t>(nv_));
      for (std::size_t i = c0 * grain; i < std::min(us.size(), c1 * grain); ++i) {
        bu.at(nu_, ku_.data(), wrap_u(us[i]));
        // Contract the p+1 rows of the span into one row of nv points.
        const V* r0 = H.data() + static_cast<std::size_t>((bu.span - pu_) * nv_);
        for (int c = 0; c < nv_; ++c) R[static_cast<std::size_t>(c)] = bu.N[0] * r0[c];
        for (int a = 1; a <= pu_; ++a) {
          const V* ra = r0 + static_cast<std::size_t>(a * nv_);
          const double Na = bu.N[static_cast<std::size_t>(a)];
          for (int c = 0; c < nv_; ++c) R[static_cast<std::size_t>(c)] += Na * ra[c];
        }
        vec3* o = out.data() + i * vs.size();
        for (std::size_t j = 0; j < vs.size(); ++j) {
          const double* N = Nv.data() + j * wv;
          const V* q = R.data() + sv[j];
          V acc = N[0] * q[0];
          for (int b = 1; b <= pv_; ++b) acc += N[b] * q[b];
          o[j] = proj(acc);
        }
      }
    });
  };
  if (is_rational()) run(hom_grid(grid_, w_));
  else run(grid_);
}

std::vector<vec3> BSplineSurface::derivatives(double u, double v, int order) const {
  detail::check_derivative_order(order, "BSplineSurface::derivatives");
  u = wrap_param(u, domain_u(), periodic_u_, "BSplineSurface::derivatives", "u");
  v = wrap_param(v, domain_v(), periodic_v_, "BSplineSurface::derivatives", "v");
  const int d = order;
  const int su = detail::find_span_unchecked(nu_, pu_, ku_.data(), u);
  const int sv = detail::find_span_unchecked(nv_, pv_, kv_.data(), v);
  const auto wu = static_cast<std::size_t>(pu_ + 1), wv = static_cast<std::size_t>(pv_ + 1);
  std::vector<double> Du(wu * static_cast<std::size_t>(d + 1)), Dv(wv * static_cast<std::size_t>(d + 1));
  std::vector<double> scr(static_cast<std::size_t>(detail::basis_derivs_scratch_size(std::max(pu_, pv_))));
  detail::basis_derivs_unchecked(su, u, pu_, d, ku_.data(), Du.data(), scr.data());
  detail::basis_derivs_unchecked(sv, v, pv_, d, kv_.data(), Dv.data(), scr.data());
  const auto W = static_cast<std::size_t>(d + 1);
  std::vector<vec4> A(W * W, vec4(0.0));
  for (std::size_t k = 0; k < W; ++k) {
    for (int a = 0; a <= pu_; ++a) {
      const double nu = Du[k * wu + static_cast<std::size_t>(a)];
      if (nu == 0.0) continue;
      const int i = su - pu_ + a;
      for (std::size_t l = 0; l < W; ++l) {
        vec4 t(0.0);
        for (int b = 0; b <= pv_; ++b) {
          const auto idx = static_cast<std::size_t>(i * nv_ + sv - pv_ + b);
          const double w = w_.empty() ? 1.0 : w_[idx];
          t += Dv[l * wv + static_cast<std::size_t>(b)] * vec4(grid_[idx] * w, w);
        }
        A[k * W + l] += nu * t;
      }
    }
  }
  std::vector<vec3> S(W * W);
  for (std::size_t k = 0; k < W; ++k)
    for (std::size_t l = 0; l < W; ++l) {
      vec3 s = vec3(A[k * W + l]);
      for (std::size_t j = 1; j <= l; ++j) s -= binom(static_cast<int>(l), static_cast<int>(j)) * A[j].w * S[k * W + l - j];
      for (std::size_t i = 1; i <= k; ++i) {
        const double bk = binom(static_cast<int>(k), static_cast<int>(i));
        s -= bk * A[i * W].w * S[(k - i) * W + l];
        for (std::size_t j = 1; j <= l; ++j)
          s -= bk * binom(static_cast<int>(l), static_cast<int>(j)) * A[i * W + j].w * S[(k - i) * W + l - j];
      }
      S[k * W + l] = s / A[0].w;
    }
  return S;
}

namespace {
// (u, v) moved a fraction f of the way toward the center of the domain.
std::pair<double, double> inward(double u, double v, Interval du, Interval dv, double f) {
  return {u + f * (du.mid() - u), v + f * (dv.mid() - v)};
}
}  // namespace

vec3 BSplineSurface::normal(double u, double v) const {
  for (double f : {0.0, 1e-7, 1e-5, 1e-3}) {
    const auto [uu, vv] = inward(u, v, domain_u(), domain_v(), f);
    const auto d = derivatives(uu, vv, 1);
    // Su × Sv of the derivatives scaled together to a largest component of
    // 1, so that neither the products nor the length overflow or underflow at
    // any scale (and a derivative negligible beside the other stays so).
    const double m = std::max({std::fabs(d[2].x), std::fabs(d[2].y), std::fabs(d[2].z), std::fabs(d[1].x),
                               std::fabs(d[1].y), std::fabs(d[1].z)});
    const double k = m > 0.0 && std::isfinite(m) ? std::ldexp(1.0, -std::clamp(std::ilogb(m), -1000, 1000)) : 1.0;
    const vec3 su = d[2] * k, sv = d[1] * k;
    const vec3 c = glm::cross(su, sv);
    const double l = glm::length(c);
    const double scale = glm::dot(su, su) + glm::dot(sv, sv);
    if (l > 1e-12 * scale && l > 0.0) return c / l;
  }
  return vec3(0.0);
}

void BSplineSurface::normals(std::span<const double> us, std::span<const double> vs, std::span<vec3> out,
                             Threads threads) const {
  if (us.size() != vs.size() || out.size() != us.size())
    fail(ErrorCode::InvalidArgument, "BSplineSurface::normals: us, vs and out must have the same size (us={}, vs={}, out={})",
         us.size(), vs.size(), out.size());
  detail::for_chunks(us.size(), threads == Threads::Auto, [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) out[k] = normal(us[k], vs[k]);
  });
}

SurfaceCurvature BSplineSurface::curvature(double u, double v) const {
  SurfaceCurvature c;
  for (double f : {0.0, 1e-6, 1e-4}) {
    const auto [uu, vv] = inward(u, v, domain_u(), domain_v(), f);
    const auto d = derivatives(uu, vv, 2);  // W = 3: [k*3 + l]
    const vec3 Su = d[3], Sv = d[1], Suu = d[6], Suv = d[4], Svv = d[2];
    const vec3 cr = glm::cross(Su, Sv);
    const double lc = glm::length(cr);
    if (!(lc > 1e-12 * (glm::dot(Su, Su) + glm::dot(Sv, Sv)))) continue;
    const vec3 n = cr / lc;
    const double E = glm::dot(Su, Su), F = glm::dot(Su, Sv), G = glm::dot(Sv, Sv);
    const double L = glm::dot(Suu, n), M = glm::dot(Suv, n), N = glm::dot(Svv, n);
    const double det = E * G - F * F;
    c.gaussian = (L * N - M * M) / det;
    c.mean = (E * N - 2 * F * M + G * L) / (2 * det);
    const double disc = std::sqrt(std::max(0.0, c.mean * c.mean - c.gaussian));
    c.k1 = c.mean + disc;
    c.k2 = c.mean - disc;
    // Principal directions: eigenvectors of the shape operator I^-1 II.
    const double a11 = (G * L - F * M) / det, a12 = (G * M - F * N) / det;
    const double a21 = (E * M - F * L) / det, a22 = (E * N - F * M) / det;
    auto dir = [&](double k) {
      vec2 e(a12, k - a11);
      if (glm::length(e) < 1e-12 * (std::fabs(a11) + std::fabs(a12) + std::fabs(a21) + std::fabs(a22) + 1e-300))
        e = vec2(k - a22, a21);
      if (glm::length(e) == 0.0) e = vec2(1.0, 0.0);
      const vec3 t = e.x * Su + e.y * Sv;
      return glm::normalize(t);
    };
    if (disc > 1e-12 * (std::fabs(c.mean) + 1e-300)) {
      c.dir1 = dir(c.k1);
      c.dir2 = glm::normalize(glm::cross(n, c.dir1));
    } else {  // umbilic: every direction is principal
      c.dir1 = glm::normalize(Su);
      c.dir2 = glm::normalize(glm::cross(n, c.dir1));
    }
    return c;
  }
  return c;
}

// ---- structural edits through the curves of the grid ------------------------

std::vector<BSplineCurve> BSplineSurface::columns() const {
  std::vector<BSplineCurve> out;
  for (int j = 0; j < nv_; ++j) {
    std::vector<vec3> P(static_cast<std::size_t>(nu_));
    std::vector<double> W;
    if (is_rational()) W.resize(P.size());
    for (int i = 0; i < nu_; ++i) {
      P[static_cast<std::size_t>(i)] = grid_[static_cast<std::size_t>(i * nv_ + j)];
      if (is_rational()) W[static_cast<std::size_t>(i)] = w_[static_cast<std::size_t>(i * nv_ + j)];
    }
    out.emplace_back(std::move(P), ku_, pu_, std::move(W));
  }
  return out;
}

std::vector<BSplineCurve> BSplineSurface::row_curves() const {
  std::vector<BSplineCurve> out;
  for (int i = 0; i < nu_; ++i) {
    std::vector<vec3> P(grid_.begin() + i * nv_, grid_.begin() + (i + 1) * nv_);
    std::vector<double> W;
    if (is_rational()) W.assign(w_.begin() + i * nv_, w_.begin() + (i + 1) * nv_);
    out.emplace_back(std::move(P), kv_, pv_, std::move(W));
  }
  return out;
}

BSplineSurface BSplineSurface::from_columns(const std::vector<BSplineCurve>& cols, const BSplineSurface& like) {
  const int nu = static_cast<int>(cols[0].control_points().size()), nv = static_cast<int>(cols.size());
  std::vector<vec3> g(static_cast<std::size_t>(nu * nv));
  std::vector<double> w;
  if (like.is_rational()) w.resize(g.size());
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      g[static_cast<std::size_t>(i * nv + j)] = cols[static_cast<std::size_t>(j)].control_points()[static_cast<std::size_t>(i)];
      if (like.is_rational()) w[static_cast<std::size_t>(i * nv + j)] = cols[static_cast<std::size_t>(j)].weights()[static_cast<std::size_t>(i)];
    }
  return BSplineSurface(Unchecked{}, std::move(g), nu, nv, cols[0].degree(), like.pv_, cols[0].knots(), like.kv_, std::move(w),
                        false, like.periodic_v_);
}

BSplineSurface BSplineSurface::from_rows(const std::vector<BSplineCurve>& rows, const BSplineSurface& like) {
  const int nu = static_cast<int>(rows.size()), nv = static_cast<int>(rows[0].control_points().size());
  std::vector<vec3> g;
  std::vector<double> w;
  for (const auto& r : rows) {
    g.insert(g.end(), r.control_points().begin(), r.control_points().end());
    if (like.is_rational()) w.insert(w.end(), r.weights().begin(), r.weights().end());
  }
  return BSplineSurface(Unchecked{}, std::move(g), nu, nv, like.pu_, rows[0].degree(), like.ku_, rows[0].knots(), std::move(w),
                        like.periodic_u_, false);
}

#define LIBGEOM_MAP(list, expr)            \
  [&] {                                    \
    std::vector<BSplineCurve> r;           \
    for (const auto& c : (list)) r.push_back(expr); \
    return r;                              \
  }()

namespace {
// Runs a curve operation on the first column / row, so that its argument
// errors come before the loop, reworded for the surface (the curve
// function's name replaced by the surface's, naming the direction).
template <class F>
void check_on_curve(const char* curve_fn, const char* surface_fn, F&& op) {
  try {
    (void)op();
  } catch (const Error& e) {
    std::string what = e.what();
    if (const auto at = what.find(curve_fn); at != std::string::npos) what.replace(at, std::strlen(curve_fn), surface_fn);
    throw Error(e.code(), what);
  }
}
}  // namespace

BSplineSurface BSplineSurface::insert_knot_u(double u, int times) const {
  const auto cols = columns();
  check_on_curve("BSplineCurve::insert_knot", "BSplineSurface::insert_knot_u",
                 [&] { return cols.front().insert_knot(u, times); });
  return from_columns(LIBGEOM_MAP(cols, c.insert_knot(u, times)), *this);
}
BSplineSurface BSplineSurface::insert_knot_v(double v, int times) const {
  const auto rows = row_curves();
  check_on_curve("BSplineCurve::insert_knot", "BSplineSurface::insert_knot_v",
                 [&] { return rows.front().insert_knot(v, times); });
  return from_rows(LIBGEOM_MAP(rows, c.insert_knot(v, times)), *this);
}
BSplineSurface BSplineSurface::refine_knots_u(std::span<const double> X) const {
  return from_columns(LIBGEOM_MAP(columns(), c.refine_knots(X)), *this);
}
BSplineSurface BSplineSurface::refine_knots_v(std::span<const double> X) const {
  return from_rows(LIBGEOM_MAP(row_curves(), c.refine_knots(X)), *this);
}
std::pair<BSplineSurface, BSplineSurface> BSplineSurface::split_u(double u) const {
  std::vector<BSplineCurve> a, b;
  for (const auto& c : columns()) {
    auto [l, r] = c.split(u);
    a.push_back(std::move(l));
    b.push_back(std::move(r));
  }
  return {from_columns(a, *this), from_columns(b, *this)};
}
std::pair<BSplineSurface, BSplineSurface> BSplineSurface::split_v(double v) const {
  std::vector<BSplineCurve> a, b;
  for (const auto& c : row_curves()) {
    auto [l, r] = c.split(v);
    a.push_back(std::move(l));
    b.push_back(std::move(r));
  }
  return {from_rows(a, *this), from_rows(b, *this)};
}
BSplineSurface BSplineSurface::elevate_degree(int tu, int tv) const {
  if (tu < 0 || tv < 0)
    fail(ErrorCode::InvalidArgument, "BSplineSurface::elevate_degree: times must be >= 0 (times_u={}, times_v={})", tu, tv);
  BSplineSurface s = *this;
  if (tu > 0) s = from_columns(LIBGEOM_MAP(s.columns(), c.elevate_degree(tu)), s);
  if (tv > 0) s = from_rows(LIBGEOM_MAP(s.row_curves(), c.elevate_degree(tv)), s);
  return s;
}
BSplineSurface BSplineSurface::clamped() const {
  BSplineSurface s = from_columns(LIBGEOM_MAP(columns(), c.clamped()), *this);
  return from_rows(LIBGEOM_MAP(s.row_curves(), c.clamped()), s);
}
#undef LIBGEOM_MAP

std::vector<std::vector<BezierPatch>> BSplineSurface::to_bezier() const {
  BSplineSurface s = clamped();
  s = s.refine_knots_u(bezier_refinement(s.ku_, pu_, domain_u()));
  s = s.refine_knots_v(bezier_refinement(s.kv_, pv_, domain_v()));
  std::vector<std::vector<BezierPatch>> out;
  for (int ka = pu_; ka < s.nu_; ++ka) {
    if (!(s.ku_[static_cast<std::size_t>(ka)] < s.ku_[static_cast<std::size_t>(ka + 1)])) continue;
    std::vector<BezierPatch> row;
    for (int kb = pv_; kb < s.nv_; ++kb) {
      if (!(s.kv_[static_cast<std::size_t>(kb)] < s.kv_[static_cast<std::size_t>(kb + 1)])) continue;
      std::vector<vec3> g;
      std::vector<double> w;
      for (int i = ka - pu_; i <= ka; ++i)
        for (int j = kb - pv_; j <= kb; ++j) {
          g.push_back(s.grid_[static_cast<std::size_t>(i * s.nv_ + j)]);
          if (is_rational()) w.push_back(s.w_[static_cast<std::size_t>(i * s.nv_ + j)]);
        }
      row.emplace_back(std::move(g), pu_ + 1, pv_ + 1, std::move(w));
    }
    out.push_back(std::move(row));
  }
  return out;
}

BSplineCurve BSplineSurface::iso_curve_u(double v) const {
  v = wrap_param(v, domain_v(), periodic_v_, "BSplineSurface::iso_curve_u", "v");
  Basis1 bv(pv_);
  bv.at(nv_, kv_.data(), v);
  std::vector<vec3> P(static_cast<std::size_t>(nu_));
  std::vector<double> W;
  if (is_rational()) W.resize(P.size());
  for (int i = 0; i < nu_; ++i) {
    vec4 acc(0.0);
    for (int b = 0; b <= pv_; ++b) {
      const auto idx = static_cast<std::size_t>(i * nv_ + bv.span - pv_ + b);
      const double w = w_.empty() ? 1.0 : w_[idx];
      acc += bv.N[static_cast<std::size_t>(b)] * vec4(grid_[idx] * w, w);
    }
    P[static_cast<std::size_t>(i)] = vec3(acc) / acc.w;
    if (is_rational()) W[static_cast<std::size_t>(i)] = acc.w;
  }
  return BSplineCurve(std::move(P), ku_, pu_, std::move(W));
}

BSplineCurve BSplineSurface::iso_curve_v(double u) const {
  u = wrap_param(u, domain_u(), periodic_u_, "BSplineSurface::iso_curve_v", "u");
  Basis1 bu(pu_);
  bu.at(nu_, ku_.data(), u);
  std::vector<vec3> P(static_cast<std::size_t>(nv_));
  std::vector<double> W;
  if (is_rational()) W.resize(P.size());
  for (int j = 0; j < nv_; ++j) {
    vec4 acc(0.0);
    for (int a = 0; a <= pu_; ++a) {
      const auto idx = static_cast<std::size_t>((bu.span - pu_ + a) * nv_ + j);
      const double w = w_.empty() ? 1.0 : w_[idx];
      acc += bu.N[static_cast<std::size_t>(a)] * vec4(grid_[idx] * w, w);
    }
    P[static_cast<std::size_t>(j)] = vec3(acc) / acc.w;
    if (is_rational()) W[static_cast<std::size_t>(j)] = acc.w;
  }
  return BSplineCurve(std::move(P), kv_, pv_, std::move(W));
}

BSplineSurface BSplineSurface::transform(const mat4& m) const {
  std::vector<vec3> g(grid_.size());
  for (std::size_t i = 0; i < g.size(); ++i) g[i] = vec3(m * vec4(grid_[i], 1.0));
  detail::check_finite_points(g, "BSplineSurface::transform", "control_grid");
  return BSplineSurface(Unchecked{}, std::move(g), nu_, nv_, pu_, pv_, ku_, kv_, w_, periodic_u_, periodic_v_);
}

Box3 BSplineSurface::bounding_box() const {
  Box3 b;
  for (const vec3& p : grid_) b.expand(p);
  return b;
}

namespace {

// The knot spans of a direction in its domain: (lo, hi, knot index of lo).
struct Span {
  double lo, hi;
  int index;
};
std::vector<Span> knot_spans(const std::vector<double>& knots, int degree, int n) {
  std::vector<Span> out;
  for (int i = degree; i < n; ++i)
    if (knots[static_cast<std::size_t>(i)] < knots[static_cast<std::size_t>(i + 1)])
      out.push_back({knots[static_cast<std::size_t>(i)], knots[static_cast<std::size_t>(i + 1)], i});
  return out;
}

}  // namespace

SurfacePoint BSplineSurface::closest_point(const vec3& p) const {
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
    throw Error(ErrorCode::InvalidArgument, "BSplineSurface::closest_point: the point must be finite");
  // Branch and bound over the knot spans: a grid of samples, k per span
  // (k >= 4, at least 16 in all), gives an upper bound; the box of the
  // control points of a pair of spans (the patch lies in their convex hull)
  // a lower one. Newton runs from the ten nearest samples, then, pair by
  // pair while a pair's box is nearer than the best distance so far, from
  // the local minima of a finer sampling of the pair; it is kept inside the
  // pair's spans: across a knot the derivatives jump (a crease at a C0
  // knot), and an iteration started in the wrong span stalls at the knot.
  const std::vector<Span> su = knot_spans(ku_, pu_, nu_), sv = knot_spans(kv_, pv_, nv_);
  const int ku = std::max(4, (16 + static_cast<int>(su.size()) - 1) / static_cast<int>(su.size()));
  const int kv = std::max(4, (16 + static_cast<int>(sv.size()) - 1) / static_cast<int>(sv.size()));
  std::vector<double> us, vs;  // span s's samples: s * k .. s * k + k (its end is the next one's start)
  for (const Span& sp : su)
    for (int i = 0; i < ku; ++i) us.push_back(sp.lo + (sp.hi - sp.lo) * i / ku);
  us.push_back(su.back().hi);
  for (const Span& sp : sv)
    for (int j = 0; j < kv; ++j) vs.push_back(sp.lo + (sp.hi - sp.lo) * j / kv);
  vs.push_back(sv.back().hi);
  const std::size_t nvs = vs.size();
  std::vector<vec3> g(us.size() * nvs);
  evaluate_grid(us, vs, g, Threads::Single);
  std::vector<std::pair<double, std::size_t>> near(g.size());  // (distance, sample)
  for (std::size_t k = 0; k < g.size(); ++k) near[k] = {glm::length(g[k] - p), k};
  const std::size_t m = std::min<std::size_t>(10, near.size());
  std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(m), near.end());
  SurfacePoint best{us[near[0].second / nvs], vs[near[0].second % nvs], g[near[0].second], near[0].first};
  // Lower bounds per pair of spans.
  struct Pair {
    double bound;
    std::uint32_t a, b;
  };
  std::vector<Pair> pairs;
  pairs.reserve(su.size() * sv.size());
  for (std::size_t a = 0; a < su.size(); ++a)
    for (std::size_t b = 0; b < sv.size(); ++b) {
      Box3 box;
      for (int i = su[a].index - pu_; i <= su[a].index; ++i)
        for (int j = sv[b].index - pv_; j <= sv[b].index; ++j) box.expand(grid_[static_cast<std::size_t>(i * nv_ + j)]);
      const vec3 c = glm::clamp(p, box.min, box.max);
      pairs.push_back({glm::length(c - p), static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b)});
    }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.bound < y.bound; });
  // Newton on the two tangential residuals from (u, v), inside the box.
  const auto newton = [&](double u, double v, double ulo, double uhi, double vlo, double vhi) {
    for (int it = 0; it < 40; ++it) {
      const auto D = derivatives(u, v, 2);
      const vec3 r = D[0] - p, Su = D[3], Sv = D[1], Suu = D[6], Suv = D[4], Svv = D[2];
      const double g0 = glm::dot(r, Su), g1 = glm::dot(r, Sv);
      const double h00 = glm::dot(Su, Su) + glm::dot(r, Suu), h01 = glm::dot(Su, Sv) + glm::dot(r, Suv);
      const double h11 = glm::dot(Sv, Sv) + glm::dot(r, Svv);
      const double det = h00 * h11 - h01 * h01;
      double du_ = 0, dv_ = 0;
      if (det > 0 && h00 > 0) {
        du_ = -(h11 * g0 - h01 * g1) / det;
        dv_ = -(h00 * g1 - h01 * g0) / det;
      } else {  // not convex here: gradient step
        const double s2 = glm::dot(Su, Su) + glm::dot(Sv, Sv);
        if (s2 == 0) break;
        du_ = -g0 / s2;
        dv_ = -g1 / s2;
      }
      // Bound constraints: a coordinate that would leave the spans stays on
      // their boundary and the other one takes its 1D Newton step.
      if ((u <= ulo && du_ < 0) || (u >= uhi && du_ > 0)) {
        du_ = 0;
        dv_ = h11 > 0 ? -g1 / h11 : dv_;
      }
      if ((v <= vlo && dv_ < 0) || (v >= vhi && dv_ > 0)) {
        dv_ = 0;
        du_ = h00 > 0 && !((u <= ulo && -g0 < 0) || (u >= uhi && -g0 > 0)) ? -g0 / h00 : 0;
      }
      const double f0 = glm::dot(r, r);
      double step = 1.0, nu2 = u, nv2 = v;
      for (int ls = 0; ls < 20; ++ls, step *= 0.5) {
        nu2 = std::clamp(u + step * du_, ulo, uhi);
        nv2 = std::clamp(v + step * dv_, vlo, vhi);
        const vec3 q = evaluate(nu2, nv2) - p;
        if (glm::dot(q, q) <= f0) break;
      }
      const bool done = std::fabs(nu2 - u) <= 1e-15 * (1 + std::fabs(u)) && std::fabs(nv2 - v) <= 1e-15 * (1 + std::fabs(v));
      u = nu2;
      v = nv2;
      if (done) break;
    }
    const vec3 q = evaluate(u, v);
    if (const double d = glm::length(q - p); d < best.distance) best = {u, v, q, d};
  };
  // The pair's box, its upper ends just inside its spans but for the last
  // (at a knot the derivatives are those of the span that starts there).
  const auto box_of = [&](std::size_t a, std::size_t b, double (&bx)[4]) {
    bx[0] = su[a].lo;
    bx[1] = a + 1 < su.size() ? su[a].hi - 1e-12 * (su[a].hi - su[a].lo) : su[a].hi;
    bx[2] = sv[b].lo;
    bx[3] = b + 1 < sv.size() ? sv[b].hi - 1e-12 * (sv[b].hi - sv[b].lo) : sv[b].hi;
  };
  // First the ten nearest samples of the coarse grid, each in its pair.
  {
    for (std::size_t q = 0; q < m; ++q) {
      const std::size_t i = near[q].second / nvs, j = near[q].second % nvs;
      const std::size_t a = std::min(i / static_cast<std::size_t>(ku), su.size() - 1);
      const std::size_t b = std::min(j / static_cast<std::size_t>(kv), sv.size() - 1);
      double bx[4];
      box_of(a, b, bx);
      newton(std::min(us[i], bx[1]), std::min(vs[j], bx[3]), bx[0], bx[1], bx[2], bx[3]);
    }
  }
  // Then branch and bound on Bezier pieces: a pair of spans nearer than the
  // best distance and than every net waiting is converted to its Bezier net
  // (homogeneous, from the blossoms of its control points), and nets are
  // halved in u and v (de Casteljau) while their control box is nearer than
  // the best distance; a net whose box is at most half the best distance
  // across (or after 12 halvings) seeds Newton, kept inside its pair, from
  // its centre. Nearest boxes first; a basin missed between samples is
  // found once a net small against the distance to it holds it (a surface
  // folded back to near itself, whose own point a coarse sampling puts on
  // the other sheet).
  const int nr = pu_ + 1, nc = pv_ + 1;
  const auto net_size = static_cast<std::size_t>(nr * nc);
  std::vector<vec4> pool;  // nets, net_size entries each (row-major, u rows)
  struct Net {
    double bound, diag;  // distance to the control box, its diagonal
    std::size_t at;      // offset in the pool
    double u0, u1, v0, v1;
    std::uint32_t pair;
    int depth;
    bool operator>(const Net& o) const { return bound > o.bound; }
  };
  std::priority_queue<Net, std::vector<Net>, std::greater<>> queue;
  const auto box_bound = [&](std::size_t at, double& diag) {
    Box3 box;
    for (std::size_t k = 0; k < net_size; ++k) box.expand(vec3(pool[at + k]) / pool[at + k].w);
    diag = glm::length(box.max - box.min);
    return glm::length(glm::clamp(p, box.min, box.max) - p);
  };
  // Blossom of the span with knot index k of a direction (degree d, knots t)
  // at d arguments, from its d + 1 control points c (overwritten).
  const auto blossom = [](vec4* c, const double* t, int k, int d, const double* x) {
    for (int r = 1; r <= d; ++r)
      for (int i = d; i >= r; --i) {
        const int gi = k - d + i;  // global index of c[i]
        const double lo = t[gi], hi = t[gi + d + 1 - r];
        const double al = hi > lo ? (x[r - 1] - lo) / (hi - lo) : 0.0;
        c[i] = (1.0 - al) * c[i - 1] + al * c[i];
      }
    return c[d];
  };
  std::vector<vec4> tmp(static_cast<std::size_t>(std::max(nr, nc))), mid(net_size);
  std::vector<double> args(static_cast<std::size_t>(std::max(pu_, pv_)) + 1);
  const auto push_pair = [&](const Pair& pr) {
    const Span &a = su[pr.a], &b = sv[pr.b];
    // Rows: each of the pair's u rows of control points to its Bezier row in v.
    for (int i = 0; i < nr; ++i)
      for (int j = 0; j < nc; ++j) {
        for (int q = 0; q < nc; ++q) {
          const auto idx = static_cast<std::size_t>((a.index - pu_ + i) * nv_ + b.index - pv_ + q);
          const double w = w_.empty() ? 1.0 : w_[idx];
          tmp[static_cast<std::size_t>(q)] = vec4(grid_[idx] * w, w);
        }
        for (int q = 0; q < pv_; ++q) args[static_cast<std::size_t>(q)] = q < pv_ - j ? b.lo : b.hi;
        mid[static_cast<std::size_t>(i * nc + j)] = blossom(tmp.data(), kv_.data(), b.index, pv_, args.data());
      }
    const std::size_t at = pool.size();
    pool.resize(at + net_size);
    for (int j = 0; j < nc; ++j)
      for (int i = 0; i < nr; ++i) {
        for (int q = 0; q < nr; ++q) tmp[static_cast<std::size_t>(q)] = mid[static_cast<std::size_t>(q * nc + j)];
        for (int q = 0; q < pu_; ++q) args[static_cast<std::size_t>(q)] = q < pu_ - i ? a.lo : a.hi;
        pool[at + static_cast<std::size_t>(i * nc + j)] = blossom(tmp.data(), ku_.data(), a.index, pu_, args.data());
      }
    double diag;
    const double bound = box_bound(at, diag);
    queue.push({bound, diag, at, a.lo, a.hi, b.lo, b.hi, static_cast<std::uint32_t>(&pr - pairs.data()), 0});
  };
  // Halves of a net: in u (each column), then each half in v (each row).
  std::vector<vec4> halves[2] = {std::vector<vec4>(net_size), std::vector<vec4>(net_size)};
  const auto split = [&](const vec4* src, std::size_t n, std::size_t stride, vec4* left, vec4* right) {
    for (std::size_t k = 0; k < n; ++k) tmp[k] = src[k * stride];
    for (std::size_t r = 0; r < n; ++r) {
      left[r * stride] = tmp[0];
      right[(n - 1 - r) * stride] = tmp[n - 1 - r];
      for (std::size_t k = 0; k + r + 1 < n; ++k) tmp[k] = 0.5 * (tmp[k] + tmp[k + 1]);
    }
  };
  // (At most 1024 nets and 32 Newton runs: a point nearly equidistant from
  // a whole region, such as the centre of a sphere, would split it ever
  // further; the nearest nets come first.)
  std::size_t nets = 1024, runs = 32, next_pair = 0;
  while (nets-- > 0 && runs > 0) {
    // A pair becomes a net when it is nearer than every net waiting (pairs
    // are sorted by their bound): those the best distance passes by are
    // never converted.
    while (next_pair < pairs.size() && pairs[next_pair].bound < best.distance &&
           (queue.empty() || !(queue.top().bound < pairs[next_pair].bound)))
      push_pair(pairs[next_pair++]);
    if (queue.empty()) break;
    const Net n = queue.top();
    queue.pop();
    if (!(n.bound < best.distance)) break;
    const Pair& pr = pairs[n.pair];
    if (n.diag <= 0.5 * best.distance || n.depth >= 12) {
      --runs;
      double bx[4];
      box_of(pr.a, pr.b, bx);
      newton(std::clamp(0.5 * (n.u0 + n.u1), bx[0], bx[1]), std::clamp(0.5 * (n.v0 + n.v1), bx[2], bx[3]), bx[0], bx[1],
             bx[2], bx[3]);
      continue;
    }
    for (std::size_t j = 0; j < static_cast<std::size_t>(nc); ++j)
      split(&pool[n.at + j], static_cast<std::size_t>(nr), static_cast<std::size_t>(nc), &halves[0][j], &halves[1][j]);
    const double um = 0.5 * (n.u0 + n.u1), vm = 0.5 * (n.v0 + n.v1);
    for (int hu = 0; hu < 2; ++hu) {
      const std::size_t at = pool.size();  // its two halves in v, one after the other
      pool.resize(at + 2 * net_size);
      for (std::size_t i = 0; i < static_cast<std::size_t>(nr); ++i)
        split(&halves[hu][i * static_cast<std::size_t>(nc)], static_cast<std::size_t>(nc), 1,
              &pool[at + i * static_cast<std::size_t>(nc)], &pool[at + net_size + i * static_cast<std::size_t>(nc)]);
      for (int hv = 0; hv < 2; ++hv) {
        double cd;
        const std::size_t child = at + static_cast<std::size_t>(hv) * net_size;
        const double bound = box_bound(child, cd);
        if (bound < best.distance)
          queue.push({bound, cd, child, hu == 0 ? n.u0 : um, hu == 0 ? um : n.u1, hv == 0 ? n.v0 : vm,
                      hv == 0 ? vm : n.v1, n.pair, n.depth + 1});
      }
    }
  }
  return best;
}

}  // namespace geom
