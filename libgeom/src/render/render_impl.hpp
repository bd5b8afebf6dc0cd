#pragma once
// Pieces shared by the rasterizer and the ray caster: resolved lights, the
// Phong shader, the background (with the ground plane), and the tile loop.
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/progress.hpp>
#include <geom/render/camera.hpp>
#include <geom/render/render.hpp>

namespace geom::detail {

struct ResolvedLight {
  bool directional = true;
  vec3 v;         // unit direction towards the light, or its position
  vec3 radiance;  // linear color * intensity
};

struct ShadeContext {
  Material material;
  vec3 albedo;        // linear
  vec3 background;    // linear
  bool transparent = false;
  std::vector<ResolvedLight> lights;
  // Ground plane z = ground_z, used when `ground` is set.
  bool ground = false;
  double ground_z = 0.0;
  double shadow_strength = 0.0;
};

ShadeContext make_shade_context(const RenderSettings& s, const Camera& camera,
                                const Box3& bounds);

/// Direction towards light `l` from p (unit) and the distance to it
/// (infinity for directional lights).
inline vec3 towards_light(const ResolvedLight& l, const vec3& p, double& dist) {
  if (l.directional) {
    dist = std::numeric_limits<double>::infinity();
    return l.v;
  }
  const vec3 d = l.v - p;
  dist = glm::length(d);
  return dist > 0.0 ? d / dist : vec3(0, 0, 1);
}

/// Linear color of the surface point p with unit normal n seen along the
/// unit vector `to_eye`; n is flipped to face the viewer (two-sided
/// lighting). `blocked(i, p, n, l, dist)` says whether light i is shadowed.
template <class Blocked>
vec3 shade(const ShadeContext& c, const vec3& p, vec3 n, const vec3& to_eye, Blocked&& blocked) {
  if (glm::dot(n, to_eye) < 0.0) n = -n;
  const Material& m = c.material;
  vec3 color = m.ambient * c.albedo;
  for (std::size_t i = 0; i < c.lights.size(); ++i) {
    const ResolvedLight& light = c.lights[i];
    double dist;
    const vec3 l = towards_light(light, p, dist);
    const double ndl = glm::dot(n, l);
    if (ndl <= 0.0) continue;
    if (blocked(i, p, n, l, dist)) continue;
    double spec = 0.0;
    if (m.specular > 0.0) {
      double base;
      if (m.specular_model == SpecularModel::Blinn) {
        const vec3 h = l + to_eye;
        const double hl = glm::length(h);
        base = hl > 0.0 ? glm::dot(n, h) / hl : 0.0;
      } else {
        const vec3 r = 2.0 * ndl * n - l;
        base = glm::dot(r, to_eye);
      }
      if (base > 0.0) spec = m.specular * std::pow(base, m.shininess);
    }
    color += light.radiance * (m.diffuse * ndl * c.albedo + vec3(spec));
  }
  return color;
}

/// RGBA of a sample that hits no surface along `ray`; `shadowed(point)` says
/// whether the first light is blocked at a ground point (only called when
/// the ground plane is on and the ray meets it from above).
template <class Shadowed>
vec4 background(const ShadeContext& c, const Ray& ray, Shadowed&& shadowed) {
  double shadow = 0.0;
  if (c.ground && ray.direction.z < 0.0) {
    const double t = (c.ground_z - ray.origin.z) / ray.direction.z;
    if (t > 0.0) shadow = c.shadow_strength * shadowed(ray.at(t));
  }
  if (c.transparent) return {0.0, 0.0, 0.0, shadow};
  return {c.background * (1.0 - shadow), 1.0};
}

/// Tiles of `tile` × `tile` pixels in row-major order.
struct TileGrid {
  int width, height, tile, nx, ny;
  TileGrid(int w, int h, int t) : width(w), height(h), tile(t), nx((w + t - 1) / t), ny((h + t - 1) / t) {}
  [[nodiscard]] int count() const noexcept { return nx * ny; }
};

/// Runs fn(tile index) over all tiles in parallel; reports progress from the
/// calling thread and stops with Error(Cancelled) when asked to.
void parallel_tiles(const TileGrid& grid, ProgressReporter& progress,
                    const std::function<void(int)>& fn);

/// Runs fn in an arena of `threads` workers (all cores for 0).
Image in_arena(int threads, const std::function<Image()>& fn);

/// Writes the color of a sample into the RGBA sample buffer.
inline void put_sample(std::vector<float>& buf, std::size_t index, const vec4& c) {
  float* s = buf.data() + index * 4;
  s[0] = static_cast<float>(c.r);
  s[1] = static_cast<float>(c.g);
  s[2] = static_cast<float>(c.b);
  s[3] = static_cast<float>(c.a);
}

/// Bounding box of the points of a mesh (empty for none).
Box3 bounds_of(const Mesh& mesh);

}  // namespace geom::detail
