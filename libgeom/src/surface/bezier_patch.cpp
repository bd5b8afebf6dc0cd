#include <geom/surface/bezier_patch.hpp>

#include <algorithm>
#include <cmath>

#include <geom/surface/bspline_surface.hpp>

#include "../curve/curve_impl.hpp"

namespace geom {
namespace {

using detail::fail;

vec4 casteljau(std::vector<vec4> b, double t) {
  for (std::size_t r = 1; r < b.size(); ++r)
    for (std::size_t i = 0; i + r < b.size(); ++i) b[i] = (1 - t) * b[i] + t * b[i + 1];
  return b[0];
}

void check_uv(double u, double v, const char* who) {
  if (!(u >= 0.0 && u <= 1.0 && v >= 0.0 && v <= 1.0))
    fail(ErrorCode::DomainError, "{}: (u, v)=({}, {}) outside the domain [0, 1]x[0, 1]", who, u, v);
}

BezierCurve curve_of(const std::vector<vec4>& h, bool rational) {
  std::vector<vec3> p(h.size());
  std::vector<double> w;
  if (rational) w.resize(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    p[i] = vec3(h[i]) / h[i].w;
    if (rational) w[i] = h[i].w;
  }
  return BezierCurve(std::move(p), std::move(w));
}

std::vector<vec4> hom_of(const BezierCurve& c) {
  std::vector<vec4> h(c.control_points().size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double w = c.is_rational() ? c.weights()[i] : 1.0;
    h[i] = vec4(c.control_points()[i] * w, w);
  }
  return h;
}

}  // namespace

BezierPatch::BezierPatch(std::vector<vec3> grid, int rows_u, int cols_v, std::vector<double> weights)
    : grid_(std::move(grid)), weights_(std::move(weights)), nu_(rows_u), nv_(cols_v) {
  if (rows_u < 2 || cols_v < 2)
    fail(ErrorCode::InvalidArgument, "BezierPatch: need at least 2x2 control points (rows_u={}, cols_v={})", rows_u, cols_v);
  if (grid_.size() != static_cast<std::size_t>(rows_u) * static_cast<std::size_t>(cols_v))
    fail(ErrorCode::InvalidArgument, "BezierPatch: the grid must have rows_u*cols_v points (rows_u={}, cols_v={}, points={})",
         rows_u, cols_v, grid_.size());
  detail::check_finite_points(grid_, "BezierPatch", "control_grid");
  detail::check_weights(weights_, grid_.size(), "BezierPatch");
}

std::vector<vec4> BezierPatch::homogeneous() const {
  std::vector<vec4> h(grid_.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double w = weights_.empty() ? 1.0 : weights_[i];
    h[i] = vec4(grid_[i] * w, w);
  }
  return h;
}

BezierPatch BezierPatch::from_homogeneous(const std::vector<vec4>& h, int nu, int nv, bool rational) {
  std::vector<vec3> g(h.size());
  std::vector<double> w;
  if (rational) w.resize(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    g[i] = vec3(h[i]) / h[i].w;
    if (rational) w[i] = h[i].w;
  }
  return BezierPatch(std::move(g), nu, nv, std::move(w));
}

vec3 BezierPatch::evaluate(double u, double v) const {
  check_uv(u, v, "BezierPatch::evaluate");
  const auto h = homogeneous();
  std::vector<vec4> col(static_cast<std::size_t>(nu_));
  for (int i = 0; i < nu_; ++i)
    col[static_cast<std::size_t>(i)] = casteljau(std::vector<vec4>(h.begin() + i * nv_, h.begin() + (i + 1) * nv_), v);
  const vec4 r = casteljau(std::move(col), u);
  return vec3(r) / r.w;
}

vec3 BezierPatch::evaluate_columns_first(double u, double v) const {
  check_uv(u, v, "BezierPatch::evaluate_columns_first");
  const auto h = homogeneous();
  std::vector<vec4> row(static_cast<std::size_t>(nv_));
  for (int j = 0; j < nv_; ++j) {
    std::vector<vec4> c(static_cast<std::size_t>(nu_));
    for (int i = 0; i < nu_; ++i) c[static_cast<std::size_t>(i)] = h[static_cast<std::size_t>(i * nv_ + j)];
    row[static_cast<std::size_t>(j)] = casteljau(std::move(c), u);
  }
  const vec4 r = casteljau(std::move(row), v);
  return vec3(r) / r.w;
}

BSplineSurface BezierPatch::to_bspline() const { return BSplineSurface(grid_, nu_, nv_, nu_ - 1, nv_ - 1, weights_); }

std::vector<vec3> BezierPatch::derivatives(double u, double v, int order) const {
  check_uv(u, v, "BezierPatch::derivatives");
  detail::check_derivative_order(order, "BezierPatch::derivatives");
  return to_bspline().derivatives(u, v, order);
}

vec3 BezierPatch::normal(double u, double v) const {
  check_uv(u, v, "BezierPatch::normal");
  return to_bspline().normal(u, v);
}

SurfaceCurvature BezierPatch::curvature(double u, double v) const {
  check_uv(u, v, "BezierPatch::curvature");
  return to_bspline().curvature(u, v);
}

std::pair<BezierPatch, BezierPatch> BezierPatch::split_u(double u) const {
  if (!(u > 0.0 && u < 1.0)) fail(ErrorCode::DomainError, "BezierPatch::split_u: u must satisfy 0 < u < 1 (u={})", u);
  const auto h = homogeneous();
  std::vector<vec4> a(h.size()), b(h.size());
  for (int j = 0; j < nv_; ++j) {
    std::vector<vec4> c(static_cast<std::size_t>(nu_));
    for (int i = 0; i < nu_; ++i) c[static_cast<std::size_t>(i)] = h[static_cast<std::size_t>(i * nv_ + j)];
    const auto [l, r] = curve_of(c, true).subdivide(u);
    const auto hl = hom_of(l), hr = hom_of(r);
    for (int i = 0; i < nu_; ++i) {
      a[static_cast<std::size_t>(i * nv_ + j)] = hl[static_cast<std::size_t>(i)];
      b[static_cast<std::size_t>(i * nv_ + j)] = hr[static_cast<std::size_t>(i)];
    }
  }
  return {from_homogeneous(a, nu_, nv_, is_rational()), from_homogeneous(b, nu_, nv_, is_rational())};
}

std::pair<BezierPatch, BezierPatch> BezierPatch::split_v(double v) const {
  if (!(v > 0.0 && v < 1.0)) fail(ErrorCode::DomainError, "BezierPatch::split_v: v must satisfy 0 < v < 1 (v={})", v);
  const auto h = homogeneous();
  std::vector<vec4> a(h.size()), b(h.size());
  for (int i = 0; i < nu_; ++i) {
    const auto [l, r] = curve_of(std::vector<vec4>(h.begin() + i * nv_, h.begin() + (i + 1) * nv_), true).subdivide(v);
    const auto hl = hom_of(l), hr = hom_of(r);
    std::copy(hl.begin(), hl.end(), a.begin() + i * nv_);
    std::copy(hr.begin(), hr.end(), b.begin() + i * nv_);
  }
  return {from_homogeneous(a, nu_, nv_, is_rational()), from_homogeneous(b, nu_, nv_, is_rational())};
}

std::array<BezierPatch, 4> BezierPatch::subdivide(double u, double v) const {
  if (!(u > 0.0 && u < 1.0 && v > 0.0 && v < 1.0))
    fail(ErrorCode::DomainError, "BezierPatch::subdivide: need 0 < u < 1 and 0 < v < 1 (u={}, v={})", u, v);
  const auto [lo, hi] = split_u(u);
  auto [a, c] = lo.split_v(v);
  auto [b, d] = hi.split_v(v);
  return {std::move(a), std::move(b), std::move(c), std::move(d)};
}

BezierPatch BezierPatch::elevate_degree(int tu, int tv) const {
  if (tu < 0 || tv < 0)
    fail(ErrorCode::InvalidArgument, "BezierPatch::elevate_degree: times must be >= 0 (times_u={}, times_v={})", tu, tv);
  auto h = homogeneous();
  int nu = nu_, nv = nv_;
  if (tv > 0) {
    std::vector<vec4> g;
    for (int i = 0; i < nu; ++i) {
      const auto e = hom_of(curve_of(std::vector<vec4>(h.begin() + i * nv, h.begin() + (i + 1) * nv), true).elevate_degree(tv));
      g.insert(g.end(), e.begin(), e.end());
    }
    h = std::move(g);
    nv += tv;
  }
  if (tu > 0) {
    std::vector<vec4> g(static_cast<std::size_t>((nu + tu) * nv));
    for (int j = 0; j < nv; ++j) {
      std::vector<vec4> c(static_cast<std::size_t>(nu));
      for (int i = 0; i < nu; ++i) c[static_cast<std::size_t>(i)] = h[static_cast<std::size_t>(i * nv + j)];
      const auto e = hom_of(curve_of(c, true).elevate_degree(tu));
      for (int i = 0; i < nu + tu; ++i) g[static_cast<std::size_t>(i * nv + j)] = e[static_cast<std::size_t>(i)];
    }
    h = std::move(g);
    nu += tu;
  }
  return from_homogeneous(h, nu, nv, is_rational());
}

BezierCurve BezierPatch::iso_curve_u(double v) const {
  check_uv(0.0, v, "BezierPatch::iso_curve_u");
  const auto h = homogeneous();
  std::vector<vec4> c(static_cast<std::size_t>(nu_));
  for (int i = 0; i < nu_; ++i)
    c[static_cast<std::size_t>(i)] = casteljau(std::vector<vec4>(h.begin() + i * nv_, h.begin() + (i + 1) * nv_), v);
  return curve_of(c, is_rational());
}

BezierCurve BezierPatch::iso_curve_v(double u) const {
  check_uv(u, 0.0, "BezierPatch::iso_curve_v");
  const auto h = homogeneous();
  std::vector<vec4> r(static_cast<std::size_t>(nv_));
  for (int j = 0; j < nv_; ++j) {
    std::vector<vec4> c(static_cast<std::size_t>(nu_));
    for (int i = 0; i < nu_; ++i) c[static_cast<std::size_t>(i)] = h[static_cast<std::size_t>(i * nv_ + j)];
    r[static_cast<std::size_t>(j)] = casteljau(std::move(c), u);
  }
  return curve_of(r, is_rational());
}

BezierCurve BezierPatch::boundary(int side) const {
  switch (side) {
    case 0: return iso_curve_u(0.0);
    case 1: return iso_curve_v(1.0);
    case 2: return iso_curve_u(1.0);
    case 3: return iso_curve_v(0.0);
    default: fail(ErrorCode::InvalidArgument, "BezierPatch::boundary: side must be 0, 1, 2 or 3 (side={})", side);
  }
}

Box3 BezierPatch::bounding_box() const {
  Box3 b;
  for (const vec3& p : grid_) b.expand(p);
  return b;
}

double BezierPatch::flatness() const {
  const vec3 c00 = control_point(0, 0), c10 = control_point(nu_ - 1, 0);
  const vec3 c01 = control_point(0, nv_ - 1), c11 = control_point(nu_ - 1, nv_ - 1);
  double f = 0.0;
  for (int i = 0; i < nu_; ++i)
    for (int j = 0; j < nv_; ++j) {
      const double s = static_cast<double>(i) / (nu_ - 1), t = static_cast<double>(j) / (nv_ - 1);
      const vec3 b = (1 - s) * ((1 - t) * c00 + t * c01) + s * ((1 - t) * c10 + t * c11);
      f = std::max(f, glm::length(control_point(i, j) - b));
    }
  return f;
}

BezierPatch BezierPatch::transform(const mat4& m) const {
  std::vector<vec3> g(grid_.size());
  for (std::size_t i = 0; i < g.size(); ++i) g[i] = vec3(m * vec4(grid_[i], 1.0));
  return BezierPatch(std::move(g), nu_, nv_, weights_);
}

}  // namespace geom
