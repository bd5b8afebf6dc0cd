// Geometry from turtle segments: swept tubes with mitred joints (Mesh) and
// a blobby solid over the branch chains (Solid).
#include <geom/procedural/lsystem.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <geom/core/error.hpp>
#include <geom/implicit/expr.hpp>
#include "core/format_impl.hpp"

namespace geom {

namespace {

using detail::num;

bool finite(const vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void check_segments(const char* where, std::span<const TurtleSegment> segs) {
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const auto& s = segs[i];
    if (!finite(s.a) || !finite(s.b) || !std::isfinite(s.radius_a) || !std::isfinite(s.radius_b))
      throw Error(ErrorCode::InvalidArgument,
                  std::string(where) + ": segment " + std::to_string(i) + " has a non-finite point or radius");
    if (s.radius_a < 0.0 || s.radius_b < 0.0)
      throw Error(ErrorCode::InvalidArgument, std::string(where) + ": segment " + std::to_string(i) +
                                                  " has a negative radius (" + num(s.radius_a) + ", " +
                                                  num(s.radius_b) + ")");
  }
}

/// next[i]: the same-depth segment continuing segment i from its end point
/// (or -1); only segments for which usable[i] holds take part.
std::vector<std::int64_t> continuations(std::span<const TurtleSegment> segs, const std::vector<char>& usable,
                                        std::vector<char>& has_prev) {
  const auto n = static_cast<std::int64_t>(segs.size());
  std::vector<std::int64_t> next(segs.size(), -1);
  has_prev.assign(segs.size(), 0);
  for (std::int64_t i = 0; i < n; ++i) {
    const auto& s = segs[static_cast<std::size_t>(i)];
    const std::int64_t p = s.parent;
    if (!usable[static_cast<std::size_t>(i)] || p < 0 || p >= n || p == i) continue;
    const auto& ps = segs[static_cast<std::size_t>(p)];
    if (!usable[static_cast<std::size_t>(p)] || ps.depth != s.depth || ps.b != s.a) continue;
    if (next[static_cast<std::size_t>(p)] >= 0) continue;
    next[static_cast<std::size_t>(p)] = i;
    has_prev[static_cast<std::size_t>(i)] = 1;
  }
  return next;
}

/// A unit vector perpendicular to unit d.
vec3 any_perpendicular(const vec3& d) {
  const vec3 ax = std::abs(d.x) <= std::abs(d.y) && std::abs(d.x) <= std::abs(d.z) ? vec3(1, 0, 0)
                  : std::abs(d.y) <= std::abs(d.z)                                ? vec3(0, 1, 0)
                                                                                  : vec3(0, 0, 1);
  return glm::normalize(glm::cross(d, ax));
}

/// The minimal rotation taking unit a to unit b (a·b > −1), applied to v.
vec3 transport(const vec3& a, const vec3& b, const vec3& v) {
  const vec3 w = glm::cross(a, b);
  const double c = glm::dot(a, b);
  return v * c + glm::cross(w, v) + w * (glm::dot(w, v) / (1.0 + c));
}

/// Sweep one chain of points with ring radii into `m` (closed, capped).
void sweep(const std::vector<vec3>& pts, const std::vector<double>& radii, int sides, Mesh& m) {
  const std::size_t np = pts.size();
  std::vector<vec3> dirs(np - 1);
  for (std::size_t j = 0; j + 1 < np; ++j) dirs[j] = glm::normalize(pts[j + 1] - pts[j]);
  const auto base = static_cast<index_t>(m.positions.size());
  vec3 n = any_perpendicular(dirs[0]);
  const double two_pi = 2.0 * std::numbers::pi;
  for (std::size_t j = 0; j < np; ++j) {
    // The ring at point j uses the frame of the segment arriving there (the
    // first segment at j = 0), projected along it onto the bisector plane.
    const vec3 d = dirs[j == 0 ? 0 : j - 1];
    const vec3 b = glm::cross(d, n);
    const bool joint = j > 0 && j + 1 < np;
    const vec3 mid = joint ? glm::normalize(dirs[j - 1] + dirs[j]) : d;
    for (int k = 0; k < sides; ++k) {
      const double phi = two_pi * k / sides;
      vec3 o = radii[j] * (std::cos(phi) * n + std::sin(phi) * b);
      if (joint) o -= d * (glm::dot(o, mid) / glm::dot(d, mid));
      m.positions.push_back(pts[j] + o);
    }
    if (joint) {
      n = transport(dirs[j - 1], dirs[j], n);
      n = glm::normalize(n - glm::dot(n, dirs[j]) * dirs[j]);
    }
  }
  const auto ring = [&](std::size_t j, int k) {
    return base + static_cast<index_t>(j * static_cast<std::size_t>(sides) + static_cast<std::size_t>(k % sides));
  };
  for (std::size_t j = 0; j + 1 < np; ++j)
    for (int k = 0; k < sides; ++k) {
      m.triangles.push_back({ring(j, k), ring(j, k + 1), ring(j + 1, k + 1)});
      m.triangles.push_back({ring(j, k), ring(j + 1, k + 1), ring(j + 1, k)});
    }
  const auto c0 = static_cast<index_t>(m.positions.size());
  m.positions.push_back(pts[0]);
  const auto c1 = static_cast<index_t>(m.positions.size());
  m.positions.push_back(pts[np - 1]);
  for (int k = 0; k < sides; ++k) {
    m.triangles.push_back({c0, ring(0, k + 1), ring(0, k)});
    m.triangles.push_back({c1, ring(np - 1, k), ring(np - 1, k + 1)});
  }
}

/// A branch chain's density and the box outside which it is zero.
struct Chain {
  Expr density;
  Box3 box;
};

/// Sum of the densities of chains[begin, end) as a bounding-volume tree:
/// every node is select(box field, sum of its children, 0), so that the
/// interval pass of the tessellator drops whole groups of chains far from a
/// cell (a plain sum keeps every term in every cell). Reorders the range.
Expr density_tree(std::vector<Chain>& chains, std::size_t begin, std::size_t end) {
  if (end - begin == 1) return chains[begin].density;
  Box3 box;
  for (std::size_t i = begin; i < end; ++i) box.expand(chains[i].box);
  Expr total;
  if (end - begin <= 4) {
    std::vector<Expr> terms;
    for (std::size_t i = begin; i < end; ++i) terms.push_back(chains[i].density);
    total = sum(std::span<const Expr>(terms));
  } else {
    // Median split along the longest axis of the centres.
    Box3 centres;
    for (std::size_t i = begin; i < end; ++i) centres.expand(chains[i].box.center());
    const int axis = centres.longest_axis();
    const std::size_t mid = begin + (end - begin) / 2;
    std::nth_element(chains.begin() + static_cast<std::ptrdiff_t>(begin), chains.begin() + static_cast<std::ptrdiff_t>(mid),
                     chains.begin() + static_cast<std::ptrdiff_t>(end), [axis](const Chain& p, const Chain& q) {
                       return p.box.center()[axis] < q.box.center()[axis];
                     });
    total = density_tree(chains, begin, mid) + density_tree(chains, mid, end);
  }
  // Box field max(|p − c| − h) < 0 inside the box (Chebyshev distance).
  const vec3 c = box.center(), h = 0.5 * box.size();
  const Expr inside = max(max(abs(x() - Expr(c.x)) - Expr(h.x), abs(y() - Expr(c.y)) - Expr(h.y)),
                          abs(z() - Expr(c.z)) - Expr(h.z));
  return select(inside, total, Expr(0.0));
}

}  // namespace

Mesh tubes(std::span<const TurtleSegment> segs, const TubeSettings& settings) {
  if (settings.sides < 3)
    throw Error(ErrorCode::InvalidArgument, "tubes: sides must be >= 3, got " + std::to_string(settings.sides));
  if (!(settings.max_joint_angle >= 0.0 && settings.max_joint_angle < 180.0))
    throw Error(ErrorCode::InvalidArgument,
                "tubes: max_joint_angle must be in [0, 180) degrees, got " + num(settings.max_joint_angle));
  check_segments("tubes", segs);
  std::vector<char> usable(segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i)
    usable[i] = glm::length(segs[i].b - segs[i].a) > 0.0 && std::max(segs[i].radius_a, segs[i].radius_b) > 0.0;
  std::vector<char> has_prev;
  const auto next = continuations(segs, usable, has_prev);
  const double max_angle = settings.max_joint_angle * std::numbers::pi / 180.0;
  const auto radius = [](double r, double other) { return r > 0.0 ? r : other; };

  Mesh m;
  std::vector<vec3> pts;
  std::vector<double> radii;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (!usable[i] || has_prev[i]) continue;
    std::int64_t cur = static_cast<std::int64_t>(i);
    while (cur >= 0) {
      // One tube from cur along the continuations while the joints are fine.
      const auto& s0 = segs[static_cast<std::size_t>(cur)];
      pts.assign({s0.a, s0.b});
      radii.assign({radius(s0.radius_a, s0.radius_b), radius(s0.radius_b, s0.radius_a)});
      std::int64_t nx = next[static_cast<std::size_t>(cur)];
      while (nx >= 0) {
        const auto& sp = segs[static_cast<std::size_t>(cur)];
        const auto& sn = segs[static_cast<std::size_t>(nx)];
        const vec3 d0 = sp.b - sp.a, d1 = sn.b - sn.a;
        const double l0 = glm::length(d0), l1 = glm::length(d1);
        const double theta = std::acos(std::clamp(glm::dot(d0, d1) / (l0 * l1), -1.0, 1.0));
        const double r_end = radius(sp.radius_b, sp.radius_a), r_start = radius(sn.radius_a, sn.radius_b);
        const double r = std::max(r_end, r_start);
        const bool ok = theta <= max_angle && r * std::tan(0.5 * theta) < 0.5 * std::min(l0, l1) &&
                        std::abs(r_end - r_start) <= 1e-12 * r;
        if (!ok) break;
        pts.push_back(sn.b);
        radii.push_back(radius(sn.radius_b, sn.radius_a));
        cur = nx;
        nx = next[static_cast<std::size_t>(cur)];
      }
      sweep(pts, radii, settings.sides, m);
      cur = nx;
    }
  }
  return m;
}

Mesh leaves(std::span<const std::vector<vec3>> polygons, double thickness) {
  if (!(thickness > 0.0) || !std::isfinite(thickness))
    throw Error(ErrorCode::InvalidArgument, "leaves: thickness must be a positive number, got " + num(thickness));
  Mesh m;
  for (std::size_t k = 0; k < polygons.size(); ++k) {
    const auto& poly = polygons[k];
    for (std::size_t i = 0; i < poly.size(); ++i)
      if (!finite(poly[i]))
        throw Error(ErrorCode::InvalidArgument,
                    "leaves: vertex " + std::to_string(i) + " of polygon " + std::to_string(k) + " is not finite");
    if (poly.size() < 3) continue;
    // Newell normal (twice the vector area) and the vertex centroid.
    vec3 n(0.0), c(0.0);
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const vec3& p = poly[i];
      const vec3& q = poly[(i + 1) % poly.size()];
      n += vec3((p.y - q.y) * (p.z + q.z), (p.z - q.z) * (p.x + q.x), (p.x - q.x) * (p.y + q.y));
      c += p;
    }
    c /= static_cast<double>(poly.size());
    const double len = glm::length(n);
    if (!(len > 0.0)) continue;
    const vec3 h = n * (0.5 * thickness / len);
    const auto base = static_cast<index_t>(m.positions.size());
    const auto k_n = static_cast<index_t>(poly.size());
    for (const vec3& p : poly) m.positions.push_back(p + h);  // top: base + i
    for (const vec3& p : poly) m.positions.push_back(p - h);  // bottom: base + k_n + i
    const index_t ct = base + 2 * k_n, cb = ct + 1;
    m.positions.push_back(c + h);
    m.positions.push_back(c - h);
    for (index_t i = 0; i < k_n; ++i) {
      const index_t j = (i + 1) % k_n;
      m.triangles.push_back({ct, base + i, base + j});
      m.triangles.push_back({cb, base + k_n + j, base + k_n + i});
      m.triangles.push_back({base + k_n + i, base + k_n + j, base + j});
      m.triangles.push_back({base + k_n + i, base + j, base + i});
    }
  }
  return m;
}

Solid branch_solid(std::span<const TurtleSegment> segs, const BranchSolidSettings& settings) {
  if (!(settings.min_radius >= 0.0) || !std::isfinite(settings.min_radius))
    throw Error(ErrorCode::InvalidArgument,
                "branch_solid: min_radius must be finite and >= 0, got " + num(settings.min_radius));
  check_segments("branch_solid", segs);
  std::vector<char> usable(segs.size());
  std::vector<double> radius(segs.size());
  for (std::size_t i = 0; i < segs.size(); ++i) {
    radius[i] = std::max(0.5 * (segs[i].radius_a + segs[i].radius_b), settings.min_radius);
    usable[i] = glm::length(segs[i].b - segs[i].a) > 0.0 && radius[i] > 0.0;
  }
  std::vector<char> has_prev;
  const auto next = continuations(segs, usable, has_prev);
  std::vector<Chain> chains;
  std::vector<Expr> terms;
  Box3 hint;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    if (!usable[i] || has_prev[i]) continue;
    terms.clear();
    Box3 box;
    for (std::int64_t cur = static_cast<std::int64_t>(i); cur >= 0; cur = next[static_cast<std::size_t>(cur)]) {
      const auto& s = segs[static_cast<std::size_t>(cur)];
      const double R = 2.0 * radius[static_cast<std::size_t>(cur)];  // Wyvill F(R/2) = 1/2 exactly
      terms.push_back(square(skeleton_distance(Skeleton::segment(s.a, s.b, R))) * Expr(1.0 / (R * R)));
      box.expand(Box3(glm::min(s.a, s.b), glm::max(s.a, s.b)).padded(R));
    }
    // Density of the chain: Wyvill falloff of the smallest normalized squared
    // distance, i.e. the largest of its segments' densities (no swelling at
    // the joints of a chain, unlike a sum).
    const Expr t = min(min(std::span<const Expr>(terms)), Expr(1.0));
    chains.push_back({((Expr(-4.0 / 9.0) * t + Expr(17.0 / 9.0)) * t - Expr(22.0 / 9.0)) * t + Expr(1.0), box});
    hint.expand(box);
  }
  if (chains.empty())
    throw Error(ErrorCode::InvalidArgument, "branch_solid: no segment with positive length and radius (of " +
                                                std::to_string(segs.size()) + " segments)");
  return Solid(Expr(0.5) - density_tree(chains, 0, chains.size()), hint);
}

}  // namespace geom
