#include <geom/surface/constructors.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include <geom/curve/basis.hpp>
#include <geom/curve/fitting.hpp>

#include "../curve/curve_impl.hpp"

namespace geom {
namespace {

using detail::fail;

// Same degree, domain [0, 1], clamped, identical knot vectors.
std::vector<BSplineCurve> compatible(std::vector<BSplineCurve> cs) {
  int p = 0;
  for (auto& c : cs) {
    c = c.clamped().normalize();
    p = std::max(p, c.degree());
  }
  for (auto& c : cs)
    if (c.degree() < p) c = c.elevate_degree(p - c.degree());
  std::map<double, int> mult;  // max multiplicity of each interior knot
  for (const auto& c : cs) {
    std::map<double, int> m;
    for (double k : c.knots())
      if (k > 0.0 && k < 1.0) ++m[k];
    for (const auto& [k, n] : m) mult[k] = std::max(mult[k], n);
  }
  for (auto& c : cs) {
    std::vector<double> X;
    for (const auto& [k, n] : mult)
      for (int i = knot_multiplicity(c.knots(), k); i < n; ++i) X.push_back(k);
    c = c.refine_knots(X);
  }
  return cs;
}

std::vector<double> hom_weights(const BSplineCurve& c) {
  return c.is_rational() ? c.weights() : std::vector<double>(c.control_points().size(), 1.0);
}

BSplineSurface tensor(std::vector<vec3> g, int nu, int nv, int pu, int pv, std::vector<double> ku, std::vector<double> kv,
                      std::vector<double> w, bool rational) {
  BSplineSurface::Spec s;
  s.degree_u = pu;
  s.degree_v = pv;
  s.knots_u = std::move(ku);
  s.knots_v = std::move(kv);
  if (rational) s.weights = std::move(w);
  return BSplineSurface(std::move(g), nu, nv, s);
}

vec2 cos_sin(double a) {
  double c = std::cos(a), s = std::sin(a);
  if (std::fabs(c) < 1e-15) c = 0.0;
  if (std::fabs(s) < 1e-15) s = 0.0;
  if (c == 0.0) s = s > 0 ? 1.0 : -1.0;
  if (s == 0.0) c = c > 0 ? 1.0 : -1.0;
  return {c, s};
}

}  // namespace

BSplineSurface ruled(const BSplineCurve& a, const BSplineCurve& b) {
  const auto cs = compatible({a, b});
  const int n = static_cast<int>(cs[0].control_points().size());
  const bool rational = a.is_rational() || b.is_rational();
  const auto w0 = hom_weights(cs[0]), w1 = hom_weights(cs[1]);
  std::vector<vec3> g;
  std::vector<double> w;
  for (int i = 0; i < n; ++i) {
    g.push_back(cs[0].control_points()[static_cast<std::size_t>(i)]);
    g.push_back(cs[1].control_points()[static_cast<std::size_t>(i)]);
    w.push_back(w0[static_cast<std::size_t>(i)]);
    w.push_back(w1[static_cast<std::size_t>(i)]);
  }
  return tensor(std::move(g), n, 2, cs[0].degree(), 1, cs[0].knots(), {0, 0, 1, 1}, std::move(w), rational);
}

BSplineSurface extrude(const BSplineCurve& c, const vec3& vector) {
  const double l = glm::length(vector);
  if (!(l > 0.0) || !std::isfinite(l))
    fail(ErrorCode::InvalidArgument, "extrude: vector must be non-zero and finite (vector={})", detail::vstr(vector));
  const int n = static_cast<int>(c.control_points().size());
  const auto wc = hom_weights(c);
  std::vector<vec3> g;
  std::vector<double> w;
  for (int i = 0; i < n; ++i) {
    g.push_back(c.control_points()[static_cast<std::size_t>(i)]);
    g.push_back(c.control_points()[static_cast<std::size_t>(i)] + vector);
    w.push_back(wc[static_cast<std::size_t>(i)]);
    w.push_back(wc[static_cast<std::size_t>(i)]);
  }
  return tensor(std::move(g), n, 2, c.degree(), 1, c.knots(), {0, 0, 1, 1}, std::move(w), c.is_rational());
}

BSplineSurface revolve(const BSplineCurve& profile, const vec3& axis_point, const vec3& axis_dir, double angle) {
  // Only the direction matters: scaled first, so that (0, 0, 1e-300) is the z axis (its length underflows).
  const double m = std::max({std::fabs(axis_dir.x), std::fabs(axis_dir.y), std::fabs(axis_dir.z)});
  if (!(m > 0.0) || !std::isfinite(axis_dir.x) || !std::isfinite(axis_dir.y) || !std::isfinite(axis_dir.z))
    fail(ErrorCode::InvalidArgument, "revolve: axis_dir must be non-zero and finite (axis_dir={})", detail::vstr(axis_dir));
  if (!(angle > 0.0 && angle <= 2 * std::numbers::pi * (1 + 1e-12)))
    fail(ErrorCode::InvalidArgument, "revolve: angle must satisfy 0 < angle <= 2*pi (angle={})", angle);
  const vec3 a = glm::normalize(axis_dir / m);
  const double q = std::numbers::pi / 2;
  const int narcs = angle <= q * (1 + 1e-12) ? 1 : angle <= 2 * q * (1 + 1e-12) ? 2 : angle <= 3 * q * (1 + 1e-12) ? 3 : 4;
  const double dth = angle / narcs, wm = std::cos(dth / 2);
  const bool full = std::fabs(angle - 2 * std::numbers::pi) <= 1e-12;
  const int nu = 2 * narcs + 1, nv = static_cast<int>(profile.control_points().size());
  const auto wp = hom_weights(profile);
  std::vector<vec3> g(static_cast<std::size_t>(nu * nv));
  std::vector<double> w(g.size());
  for (int j = 0; j < nv; ++j) {
    const vec3 P = profile.control_points()[static_cast<std::size_t>(j)];
    const vec3 O = axis_point + glm::dot(P - axis_point, a) * a;
    vec3 X = P - O;
    const double r = glm::length(X);
    vec3 Y(0.0);
    if (r > 0.0) {
      X /= r;
      Y = glm::cross(a, X);
    }
    for (int i = 0; i < nu; ++i) {
      const bool mid = i % 2 == 1;
      const double th = dth * i / 2.0;
      const vec2 cs = cos_sin(th);
      const double rr = mid ? r / wm : r;
      vec3 pt = r > 0.0 ? O + rr * (cs.x * X + cs.y * Y) : P;
      if (full && i == nu - 1) pt = g[static_cast<std::size_t>(j)];
      g[static_cast<std::size_t>(i * nv + j)] = pt;
      w[static_cast<std::size_t>(i * nv + j)] = wp[static_cast<std::size_t>(j)] * (mid ? wm : 1.0);
    }
  }
  std::vector<double> U = {0, 0, 0};
  for (int i = 1; i < narcs; ++i) {
    U.push_back(static_cast<double>(i) / narcs);
    U.push_back(static_cast<double>(i) / narcs);
  }
  U.insert(U.end(), {1, 1, 1});
  return tensor(std::move(g), nu, nv, 2, profile.degree(), std::move(U), profile.knots(), std::move(w), true);
}

namespace {

// A polynomial cubic within `tol` of a rational curve at the same (uniformly
// mapped) parameters; its ends are the curve's ends.
BSplineCurve polynomial_within(const BSplineCurve& c, double tol) {
  const Interval dom = c.domain();
  const auto at = [&](double s) { return c.evaluate(dom.lo + s * (dom.hi - dom.lo)); };
  for (int n = std::max(8, 4 * static_cast<int>(c.control_points().size())); n <= 2048; n *= 2) {
    const int samples = 4 * n;
    std::vector<vec3> pts(static_cast<std::size_t>(samples) + 1);
    for (int k = 0; k <= samples; ++k) pts[static_cast<std::size_t>(k)] = at(static_cast<double>(k) / samples);
    const BSplineCurve f = approximate(pts, n, 3, Parametrization::Uniform);
    double err = 0.0;
    const int check = 8 * samples;
    for (int k = 0; k <= check && err <= tol; ++k) {
      const double s = static_cast<double>(k) / check;
      err = std::max(err, glm::length(f.evaluate(f.domain().lo + s * (f.domain().hi - f.domain().lo)) - at(s)));
    }
    if (err <= tol) return f;
  }
  fail(ErrorCode::Unsupported, "coons: a rational boundary curve could not be approximated within {} by a polynomial "
                               "cubic of 2048 control points; give a larger tolerance", tol);
  return c;
}

}  // namespace

BSplineSurface coons(const BSplineCurve& c0_in, const BSplineCurve& c1_in, const BSplineCurve& d0_in,
                     const BSplineCurve& d1_in, double tolerance) {
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
    fail(ErrorCode::InvalidArgument, "coons: tolerance must be a finite number >= 0, got {}", tolerance);
  const BSplineCurve* in[4] = {&c0_in, &c1_in, &d0_in, &d1_in};
  BSplineCurve poly[4] = {c0_in, c1_in, d0_in, d1_in};
  for (int k = 0; k < 4; ++k)
    if (in[k]->is_rational()) {
      if (tolerance == 0.0)
        fail(ErrorCode::Unsupported,
             "coons: the bilinear Coons patch of rational boundary curves is not a NURBS surface; pass a tolerance "
             "> 0 to approximate them by polynomial curves first");
      poly[k] = polynomial_within(*in[k], tolerance);
    }
  const BSplineCurve &c0 = poly[0], &c1 = poly[1], &d0 = poly[2], &d1 = poly[3];
  const auto ends = [](const BSplineCurve& c) {
    return std::pair{c.evaluate(c.domain().lo), c.evaluate(c.domain().hi)};
  };
  const auto [c00, c01] = ends(c0);
  const auto [c10, c11] = ends(c1);
  const auto [d00, d01] = ends(d0);
  const auto [d10, d11] = ends(d1);
  double scale = 1.0;
  for (const vec3& p : {c00, c01, c10, c11}) scale = std::max(scale, glm::length(p));
  const auto check = [&](const vec3& p, const vec3& q, const char* what) {
    if (glm::length(p - q) > 1e-9 * scale)
      fail(ErrorCode::InvalidArgument, "coons: boundary curves must meet at the corners ({}: {} != {})", what, detail::vstr(p),
           detail::vstr(q));
  };
  check(c00, d00, "c0(0) vs d0(0)");
  check(c01, d10, "c0(1) vs d1(0)");
  check(c10, d01, "c1(0) vs d0(1)");
  check(c11, d11, "c1(1) vs d1(1)");
  const auto cc = compatible({c0, c1}), dd = compatible({d0, d1});
  const int pc = cc[0].degree(), pd = dd[0].degree();
  const auto& Uc = cc[0].knots();
  const auto& Ud = dd[0].knots();
  const int nc = static_cast<int>(Uc.size()) - pc - 1, nd = static_cast<int>(Ud.size()) - pd - 1;
  std::vector<double> Xc, Xd;
  for (double k : Uc)
    if (k > 0 && k < 1) Xc.push_back(k);
  for (double k : Ud)
    if (k > 0 && k < 1) Xd.push_back(k);
  // R1: along u from c0 to c1 (linear in v); R2: along v from d0 to d1 (linear in u); T: bilinear corners.
  std::vector<vec3> g1, g2(static_cast<std::size_t>(2 * nd)), gt = {c00, c10, c01, c11};
  for (int i = 0; i < nc; ++i) {
    g1.push_back(cc[0].control_points()[static_cast<std::size_t>(i)]);
    g1.push_back(cc[1].control_points()[static_cast<std::size_t>(i)]);
  }
  for (int j = 0; j < nd; ++j) {
    g2[static_cast<std::size_t>(j)] = dd[0].control_points()[static_cast<std::size_t>(j)];
    g2[static_cast<std::size_t>(nd + j)] = dd[1].control_points()[static_cast<std::size_t>(j)];
  }
  BSplineSurface::Spec s1{pc, 1, Uc, {0, 0, 1, 1}, {}, false, false};
  BSplineSurface::Spec s2{1, pd, {0, 0, 1, 1}, Ud, {}, false, false};
  BSplineSurface R1 = BSplineSurface(g1, nc, 2, s1).elevate_degree(0, pd - 1).refine_knots_v(Xd);
  BSplineSurface R2 = BSplineSurface(g2, 2, nd, s2).elevate_degree(pc - 1, 0).refine_knots_u(Xc);
  BSplineSurface T = BSplineSurface(gt, 2, 2, 1, 1).elevate_degree(pc - 1, pd - 1).refine_knots_u(Xc).refine_knots_v(Xd);
  LIBGEOM_ASSERT(R1.control_grid().size() == R2.control_grid().size() && R1.control_grid().size() == T.control_grid().size(),
                 "coons: incompatible grids");
  std::vector<vec3> g(R1.control_grid().size());
  for (std::size_t k = 0; k < g.size(); ++k) g[k] = R1.control_grid()[k] + R2.control_grid()[k] - T.control_grid()[k];
  BSplineSurface::Spec s{pc, pd, R1.knots_u(), R1.knots_v(), {}, false, false};
  return BSplineSurface(std::move(g), R1.rows(), R1.cols(), s);
}

BSplineSurface sweep(const BSplineCurve& profile, const BSplineCurve& path) {
  const vec3 o = path.evaluate(path.domain().lo);
  const int nu = static_cast<int>(profile.control_points().size()), nv = static_cast<int>(path.control_points().size());
  const auto wu = hom_weights(profile), wv = hom_weights(path);
  std::vector<vec3> g;
  std::vector<double> w;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      g.push_back(profile.control_points()[static_cast<std::size_t>(i)] + path.control_points()[static_cast<std::size_t>(j)] - o);
      w.push_back(wu[static_cast<std::size_t>(i)] * wv[static_cast<std::size_t>(j)]);
    }
  return tensor(std::move(g), nu, nv, profile.degree(), path.degree(), profile.knots(), path.knots(), std::move(w),
                profile.is_rational() || path.is_rational());
}

BSplineSurface sweep(const BSplineCurve& profile, const BSplineCurve& path, const SweepOptions& o) {
  const char* who = "sweep";
  if (!std::isfinite(o.twist)) fail(ErrorCode::InvalidArgument, "{}: twist must be finite, got {}", who, o.twist);
  if (o.frame == SweepOptions::Frame::Translation) {
    if (o.twist != 0.0)
      fail(ErrorCode::InvalidArgument, "{}: a twist needs the rotation-minimizing frame (frame=Translation, twist={})",
           who, o.twist);
    return sweep(profile, path);
  }
  if (o.sections != 0 && (o.sections < 2 || o.sections > 10000))
    fail(ErrorCode::InvalidArgument, "{}: sections must be 0 (automatic) or in [2, 10000], got {}", who, o.sections);
  // Automatic: also at most π/16 of twist between sections (the cubic through
  // the rotated copies then strays by ~4e-5 of a point's distance from the
  // path, measured on a twisted tube; 16 sections for 20π strayed by 23 %).
  const double twist_sections = std::ceil(std::fabs(o.twist) / (std::numbers::pi / 16.0)) + 1.0;
  if (o.sections == 0 && twist_sections > 10000.0)
    fail(ErrorCode::InvalidArgument,
         "{}: a twist of {} rad needs {} sections (pi/16 apart), more than 10000; give sections explicitly", who,
         o.twist, twist_sections);
  const int K = o.sections ? o.sections
                           : std::max({16, 4 * static_cast<int>(path.control_points().size()),
                                       static_cast<int>(twist_sections)});
  const Interval dom = path.domain();
  const auto tangent_at = [&](double t) {
    const vec3 d = path.derivatives(t, 1)[1];
    const double len = glm::length(d);
    if (!(len > 0.0))
      fail(ErrorCode::InvalidArgument, "{}: the path has a zero tangent at t={} (no frame there)", who, t);
    return d / len;
  };
  const vec3 x0 = path.evaluate(dom.lo), t0 = tangent_at(dom.lo);
  // Start normal: perpendicular to t0, from the axis least aligned with it.
  int least = 0;
  for (int k = 1; k < 3; ++k)
    if (std::fabs(t0[k]) < std::fabs(t0[least])) least = k;
  vec3 axis(0.0);
  axis[least] = 1.0;
  const vec3 r0 = glm::normalize(glm::cross(t0, axis));
  const mat3 start(t0, r0, glm::cross(t0, r0));  // columns: tangent, normal, binormal
  const mat3 start_inv = glm::transpose(start);
  const auto& P = profile.control_points();
  const int nu = static_cast<int>(P.size());
  // Sections: rigid copies of the profile's control polygon.
  std::vector<std::vector<vec3>> rows(static_cast<std::size_t>(nu), std::vector<vec3>(static_cast<std::size_t>(K)));
  std::vector<double> params(static_cast<std::size_t>(K));
  vec3 x = x0, t = t0, r = r0;
  constexpr int kSteps = 64;
  for (int k = 0; k < K; ++k) {
    const double s = static_cast<double>(k) / (K - 1);
    const double v = k + 1 == K ? dom.hi : dom.lo + s * (dom.hi - dom.lo);
    if (k > 0) {
      const double v_prev = dom.lo + static_cast<double>(k - 1) / (K - 1) * (dom.hi - dom.lo);
      for (int i = 1; i <= kSteps; ++i) {
        const double vi = i == kSteps ? v : v_prev + (v - v_prev) * i / kSteps;
        const vec3 xi = path.evaluate(vi), ti = tangent_at(vi);
        // Double reflection: across the bisector plane of x → xi, then
        // across the plane that maps the reflected tangent onto ti.
        const vec3 v1 = xi - x;
        const double c1 = glm::dot(v1, v1);
        vec3 rl = r, tl = t;
        if (c1 > 0.0) {
          rl = r - (2.0 / c1) * glm::dot(v1, r) * v1;
          tl = t - (2.0 / c1) * glm::dot(v1, t) * v1;
        }
        const vec3 v2 = ti - tl;
        const double c2 = glm::dot(v2, v2);
        r = c2 > 0.0 ? rl - (2.0 / c2) * glm::dot(v2, rl) * v2 : rl;
        r = glm::normalize(r - glm::dot(r, ti) * ti);  // keep it exactly orthonormal
        x = xi;
        t = ti;
      }
    }
    const double a = o.twist * s, ca = std::cos(a), sa = std::sin(a);
    const vec3 b = glm::cross(t, r);
    const vec3 rt = ca * r + sa * b;
    const mat3 frame(t, rt, glm::cross(t, rt));
    const mat3 R = frame * start_inv;
    for (int i = 0; i < nu; ++i) rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(k)] = x + R * (P[static_cast<std::size_t>(i)] - x0);
    params[static_cast<std::size_t>(k)] = s;
  }
  const int pv = std::min(3, K - 1);
  const auto V = detail::averaged_knots(params, pv);
  std::vector<vec3> g(static_cast<std::size_t>(nu) * static_cast<std::size_t>(K));
  std::vector<double> w;
  const auto wu = hom_weights(profile);
  for (int i = 0; i < nu; ++i) {
    const auto c = detail::interpolate_with(rows[static_cast<std::size_t>(i)], params, V, pv);
    std::copy(c.begin(), c.end(), g.begin() + static_cast<std::ptrdiff_t>(i) * K);
    for (int j = 0; j < K; ++j) w.push_back(wu[static_cast<std::size_t>(i)]);
  }
  return tensor(std::move(g), nu, K, profile.degree(), pv, profile.knots(), V, std::move(w), profile.is_rational());
}

BSplineSurface interpolate_surface(std::span<const vec3> Q, int nu, int nv, int pu, int pv) {
  const char* who = "interpolate_surface";
  if (nu < 1 || nv < 1 || Q.size() != static_cast<std::size_t>(nu) * static_cast<std::size_t>(nv))
    fail(ErrorCode::InvalidArgument, "{}: points must have rows_u*cols_v entries (rows_u={}, cols_v={}, points={})", who, nu, nv,
         Q.size());
  if (pu < 1 || pv < 1) fail(ErrorCode::InvalidArgument, "{}: degrees must be >= 1 (degree_u={}, degree_v={})", who, pu, pv);
  if (nu < pu + 1 || nv < pv + 1)
    fail(ErrorCode::InvalidArgument, "{}: need at least degree+1 points per direction (rows_u={}, cols_v={}, degree_u={}, degree_v={})",
         who, nu, nv, pu, pv);
  detail::check_finite_points(Q, who, "points");
  auto at = [&](int i, int j) { return Q[static_cast<std::size_t>(i * nv + j)]; };
  // Parameters averaged over the lines of each direction (NURBS Book A9.3).
  auto params = [&](int n, int m, auto pt) {
    std::vector<double> ub(static_cast<std::size_t>(n), 0.0);
    int used = 0;
    for (int l = 0; l < m; ++l) {
      double total = 0.0;
      std::vector<double> d(static_cast<std::size_t>(n), 0.0);
      for (int k = 1; k < n; ++k) {
        d[static_cast<std::size_t>(k)] = glm::length(pt(k, l) - pt(k - 1, l));
        total += d[static_cast<std::size_t>(k)];
      }
      if (!(total > 0.0)) continue;  // a degenerate line (e.g. a pole) does not vote
      ++used;
      double acc = 0.0;
      for (int k = 1; k < n; ++k) {
        acc += d[static_cast<std::size_t>(k)];
        ub[static_cast<std::size_t>(k)] += acc / total;
      }
    }
    if (used == 0) fail(ErrorCode::InvalidArgument, "{}: every line of points is degenerate (all points coincide)", who);
    for (double& x : ub) x /= used;
    ub.back() = 1.0;
    for (int k = 1; k < n; ++k)
      if (!(ub[static_cast<std::size_t>(k)] > ub[static_cast<std::size_t>(k - 1)]))
        fail(ErrorCode::InvalidArgument, "{}: parameters must increase (repeated points along a whole row or column)", who);
    return ub;
  };
  const auto ub = params(nu, nv, [&](int k, int l) { return at(k, l); });
  const auto vb = params(nv, nu, [&](int k, int l) { return at(l, k); });
  const auto U = detail::averaged_knots(ub, pu), V = detail::averaged_knots(vb, pv);
  std::vector<vec3> R(Q.size());
  for (int j = 0; j < nv; ++j) {
    std::vector<vec3> col(static_cast<std::size_t>(nu));
    for (int i = 0; i < nu; ++i) col[static_cast<std::size_t>(i)] = at(i, j);
    const auto c = detail::interpolate_with(col, ub, U, pu);
    for (int i = 0; i < nu; ++i) R[static_cast<std::size_t>(i * nv + j)] = c[static_cast<std::size_t>(i)];
  }
  std::vector<vec3> P(Q.size());
  for (int i = 0; i < nu; ++i) {
    const auto r = detail::interpolate_with(std::span<const vec3>(R.data() + i * nv, static_cast<std::size_t>(nv)), vb, V, pv);
    std::copy(r.begin(), r.end(), P.begin() + i * nv);
  }
  BSplineSurface::Spec s{pu, pv, U, V, {}, false, false};
  return BSplineSurface(std::move(P), nu, nv, s);
}

}  // namespace geom
