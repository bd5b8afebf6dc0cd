// The ray caster: one primary ray per sample through the shared camera,
// the shared shader with shadow rays, the shared reconstruction.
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

constexpr int kTile = 16;  // pixels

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

}  // namespace

namespace {

Image cast(const HitFunctionFactory& make_hit, const Box3& bounds, const Camera& camera,
           const RenderSettings& s) {
  const int k = s.samples.k;
  const long long sw = static_cast<long long>(s.width) * k, sh = static_cast<long long>(s.height) * k;
  const detail::ShadeContext ctx = detail::make_shade_context(s, camera, bounds);
  // Shadow rays start a little off the surface: a fraction of the object's
  // size, far above the root isolation tolerance of the hit functions.
  const double scale = std::max(bounds.diagonal(), 1e-300);
  const double eps = 1e-5 * scale;
  const Box3 padded = bounds.padded(1e-9 * scale);
  tbb::enumerable_thread_specific<HitFunction> hits([&] { return make_hit(); });
  std::vector<float> samples(static_cast<std::size_t>(sw * sh * 4));
  ProgressReporter progress(s.progress, s.cancel);
  progress.phase("ray cast", 0.0, 0.95);
  const detail::TileGrid grid(s.width, s.height, kTile);
  detail::parallel_tiles(grid, progress, [&](int t) {
    HitFunction& hit = hits.local();
    if (!hit) throw Error(ErrorCode::InvalidArgument, "render_hits: make_hit returned an empty function");
    auto first_hit = [&](const Ray& ray, double t_min, double t_max, SurfaceHit& h) {
      double t0, t1;
      if (!clip_to_box(ray, padded, t0, t1)) return false;
      t0 = std::max(t0, t_min);
      t1 = std::min(t1, t_max);
      if (t0 > t1) return false;
      return hit(ray, t0, t1, h);
    };
    auto blocked = [&](std::size_t, const vec3& p, const vec3& n, const vec3& l, double dist) {
      if (!s.shadows) return false;
      const Ray r{p + eps * n, l};
      SurfaceHit h;
      return first_hit(r, 0.0, dist, h);
    };
    auto ground = [&](const vec3& g) {
      double dist;
      const vec3 l = detail::towards_light(ctx.lights.front(), g, dist);
      SurfaceHit h;
      return first_hit(Ray{g, l}, 0.0, dist, h) ? 1.0 : 0.0;
    };
    const int tx = t % grid.nx, ty = t / grid.nx;
    const int px0 = tx * kTile, py0 = ty * kTile;
    const int px1 = std::min(s.width, px0 + kTile), py1 = std::min(s.height, py0 + kTile);
    for (long long sy = static_cast<long long>(py0) * k; sy < static_cast<long long>(py1) * k; ++sy)
      for (long long sx = static_cast<long long>(px0) * k; sx < static_cast<long long>(px1) * k; ++sx) {
        const vec2 pos = s.samples.position(sx, sy);
        const Ray ray = camera.ray(pos.x, pos.y, s.width, s.height);
        const double t_max = camera.projection() == Projection::Perspective
                                 ? camera.far() / std::max(glm::dot(ray.direction, camera.forward()), 1e-12)
                                 : camera.far() - camera.near();
        SurfaceHit h;
        const std::size_t gi = static_cast<std::size_t>(sy * sw + sx);
        if (first_hit(ray, 0.0, t_max, h)) {
          const vec3 p = ray.at(h.t);
          vec3 n = h.normal;
          const double l = glm::length(n);
          n = l > 0.0 && std::isfinite(l) ? n / l : -ray.direction;
          if (glm::dot(n, ray.direction) > 0.0) n = -n;
          detail::put_sample(samples, gi, vec4(detail::shade(ctx, p, n, -ray.direction, blocked), 1.0));
        } else {
          detail::put_sample(samples, gi, detail::background(ctx, ray, ground));
        }
      }
  });
  progress.phase("filter", 0.95, 1.0);
  Image img = reconstruct(samples, s.width, s.height, s.samples, s.filter,
                          s.transparent_background ? 4 : 3);
  progress.finish();
  return img;
}

}  // namespace

Image render_hits(const HitFunctionFactory& make_hit, const Box3& bounds, const Camera& camera,
                  const RenderSettings& settings) {
  settings.validate();
  if (!make_hit)
    throw Error(ErrorCode::InvalidArgument, "render_hits: make_hit must be a callable (got an empty function)");
  if (bounds.is_empty() || !bounds.is_finite())
    throw Error(ErrorCode::InvalidArgument, "render_hits: bounds must be finite and not empty");
  return detail::in_arena(settings.threads, [&] { return cast(make_hit, bounds, camera, settings); });
}

}  // namespace geom
