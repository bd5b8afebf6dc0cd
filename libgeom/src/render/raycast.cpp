// The ray caster: primary rays through the shared camera, the shared shader
// with shadow rays, adaptive supersampling of the pixels that need it, and
// the shared reconstruction.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <tbb/enumerable_thread_specific.h>

#include <geom/core/error.hpp>
#include <geom/render/render.hpp>

#include "render/render_impl.hpp"

namespace geom {

namespace {

constexpr int kTile = 16;   // pixels
constexpr int kSlabs = 32;  // depth slabs per tile

// Parameter range of `ray` inside `box` (slab test); false if it misses.
bool clip_to_box(const Ray& ray, const Box3& box, double& t0, double& t1) {
  t0 = 0.0;
  t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double o = ray.origin[a], d = ray.direction[a];
    if (d == 0.0) {
      if (o < box.min[a] || o > box.max[a]) return false;
      continue;
    }
    double ta = (box.min[a] - o) / d, tb = (box.max[a] - o) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

// What the ray through one image point sees.
struct Trace {
  bool hit = false;
  double t = 0.0;
  vec3 normal{0.0};
  unsigned blocked = 0;  // bit i: light i shadowed (first 32 lights)
  vec4 color{0.0};
};

// Whether two neighbouring pixel centres see different things, so that the
// pixels between them need all their samples.
bool differ(const Trace& a, const Trace& b, double depth_jump) {
  if (a.hit != b.hit || a.blocked != b.blocked) return true;
  const vec4 d = glm::abs(a.color - b.color);
  if (std::max({d.r, d.g, d.b, d.a}) > 0.04) return true;
  if (!a.hit) return false;
  if (std::fabs(a.t - b.t) > depth_jump) return true;
  return glm::dot(a.normal, b.normal) < 0.94;  // about 20 degrees
}

class Caster {
 public:
  Caster(const HitFunctionFactory& make_hit, const Box3& bounds, const Camera& camera,
         const RenderSettings& s)
      : make_hit_(make_hit), bounds_(bounds), cam_(camera), s_(s), k_(s.samples.k),
        sw_(static_cast<long long>(s.width) * s.samples.k),
        ctx_(detail::make_shade_context(s, camera, bounds)),
        scale_(std::max(bounds.diagonal(), 1e-300)),
        // Shadow rays start a little off the surface: well above the hit
        // tolerance, well below anything visible.
        eps_(std::max(1e-5, 20.0 * s.hit_tolerance) * scale_),
        padded_(bounds.padded(1e-9 * scale_)),
        shadow_hits_([this] { return make_hit_(padded_); }) {
    // Depth range of the bounds along the view direction.
    dmin_ = std::numeric_limits<double>::infinity();
    dmax_ = -dmin_;
    for (int i = 0; i < 8; ++i) {
      const double d = glm::dot(bounds.corner(i) - cam_.eye(), cam_.forward());
      dmin_ = std::min(dmin_, d);
      dmax_ = std::max(dmax_, d);
    }
  }

  Image run() {
    ProgressReporter progress(s_.progress, s_.cancel);
    progress.phase("ray cast", 0.0, 0.95);
    samples_.assign(static_cast<std::size_t>(sw_ * s_.height * k_ * 4), 0.0f);
    const detail::TileGrid grid(s_.width, s_.height, kTile);
    detail::parallel_tiles(grid, progress, [&](int t) { tile(grid, t); });
    progress.phase("filter", 0.95, 1.0);
    Image img = reconstruct(samples_, s_.width, s_.height, s_.samples, s_.filter,
                            s_.transparent_background ? 4 : 3);
    progress.finish();
    return img;
  }

 private:
  // Box holding every point that primary rays through the pixel rectangle
  // [x0, x1] × [y0, y1] can reach inside the bounds: the hull of the four
  // corner rays between the depth planes of the bounds, clipped to them.
  [[nodiscard]] Box3 region(double x0, double y0, double x1, double y1, double d0, double d1) const {
    const bool persp = cam_.projection() == Projection::Perspective;
    Box3 r;
    for (double x : {x0, x1})
      for (double y : {y0, y1}) {
        const Ray ray = cam_.ray(x, y, s_.width, s_.height);
        const double f = glm::dot(ray.direction, cam_.forward());
        for (double d : {d0, d1}) {
          const double t = persp ? d / f : d - cam_.near();
          r.expand(ray.at(std::max(t, 0.0)));
        }
      }
    return intersection(r.padded(1e-6 * scale_), padded_);
  }

  // A depth slab of a tile's frustum, with the hit function for its region.
  struct Slab {
    double d0, d1;
    HitFunction hit;
  };

  // Parameter of the ray at view depth d.
  [[nodiscard]] double t_at_depth(const Ray& ray, double d) const {
    if (cam_.projection() == Projection::Orthographic) return d - cam_.near();
    return d / std::max(glm::dot(ray.direction, cam_.forward()), 1e-12);
  }

  // slabs: the non-empty depth slabs of the tile, front to back;
  // shadow[i]: hit function for shadow rays towards light i from the tile's
  // surface points (empty: nothing can block it); ground: whole bounds.
  Trace trace(const std::vector<Slab>& slabs, const std::vector<HitFunction>& shadow, HitFunction& ground_hit,
              const vec2& pos) const {
    Trace tr;
    const Ray ray = cam_.ray(pos.x, pos.y, s_.width, s_.height);
    auto first_hit = [&](const HitFunction& hit, const Ray& r, double t_min, double t_max, SurfaceHit& h) {
      double t0, t1;
      if (!clip_to_box(r, padded_, t0, t1)) return false;
      t0 = std::max(t0, t_min);
      t1 = std::min(t1, t_max);
      if (t0 > t1) return false;
      return hit(r, t0, t1, h);
    };
    SurfaceHit h;
    const double t_max = cam_.projection() == Projection::Perspective
                             ? cam_.far() / std::max(glm::dot(ray.direction, cam_.forward()), 1e-12)
                             : cam_.far() - cam_.near();
    bool found = false;
    const double overlap = 1e-7 * scale_;  // inside the regions' padding
    for (const Slab& slab : slabs) {
      const double ta = std::max(0.0, t_at_depth(ray, slab.d0) - overlap);
      const double tb = std::min(t_max, t_at_depth(ray, slab.d1) + overlap);
      if (ta <= tb && first_hit(slab.hit, ray, ta, tb, h)) {
        found = true;
        break;
      }
    }
    if (found) {
      const vec3 p = ray.at(h.t);
      vec3 n = h.normal;
      const double l = glm::length(n);
      n = l > 0.0 && std::isfinite(l) ? n / l : -ray.direction;
      if (glm::dot(n, ray.direction) > 0.0) n = -n;
      auto blocked = [&](std::size_t i, const vec3& q, const vec3& nn, const vec3& dir, double dist) {
        if (!s_.shadows || !shadow[i]) return false;
        SurfaceHit sh;
        const bool b = first_hit(shadow[i], Ray{q + eps_ * nn, dir}, 0.0, dist, sh);
        if (b && i < 32) tr.blocked |= 1u << i;
        return b;
      };
      tr.hit = true;
      tr.t = h.t;
      tr.normal = n;
      tr.color = vec4(detail::shade(ctx_, p, n, -ray.direction, blocked), 1.0);
      return tr;
    }
    auto ground = [&](const vec3& g) {
      if (!ground_hit) return 0.0;
      double dist;
      const vec3 l = detail::towards_light(ctx_.lights.front(), g, dist);
      SurfaceHit sh;
      return first_hit(ground_hit, Ray{g, l}, 0.0, dist, sh) ? 1.0 : 0.0;
    };
    tr.color = detail::background(ctx_, ray, ground);
    return tr;
  }

  void tile(const detail::TileGrid& grid, int t) {
    const int tx = t % grid.nx, ty = t / grid.nx;
    const int px0 = tx * kTile, py0 = ty * kTile;
    const int px1 = std::min(s_.width, px0 + kTile), py1 = std::min(s_.height, py0 + kTile);
    // The tile grown by one pixel: centre rays of the neighbours decide
    // which pixels need all their samples.
    const int ex0 = std::max(0, px0 - 1), ey0 = std::max(0, py0 - 1);
    const int ex1 = std::min(s_.width, px1 + 1), ey1 = std::min(s_.height, py1 + 1);
    // Depth slabs of the tile's frustum: each asks the factory for a hit
    // function of its (small, nearly cubic) region, which proves most slabs
    // empty and shortens the tape of the others.
    const bool persp = cam_.projection() == Projection::Perspective;
    const double dlo = std::max(dmin_, persp ? 0.0 : cam_.near()), dhi = std::max(dmax_, dlo);
    std::vector<Slab> slabs;
    Box3 reached;  // hull of the non-empty slab regions
    for (int i = 0; i < kSlabs; ++i) {
      const double d0 = dlo + (dhi - dlo) * i / kSlabs, d1 = dlo + (dhi - dlo) * (i + 1) / kSlabs;
      const Box3 reg = region(ex0, ey0, ex1, ey1, d0, d1);
      if (reg.is_empty()) continue;
      HitFunction h = make_hit_(reg);
      if (!h) continue;  // the factory proved the region empty
      slabs.push_back({d0, d1, std::move(h)});
      reached.expand(reg);
    }
    HitFunction& ground_hit = shadow_hits_.local();
    // Shadow rays leave the tile's surface points towards each light: they
    // stay in the hull of the reached region and its sweep towards the light.
    std::vector<HitFunction> shadow(ctx_.lights.size());
    if (s_.shadows && !reached.is_empty())
      for (std::size_t i = 0; i < ctx_.lights.size(); ++i) {
        const detail::ResolvedLight& l = ctx_.lights[i];
        const Box3 start = reached.padded(2.0 * eps_);
        Box3 sweep = start;
        if (l.directional) {
          sweep.expand(Box3(start.min + 2.0 * scale_ * l.v, start.max + 2.0 * scale_ * l.v));
        } else {
          sweep.expand(l.v);
        }
        const Box3 sr = intersection(sweep, padded_);
        if (!sr.is_empty()) shadow[i] = make_hit_(sr);
      }
    const std::vector<Slab>& prim = slabs;
    auto put = [&](long long sx, long long sy, const vec4& c) {
      detail::put_sample(samples_, static_cast<std::size_t>(sy * sw_ + sx), c);
    };
    if (!s_.adaptive || k_ == 1) {
      for (long long sy = static_cast<long long>(py0) * k_; sy < static_cast<long long>(py1) * k_; ++sy)
        for (long long sx = static_cast<long long>(px0) * k_; sx < static_cast<long long>(px1) * k_; ++sx)
          put(sx, sy, trace(prim, shadow, ground_hit, s_.samples.position(sx, sy)).color);
      return;
    }
    const int ew = ex1 - ex0;
    std::vector<Trace> centre(static_cast<std::size_t>(ew * (ey1 - ey0)));
    for (int y = ey0; y < ey1; ++y)
      for (int x = ex0; x < ex1; ++x)
        centre[static_cast<std::size_t>((y - ey0) * ew + (x - ex0))] = trace(prim, shadow, ground_hit, vec2(x + 0.5, y + 0.5));
    const double depth_jump = 0.02 * scale_;
    for (int y = py0; y < py1; ++y)
      for (int x = px0; x < px1; ++x) {
        const Trace& c = centre[static_cast<std::size_t>((y - ey0) * ew + (x - ex0))];
        bool edge = false;
        for (int dy = -1; dy <= 1 && !edge; ++dy)
          for (int dx = -1; dx <= 1 && !edge; ++dx) {
            const int nx = x + dx, ny = y + dy;
            if ((dx == 0 && dy == 0) || nx < ex0 || ny < ey0 || nx >= ex1 || ny >= ey1) continue;
            edge = differ(c, centre[static_cast<std::size_t>((ny - ey0) * ew + (nx - ex0))], depth_jump);
          }
        for (int j = 0; j < k_ * k_; ++j) {
          const long long sx = static_cast<long long>(x) * k_ + j % k_, sy = static_cast<long long>(y) * k_ + j / k_;
          put(sx, sy, edge ? trace(prim, shadow, ground_hit, s_.samples.position(sx, sy)).color : c.color);
        }
      }
  }

  const HitFunctionFactory& make_hit_;
  const Box3 bounds_;
  const Camera& cam_;
  const RenderSettings& s_;
  const int k_;
  const long long sw_;
  const detail::ShadeContext ctx_;
  const double scale_, eps_;
  const Box3 padded_;
  double dmin_ = 0.0, dmax_ = 0.0;
  mutable tbb::enumerable_thread_specific<HitFunction> shadow_hits_;
  std::vector<float> samples_;
};

}  // namespace

Image render_hits(const HitFunctionFactory& make_hit, const Box3& bounds, const Camera& camera,
                  const RenderSettings& settings) {
  settings.validate();
  if (!make_hit)
    throw Error(ErrorCode::InvalidArgument, "render_hits: make_hit must be a callable (got an empty function)");
  if (bounds.is_empty() || !bounds.is_finite())
    throw Error(ErrorCode::InvalidArgument, "render_hits: bounds must be finite and not empty");
  return detail::in_arena(settings.threads, [&] {
    Caster c(make_hit, bounds, camera, settings);
    return c.run();
  });
}

}  // namespace geom
