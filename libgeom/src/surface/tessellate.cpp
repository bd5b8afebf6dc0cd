#include <geom/surface/tessellate.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <unordered_map>

#include <geom/mesh/mesh_ops.hpp>

#include "../curve/curve_impl.hpp"

namespace geom {
namespace {

using detail::fail;

// Closed directions and collapsed boundaries of a surface, found
// geometrically (periodic flags are not needed: a full revolution is closed
// by construction with clamped knots).
struct Topology {
  bool closed_u = false, closed_v = false;
  bool pole_u0 = false, pole_u1 = false, pole_v0 = false, pole_v1 = false;
};

Topology detect(const BSplineSurface& s) {
  const Interval du = s.domain_u(), dv = s.domain_v();
  const double tol = 1e-11 * std::max(1.0, s.bounding_box().diagonal());
  constexpr int K = 17;
  std::vector<double> us(K), vs(K);
  for (int k = 0; k < K; ++k) {
    us[static_cast<std::size_t>(k)] = du.lo + du.width() * k / (K - 1);
    vs[static_cast<std::size_t>(k)] = dv.lo + dv.width() * k / (K - 1);
  }
  std::vector<vec3> g(K * K);
  s.evaluate_grid(us, vs, g, Threads::Single);
  auto at = [&](int i, int j) { return g[static_cast<std::size_t>(i * K + j)]; };
  Topology t;
  t.closed_u = t.closed_v = t.pole_u0 = t.pole_u1 = t.pole_v0 = t.pole_v1 = true;
  for (int k = 0; k < K; ++k) {
    if (glm::length(at(0, k) - at(K - 1, k)) > tol) t.closed_u = false;
    if (glm::length(at(k, 0) - at(k, K - 1)) > tol) t.closed_v = false;
    if (glm::length(at(0, k) - at(0, 0)) > tol) t.pole_u0 = false;
    if (glm::length(at(K - 1, k) - at(K - 1, 0)) > tol) t.pole_u1 = false;
    if (glm::length(at(k, 0) - at(0, 0)) > tol) t.pole_v0 = false;
    if (glm::length(at(k, K - 1) - at(0, K - 1)) > tol) t.pole_v1 = false;
  }
  return t;
}

// Integer lattice (X, Y) in [0, Xmax] × [0, Ymax] → canonical vertex key.
struct Welder {
  Topology t;
  std::int64_t Xmax, Ymax;
  std::pair<std::int64_t, std::int64_t> canon(std::int64_t X, std::int64_t Y) const {
    if (t.closed_u && X == Xmax) X = 0;
    if (t.closed_v && Y == Ymax) Y = 0;
    if (t.pole_v0 && Y == 0) X = 0;
    if (t.pole_v1 && Y == Ymax) X = 0;
    if (t.pole_u0 && X == 0) Y = 0;
    if (t.pole_u1 && X == Xmax) Y = 0;
    return {X, Y};
  }
  std::uint64_t key(std::int64_t X, std::int64_t Y) const {
    const auto [x, y] = canon(X, Y);
    return (static_cast<std::uint64_t>(x) << 32) | static_cast<std::uint64_t>(y);
  }
};

struct Builder {
  const BSplineSurface& s;
  Welder weld;
  std::function<vec2(std::int64_t, std::int64_t)> uv_of;
  std::unordered_map<std::uint64_t, index_t> index;
  Mesh mesh;

  index_t vertex(std::int64_t X, std::int64_t Y) {
    const std::uint64_t k = weld.key(X, Y);
    auto it = index.find(k);
    if (it != index.end()) return it->second;
    const auto [cx, cy] = weld.canon(X, Y);
    const vec2 uv = uv_of(cx, cy);
    const auto id = static_cast<index_t>(mesh.positions.size());
    mesh.positions.push_back(s.evaluate(uv.x, uv.y));
    mesh.normals.push_back(s.normal(uv.x, uv.y));
    mesh.uvs.push_back(uv);
    index.emplace(k, id);
    return id;
  }
  void tri(index_t a, index_t b, index_t c) {
    if (a == b || b == c || a == c) return;  // collapsed at a pole
    mesh.triangles.push_back({a, b, c});
  }
  // Quad a(00) b(10) c(11) d(01), counter-clockwise in (u, v).
  void quad(index_t a, index_t b, index_t c, index_t d) {
    const auto& P = mesh.positions;
    if (glm::length(P[a] - P[c]) <= glm::length(P[b] - P[d])) {
      tri(a, b, c);
      tri(a, c, d);
    } else {
      tri(a, b, d);
      tri(b, c, d);
    }
  }
};

void check_options(const TessellationOptions& o) {
  if (!(o.tolerance > 0.0) || !std::isfinite(o.tolerance))
    fail(ErrorCode::InvalidArgument, "tessellate: tolerance must be positive and finite (tolerance={})", o.tolerance);
  if (o.angle && !(*o.angle > 0.0))
    fail(ErrorCode::InvalidArgument, "tessellate: angle must be positive (angle={})", *o.angle);
  if (o.max_depth < 0 || o.max_depth > 20)
    fail(ErrorCode::InvalidArgument, "tessellate: max_depth must be in [0, 20] (max_depth={})", o.max_depth);
}

std::vector<double> breakpoints(const std::vector<double>& U, Interval d) {
  std::vector<double> b;
  for (double k : U)
    if (k >= d.lo && k <= d.hi && (b.empty() || k > b.back())) b.push_back(k);
  return b;
}

}  // namespace

namespace {
// An interior knot of multiplicity degree + 1 (the surface may jump there), or NaN.
double discontinuity(const std::vector<double>& knots, int degree, Interval domain) {
  for (std::size_t i = 0; i < knots.size();) {
    std::size_t j = i;
    while (j < knots.size() && knots[j] == knots[i]) ++j;
    if (knots[i] > domain.lo && knots[i] < domain.hi && static_cast<int>(j - i) > degree) return knots[i];
    i = j;
  }
  return std::nan("");
}
}  // namespace

Mesh tessellate(const BSplineSurface& s, const TessellationOptions& o) {
  check_options(o);
  // A knot of full multiplicity splits the surface into pieces that need not
  // meet: each is tessellated on its own (no triangle bridges a jump).
  if (const double u = discontinuity(s.knots_u(), s.degree_u(), s.domain_u()); !std::isnan(u)) {
    const auto [a, b] = s.split_u(u);
    return concatenate({tessellate(a, o), tessellate(b, o)});
  }
  if (const double v = discontinuity(s.knots_v(), s.degree_v(), s.domain_v()); !std::isnan(v)) {
    const auto [a, b] = s.split_v(v);
    return concatenate({tessellate(a, o), tessellate(b, o)});
  }
  const auto bu = breakpoints(s.knots_u(), s.domain_u()), bv = breakpoints(s.knots_v(), s.domain_v());
  const auto nsu = static_cast<std::int64_t>(bu.size() - 1), nsv = static_cast<std::int64_t>(bv.size() - 1);
  const std::int64_t R = std::int64_t{1} << (o.max_depth + 1);  // smallest cell has size 2 (a lattice center)
  const auto par = [R](const std::vector<double>& b, std::int64_t n, std::int64_t X) {
    const std::int64_t a = std::min(X / R, n - 1);
    if (X - a * R == R) return b[static_cast<std::size_t>(a + 1)];  // exact span end
    return b[static_cast<std::size_t>(a)] +
           (b[static_cast<std::size_t>(a + 1)] - b[static_cast<std::size_t>(a)]) * static_cast<double>(X - a * R) / static_cast<double>(R);
  };
  Builder B{s, Welder{detect(s), nsu * R, nsv * R},
            [&](std::int64_t X, std::int64_t Y) { return vec2(par(bu, nsu, X), par(bv, nsv, Y)); }, {}, {}};
  // Quadtree per knot span, refined until flat; a cell is split only in the
  // direction(s) whose iso-lines deviate from their chords, so cylinders and
  // tori are not over-refined along their straight or flat directions.
  struct Cell {
    std::int64_t X, Y, sx, sy;
  };
  std::vector<Cell> leaves;
  const double limit = 0.85 * o.tolerance;
  constexpr int S = 5;
  std::vector<double> us(S), vs(S);
  std::vector<vec3> g(S * S);
  const std::function<void(Cell, int, int)> refine = [&](Cell c, int du, int dv) {
    bool split_u = false, split_v = false;
    // Pieces per direction: the bilinear error shrinks with the square of the
    // cell size, so a direction deviating by e needs about sqrt(e / target)
    // pieces (then each piece is checked again).
    std::int64_t ku = 2, kv = 2;
    if (du + dv == 0 && o.max_depth > 0) {
      split_u = split_v = true;  // at least one level: a span may hide detail
    } else {
      const double u0 = par(bu, nsu, c.X), u1 = par(bu, nsu, c.X + c.sx);
      const double v0 = par(bv, nsv, c.Y), v1 = par(bv, nsv, c.Y + c.sy);
      for (int k = 0; k < S; ++k) {
        us[static_cast<std::size_t>(k)] = u0 + (u1 - u0) * k / (S - 1);
        vs[static_cast<std::size_t>(k)] = v0 + (v1 - v0) * k / (S - 1);
      }
      us[S - 1] = u1;  // exact ends (no rounding past the domain)
      vs[S - 1] = v1;
      s.evaluate_grid(us, vs, g, Threads::Single);
      auto at = [&](int i, int j) { return g[static_cast<std::size_t>(i * S + j)]; };
      const vec3 c00 = at(0, 0), c10 = at(S - 1, 0), c01 = at(0, S - 1), c11 = at(S - 1, S - 1);
      double err = 0.0, eu = 0.0, ev = 0.0;
      for (int i = 0; i < S; ++i)
        for (int j = 0; j < S; ++j) {
          const double a = static_cast<double>(i) / (S - 1), b = static_cast<double>(j) / (S - 1);
          const vec3 bl = (1 - a) * ((1 - b) * c00 + b * c01) + a * ((1 - b) * c10 + b * c11);
          err = std::max(err, glm::length(at(i, j) - bl));
          eu = std::max(eu, glm::length(at(i, j) - ((1 - a) * at(0, j) + a * at(S - 1, j))));
          ev = std::max(ev, glm::length(at(i, j) - ((1 - b) * at(i, 0) + b * at(i, S - 1))));
        }
      // Triangles differ from the bilinear interpolant by at most a quarter
      // of the twist; keep a margin for deviations between the samples.
      const double bound = err + 0.25 * glm::length(c00 - c10 - c01 + c11);
      if (bound > limit) {
        split_u = eu >= 0.5 * ev || eu > 0.5 * limit;
        split_v = ev >= 0.5 * eu || ev > 0.5 * limit;
        const auto pieces = [&](double e) {
          return static_cast<std::int64_t>(std::clamp(std::ceil(std::sqrt(e / (0.4 * limit))), 2.0, 256.0));
        };
        ku = pieces(eu);
        kv = pieces(ev);
      } else if (o.angle) {
        const vec3 nc = s.normal(0.5 * (u0 + u1), 0.5 * (v0 + v1));
        const vec3 n10 = s.normal(u1, 0.5 * (v0 + v1)), n01 = s.normal(0.5 * (u0 + u1), v1);
        const vec3 nm10 = s.normal(u0, 0.5 * (v0 + v1)), nm01 = s.normal(0.5 * (u0 + u1), v0);
        auto ang = [](const vec3& a, const vec3& b) { return std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)); };
        split_u = std::max(ang(nc, n10), ang(nc, nm10)) > *o.angle / 2;
        split_v = std::max(ang(nc, n01), ang(nc, nm01)) > *o.angle / 2;
      }
    }
    split_u = split_u && du < o.max_depth;
    split_v = split_v && dv < o.max_depth;
    if (!split_u && !split_v) {
      leaves.push_back(c);
      return;
    }
    // Integer cut positions (any, not only halves: the lattice lines and the
    // hanging-vertex fans keep neighbours conforming); cells stay >= 2 wide.
    const std::int64_t nx = split_u ? std::min(ku, c.sx / 2) : 1, ny = split_v ? std::min(kv, c.sy / 2) : 1;
    if (nx == 1 && ny == 1) {  // the lattice resolution is exhausted
      leaves.push_back(c);
      return;
    }
    for (std::int64_t b = 0; b < ny; ++b)
      for (std::int64_t a = 0; a < nx; ++a) {
        const std::int64_t x0 = c.X + c.sx * a / nx, x1 = c.X + c.sx * (a + 1) / nx;
        const std::int64_t y0 = c.Y + c.sy * b / ny, y1 = c.Y + c.sy * (b + 1) / ny;
        refine({x0, y0, x1 - x0, y1 - y0}, du + (nx > 1 ? 1 : 0), dv + (ny > 1 ? 1 : 0));
      }
  };
  for (std::int64_t a = 0; a < nsu; ++a)
    for (std::int64_t b = 0; b < nsv; ++b) refine({a * R, b * R, R, R}, 0, 0);
  // Vertices on every lattice line, so that a cell sees its neighbours' corners.
  std::map<std::int64_t, std::vector<std::int64_t>> horiz, vert;  // Y → Xs, X → Ys
  for (const Cell& c : leaves)
    for (const auto& [x, y] : {std::pair{c.X, c.Y}, std::pair{c.X + c.sx, c.Y}, std::pair{c.X, c.Y + c.sy},
                              std::pair{c.X + c.sx, c.Y + c.sy}}) {
      horiz[y].push_back(x);
      vert[x].push_back(y);
    }
  const Topology& t = B.weld.t;
  if (t.closed_u) {  // the seam lines X = 0 and X = Xmax are one line
    auto& a = vert[0];
    auto& b = vert[nsu * R];
    a.insert(a.end(), b.begin(), b.end());
    b = a;
  }
  if (t.closed_v) {
    auto& a = horiz[0];
    auto& b = horiz[nsv * R];
    a.insert(a.end(), b.begin(), b.end());
    b = a;
  }
  for (auto* m : {&horiz, &vert})
    for (auto& [k, v] : *m) {
      std::sort(v.begin(), v.end());
      v.erase(std::unique(v.begin(), v.end()), v.end());
    }
  auto between = [](const std::vector<std::int64_t>& v, std::int64_t lo, std::int64_t hi) {
    std::vector<std::int64_t> r;
    for (auto it = std::upper_bound(v.begin(), v.end(), lo); it != v.end() && *it < hi; ++it) r.push_back(*it);
    return r;
  };
  for (const Cell& c : leaves) {
    const std::int64_t x0 = c.X, y0 = c.Y, x1 = c.X + c.sx, y1 = c.Y + c.sy;
    std::vector<std::pair<std::int64_t, std::int64_t>> poly;
    poly.emplace_back(x0, y0);
    for (auto x : between(horiz[y0], x0, x1)) poly.emplace_back(x, y0);
    poly.emplace_back(x1, y0);
    for (auto y : between(vert[x1], y0, y1)) poly.emplace_back(x1, y);
    poly.emplace_back(x1, y1);
    {
      auto xs = between(horiz[y1], x0, x1);
      for (auto it = xs.rbegin(); it != xs.rend(); ++it) poly.emplace_back(*it, y1);
    }
    poly.emplace_back(x0, y1);
    {
      auto ys = between(vert[x0], y0, y1);
      for (auto it = ys.rbegin(); it != ys.rend(); ++it) poly.emplace_back(x0, *it);
    }
    std::vector<index_t> ids;
    for (const auto& [x, y] : poly) ids.push_back(B.vertex(x, y));
    if (ids.size() == 4) {
      B.quad(ids[0], ids[1], ids[2], ids[3]);
    } else {
      const index_t ctr = B.vertex(x0 + c.sx / 2, y0 + c.sy / 2);
      for (std::size_t k = 0; k < ids.size(); ++k) B.tri(ctr, ids[k], ids[(k + 1) % ids.size()]);
    }
  }
  return std::move(B.mesh);
}

Mesh tessellate(const BezierPatch& p, const TessellationOptions& o) { return tessellate(p.to_bspline(), o); }

Mesh tessellate_uniform(const BSplineSurface& s, int nu, int nv) {
  if (nu < 2 || nv < 2)
    fail(ErrorCode::InvalidArgument, "tessellate_uniform: need at least 2 samples per direction (samples_u={}, samples_v={})", nu,
         nv);
  // 2^26 vertices make 2^27 triangles (~3 GB with the vertices): more is an error, not an exhausted memory.
  if (static_cast<std::int64_t>(nu) * nv > (std::int64_t{1} << 26))
    fail(ErrorCode::InvalidArgument,
         "tessellate_uniform: samples_u * samples_v must be at most 2^26 = 67108864 (samples_u={}, samples_v={})", nu,
         nv);
  const Interval du = s.domain_u(), dv = s.domain_v();
  Builder B{s, Welder{detect(s), nu - 1, nv - 1},
            [&](std::int64_t i, std::int64_t j) {
              return vec2(i == nu - 1 ? du.hi : du.lo + du.width() * static_cast<double>(i) / (nu - 1),
                          j == nv - 1 ? dv.hi : dv.lo + dv.width() * static_cast<double>(j) / (nv - 1));
            },
            {}, {}};
  for (int i = 0; i + 1 < nu; ++i)
    for (int j = 0; j + 1 < nv; ++j)
      B.quad(B.vertex(i, j), B.vertex(i + 1, j), B.vertex(i + 1, j + 1), B.vertex(i, j + 1));
  return std::move(B.mesh);
}

}  // namespace geom
