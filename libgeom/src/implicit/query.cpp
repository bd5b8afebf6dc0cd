// Queries: bounds from intervals, classification, ray hits, mass properties.
#include <geom/implicit/query.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include <tbb/parallel_for.h>

#include <geom/core/error.hpp>

namespace geom {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::array<Box3, 8> split8(const Box3& b) {
  const vec3 c = b.center();
  std::array<Box3, 8> r;
  for (int i = 0; i < 8; ++i) {
    vec3 lo, hi;
    for (int k = 0; k < 3; ++k) {
      const bool upper = (i >> k) & 1;
      lo[k] = upper ? c[k] : b.min[k];
      hi[k] = upper ? b.max[k] : c[k];
    }
    r[static_cast<std::size_t>(i)] = Box3(lo, hi);
  }
  return r;
}

// Union of the cells (to `depth` levels) where the field may be negative.
void negative_hull(IntervalEvaluator& ev, const Tape& tape, const Box3& cell, int depth, Box3& hull) {
  if (hull.contains(cell)) return;
  ev.set_tape(tape);
  const Interval v = ev.eval(cell);
  if (v.lo >= 0.0) return;
  if (v.hi < 0.0 || depth == 0) {
    hull.expand(cell);
    return;
  }
  const Tape sub = ev.simplify();
  for (const Box3& c : split8(cell)) negative_hull(ev, sub, c, depth - 1, hull);
}

// True unless intervals prove the field >= 0 on every cell of `cell` (to
// `depth` levels); stops at the first cell that may be negative.
bool may_be_negative(IntervalEvaluator& ev, const Tape& tape, const Box3& cell, int depth) {
  ev.set_tape(tape);
  const Interval v = ev.eval(cell);
  if (v.lo >= 0.0) return false;
  if (v.hi < 0.0 || depth == 0) return true;
  const Tape sub = ev.simplify();
  for (const Box3& c : split8(cell))
    if (may_be_negative(ev, sub, c, depth - 1)) return true;
  return false;
}

}  // namespace

SolidBounds solid_bounds(const Solid& solid, double limit, int depth) {
  if (!(limit > 0.0) || !std::isfinite(limit))
    throw Error(ErrorCode::InvalidArgument, "solid_bounds: limit must be a positive number");
  if (depth < 1 || depth > 10)
    throw Error(ErrorCode::InvalidArgument,
                "solid_bounds: depth must be in [1, 10], got " + std::to_string(depth));
  Box3 search = intersection(solid.bounds_hint(), Box3(vec3(-limit), vec3(limit)));
  SolidBounds out;
  if (search.is_empty()) {
    out.box = Box3::empty();
    return out;
  }
  const Tape tape = compile(solid.field());
  IntervalEvaluator ev(tape);
  for (int round = 0; round < 64; ++round) {
    Box3 hull;
    negative_hull(ev, tape, search, depth, hull);
    if (hull.is_empty()) {
      out.box = Box3::empty();
      return out;
    }
    const bool same = hull == search;
    const double shrink = 1.0 - hull.diagonal() / search.diagonal();
    search = hull;
    if (same || shrink < 1e-4) break;
  }
  // The uniform rounds resolve a side only to (extent / 2^depth): when
  // another side reaches the limit, the finite sides stay that coarse. Bisect
  // each such side on slabs proved non-negative.
  const bool reaches_limit = glm::any(glm::lessThanEqual(search.min, vec3(-limit))) ||
                             glm::any(glm::greaterThanEqual(search.max, vec3(limit)));
  for (int k = 0; k < 3 && reaches_limit; ++k) {
    for (int side = 0; side < 2; ++side) {
      const double bound = side ? search.max[k] : search.min[k];
      if (std::fabs(bound) >= limit) continue;
      // empty_at: the slab from t to this side is proved free of the solid.
      double full = side ? search.min[k] : search.max[k], empty = bound;
      for (int it = 0; it < 80 && std::fabs(empty - full) > 1e-9 * (1.0 + std::fabs(empty)); ++it) {
        const double mid = 0.5 * (full + empty);
        Box3 slab = search;
        (side ? slab.min[k] : slab.max[k]) = mid;
        if (may_be_negative(ev, tape, slab, std::min(depth, 3))) full = mid;
        else empty = mid;
      }
      (side ? search.max[k] : search.min[k]) = empty;
    }
  }
  out.box = search;
  for (int k = 0; k < 3; ++k) {
    if (search.min[k] <= -limit) {
      out.box.min[k] = -kInf;
      out.bounded = false;
    }
    if (search.max[k] >= limit) {
      out.box.max[k] = kInf;
      out.bounded = false;
    }
  }
  return out;
}

Classification classify(const Solid& solid, const vec3& p, double tolerance) {
  GradientEvaluator g(compile(solid.field()));
  double v = 0.0;
  const vec3 grad = g.gradient(p, &v);
  const double len = glm::length(grad);
  if (std::fabs(v) <= tolerance * (len > 0 ? len : 1.0)) return Classification::Boundary;
  return v < 0.0 ? Classification::Inside : Classification::Outside;
}

vec3 normal(const Solid& solid, const vec3& p) {
  GradientEvaluator g(compile(solid.field()));
  const vec3 grad = g.gradient(p);
  const double len = glm::length(grad);
  return len > 0.0 ? grad / len : vec3(0.0);
}

// ------------------------------------------------------------ ray hits ----

RayCaster::RayCaster(const Tape& tape, const Box3& bounds)
    : interval_(tape), point_(tape), gradient_(tape), bounds_(bounds) {}

RayHit RayCaster::cast(const vec3& o, const vec3& d, const RayHitSettings& s) {
  RayHit hit;
  const double dl = glm::length(d);
  if (!(dl > 0.0) || !std::isfinite(dl))
    throw Error(ErrorCode::InvalidArgument, "ray_hit: the direction must be finite and non-zero");
  if (!std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.z))
    throw Error(ErrorCode::InvalidArgument, "ray_hit: the origin must be finite");
  if (!(s.tolerance > 0.0) || !std::isfinite(s.tolerance))
    throw Error(ErrorCode::InvalidArgument,
                "ray_hit: tolerance must be positive and finite (tolerance=" + std::to_string(s.tolerance) + ")");
  if (!(s.t_min <= s.t_max) || !std::isfinite(s.t_min) || std::isnan(s.t_max))
    throw Error(ErrorCode::InvalidArgument, "ray_hit: needs finite t_min <= t_max (t_min=" + std::to_string(s.t_min) +
                                                ", t_max=" + std::to_string(s.t_max) + ")");
  double t0 = s.t_min, t1 = s.t_max;
  if (!bounds_.is_empty() && bounds_.is_finite()) {
    // Slab clipping against the (slightly padded) bounds.
    const Box3 b = bounds_.padded(1e-9 * (1.0 + bounds_.diagonal()));
    for (int k = 0; k < 3; ++k) {
      if (d[k] == 0.0) {
        if (o[k] < b.min[k] || o[k] > b.max[k]) return hit;
        continue;
      }
      double ta = (b.min[k] - o[k]) / d[k], tb = (b.max[k] - o[k]) / d[k];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!(t0 <= t1)) return hit;
  }
  if (!std::isfinite(t1)) t1 = t0 + 1e6;  // unbounded: search a long way
  const double tol_t = s.tolerance / dl;
  const auto at = [&](double t) { return o + t * d; };
  const auto f = [&](double t) { return point_.eval(at(t)); };

  struct Seg {
    double a, b;
  };
  std::vector<Seg> stack{{t0, t1}};
  std::size_t steps = 0;
  double found = kInf;
  while (!stack.empty() && steps++ < s.max_steps) {
    const Seg g = stack.back();
    stack.pop_back();
    const vec3 pa = at(g.a), pb = at(g.b);
    const Interval v = interval_.eval(Interval(std::min(pa.x, pb.x), std::max(pa.x, pb.x)),
                                      Interval(std::min(pa.y, pb.y), std::max(pa.y, pb.y)),
                                      Interval(std::min(pa.z, pb.z), std::max(pa.z, pb.z)));
    if (v.lo > 0.0 || v.hi < 0.0) continue;
    // (A tolerance below the spacing of doubles at t ends the splits there.)
    if (const double m = 0.5 * (g.a + g.b); g.b - g.a > tol_t && g.a < m && m < g.b) {
      stack.push_back({m, g.b});
      stack.push_back({g.a, m});
      continue;
    }
    // Finest segment that may hold a zero.
    const double fa = f(g.a), fb = f(g.b);
    if ((fa < 0.0) != (fb < 0.0)) {
      double a = g.a, b = g.b, va = fa;
      for (int i = 0; i < 60 && b - a > 0.25 * tol_t; ++i) {
        const double m = 0.5 * (a + b);
        const double vm = f(m);
        if ((vm < 0.0) == (va < 0.0)) {
          a = m;
          va = vm;
        } else {
          b = m;
        }
      }
      found = 0.5 * (a + b);  // within tolerance of the crossing
      break;
    }
    // No sign change: a tangent (touching) ray if the field reaches zero here.
    const double m = 0.5 * (g.a + g.b);
    double vm = 0.0;
    const vec3 grad = gradient_.gradient(at(m), &vm);
    const double gl = glm::length(grad);
    if (std::fabs(vm) <= 4.0 * s.tolerance * (gl > 0 ? gl : 1.0) || fa == 0.0 || fb == 0.0) {
      found = fa == 0.0 ? g.a : (fb == 0.0 ? g.b : m);
      break;
    }
  }
  if (!std::isfinite(found)) return hit;
  hit.hit = true;
  hit.t = found;
  hit.point = at(found);
  const vec3 grad = gradient_.gradient(hit.point);
  const double gl = glm::length(grad);
  hit.normal = gl > 0.0 ? grad / gl : vec3(0.0);
  return hit;
}

std::vector<RayHit> ray_hits(const Solid& solid, std::span<const vec3> origins,
                             std::span<const vec3> directions, const RayHitSettings& settings) {
  if (origins.size() != directions.size())
    throw Error(ErrorCode::InvalidArgument,
                "ray_hits: origins and directions must have the same length (" +
                    std::to_string(origins.size()) + " and " + std::to_string(directions.size()) +
                    ")");
  const Tape tape = compile(solid.field());
  const SolidBounds b = solid_bounds(solid);
  std::vector<RayHit> out(origins.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, origins.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      RayCaster caster(tape, b.box);
                      for (std::size_t i = r.begin(); i < r.end(); ++i)
                        out[i] = caster.cast(origins[i], directions[i], settings);
                    });
  return out;
}

// ------------------------------------------------------ mass properties ----

namespace {

struct Moments {
  double m0 = 0.0;
  vec3 m1{0.0};
  mat3 m2{0.0};  // ∫ p pᵀ
  void add_box(const Box3& b, double fraction = 1.0) {
    const vec3 s = b.size(), c = b.center();
    const double v = s.x * s.y * s.z * fraction;
    m0 += v;
    m1 += v * c;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m2[i][j] += v * (c[i] * c[j] + (i == j ? s[i] * s[i] / 12.0 : 0.0));
  }
  void add(const Moments& o) {
    m0 += o.m0;
    m1 += o.m1;
    m2 += o.m2;
  }
};

struct Cell {
  Box3 box;
  Tape tape;
};

}  // namespace

SolidMassProperties mass_properties(const Solid& solid, const MassSettings& settings) {
  if (!(settings.tolerance > 0.0))
    throw Error(ErrorCode::InvalidArgument, "mass_properties: tolerance must be positive");
  if (settings.max_depth < 1 || settings.max_depth > 12)
    throw Error(ErrorCode::InvalidArgument,
                "mass_properties: max_depth must be in [1, 12], got " +
                    std::to_string(settings.max_depth));
  Box3 bounds = settings.bounds;
  if (bounds.is_empty()) {
    const SolidBounds sb = solid_bounds(solid);
    if (!sb.bounded)
      throw Error(ErrorCode::InvalidArgument,
                  "mass_properties: the solid is unbounded; intersect it with a bounded solid "
                  "or give bounds");
    if (sb.box.is_empty()) return {};  // an empty solid: all moments zero
    bounds = sb.box;
  }
  if (!bounds.is_finite())
    throw Error(ErrorCode::InvalidArgument, "mass_properties: bounds must be finite");
  ProgressReporter progress(settings.progress, settings.cancel);
  progress.phase("integrating", 0.0, 1.0);

  SolidMassProperties out;
  Moments inside;  // cells proved inside so far
  std::vector<Cell> boundary{{bounds, compile(solid.field())}};
  double previous = std::numeric_limits<double>::quiet_NaN();
  constexpr int kSub = 4;  // sub-grid per boundary cell
  for (int level = 0; level <= settings.max_depth; ++level) {
    progress.update(static_cast<double>(level) / (settings.max_depth + 1));
    // Classify the current cells' children (level > 0) in parallel, in
    // fixed chunks so that the sums are the same for any number of threads.
    if (level > 0) {
      const std::size_t n = boundary.size();
      std::vector<std::array<signed char, 8>> kind(n);
      std::vector<std::array<Tape, 8>> tapes(n);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 64), [&](const auto& r) {
        IntervalEvaluator ev(boundary[r.begin()].tape);
        for (std::size_t i = r.begin(); i < r.end(); ++i) {
          const auto kids = split8(boundary[i].box);
          for (int c = 0; c < 8; ++c) {
            ev.set_tape(boundary[i].tape);
            const Interval v = ev.eval(kids[static_cast<std::size_t>(c)]);
            signed char k = 0;
            if (v.hi < 0.0) k = 1;
            else if (v.lo < 0.0) {
              k = 2;
              tapes[i][static_cast<std::size_t>(c)] = ev.simplify();
            }
            kind[i][static_cast<std::size_t>(c)] = k;
          }
        }
      });
      std::vector<Cell> next;
      for (std::size_t i = 0; i < n; ++i) {
        const auto kids = split8(boundary[i].box);
        for (int c = 0; c < 8; ++c) {
          const auto ci = static_cast<std::size_t>(c);
          if (kind[i][ci] == 1) inside.add_box(kids[ci]);
          else if (kind[i][ci] == 2) next.push_back({kids[ci], std::move(tapes[i][ci])});
        }
      }
      boundary = std::move(next);
      progress.check();
    }
    // Estimate: sub-grid samples of the boundary cells.
    const std::size_t n = boundary.size();
    constexpr std::size_t kChunk = 256;
    std::vector<Moments> partial((n + kChunk - 1) / kChunk);
    tbb::parallel_for(std::size_t(0), partial.size(), [&](std::size_t chunk) {
      if (boundary.empty()) return;
      PointEvaluator ev(boundary[chunk * kChunk].tape);
      std::vector<vec3> pts(kSub * kSub * kSub);
      std::vector<double> vals(pts.size());
      Moments m;
      for (std::size_t i = chunk * kChunk; i < std::min(n, (chunk + 1) * kChunk); ++i) {
        const Box3& b = boundary[i].box;
        const vec3 step = b.size() / double(kSub);
        std::size_t q = 0;
        for (int a = 0; a < kSub; ++a)
          for (int bb = 0; bb < kSub; ++bb)
            for (int c = 0; c < kSub; ++c)
              pts[q++] = b.min + step * vec3(c + 0.5, bb + 0.5, a + 0.5);
        ev.set_tape(boundary[i].tape);
        ev.eval(pts, vals);
        // Occupancy of a sample's sub-cell, 1/2 − f / (Σ |∂f/∂xᵢ| stepᵢ)
        // clipped to [0, 1], with the partial derivatives from differences
        // on the sub-grid: the signed distance to the surface over the
        // cell's width along the normal. Exact when the surface is a plane
        // across a column of samples, O(h²) for smooth surfaces, where a 0/1
        // count errs by O(h) whenever the surface is not aligned with the grid.
        const auto at = [&](int a, int bb, int c) {
          return vals[static_cast<std::size_t>((a * kSub + bb) * kSub + c)];
        };
        const auto diff = [&](int i, double vm, double v0, double vp) {
          return i == 0 ? vp - v0 : i == kSub - 1 ? v0 - vm : 0.5 * (vp - vm);
        };
        for (int a = 0; a < kSub; ++a)
          for (int bb = 0; bb < kSub; ++bb)
            for (int c = 0; c < kSub; ++c) {
              const double v = at(a, bb, c);
              const double gx = diff(c, c > 0 ? at(a, bb, c - 1) : v, v, c + 1 < kSub ? at(a, bb, c + 1) : v);
              const double gy = diff(bb, bb > 0 ? at(a, bb - 1, c) : v, v, bb + 1 < kSub ? at(a, bb + 1, c) : v);
              const double gz = diff(a, a > 0 ? at(a - 1, bb, c) : v, v, a + 1 < kSub ? at(a + 1, bb, c) : v);
              // Differences are already per sub-cell step: Σ |∂f/∂xᵢ| stepᵢ.
              const double width = std::fabs(gx) + std::fabs(gy) + std::fabs(gz);
              double occupied = v < 0.0 ? 1.0 : 0.0;
              if (width > 0.0 && std::isfinite(width) && std::isfinite(v))
                occupied = std::clamp(0.5 - v / width, 0.0, 1.0);
              if (occupied > 0.0) {
                const vec3 p = b.min + step * vec3(c + 0.5, bb + 0.5, a + 0.5);
                m.add_box(Box3(p - 0.5 * step, p + 0.5 * step), occupied);
              }
            }
      }
      partial[chunk] = m;
    });
    Moments total = inside;
    for (const auto& m : partial) total.add(m);
    out.volume = total.m0;
    out.depth = level;
    if (total.m0 > 0.0) {
      out.centroid = total.m1 / total.m0;
      const mat3 cov = total.m2 - total.m0 * glm::outerProduct(out.centroid, out.centroid);
      const double tr = cov[0][0] + cov[1][1] + cov[2][2];
      out.inertia = mat3(tr) - cov;
    }
    const double err = std::fabs(total.m0 - previous);
    out.volume_error = std::isfinite(err) ? err : total.m0;
    if (boundary.empty()) {
      out.volume_error = 0.0;
      break;
    }
    if (level >= 3 && err <= settings.tolerance * std::fabs(total.m0)) break;
    previous = total.m0;
  }
  progress.finish();
  return out;
}

}  // namespace geom
