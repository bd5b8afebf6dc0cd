#include <atomic>
#include <string>
#include <limits>
#include <thread>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <geom/core/error.hpp>
#include <geom/render/image.hpp>
#include <geom/render/render.hpp>

#include "render/render_impl.hpp"
#include "core/format_impl.hpp"
#include "core/threads_impl.hpp"

namespace geom {

namespace {

bool finite3(const vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void check_unit_color(const char* field, const vec3& c) {
  for (int i = 0; i < 3; ++i)
    if (!(c[i] >= 0.0 && c[i] <= 1.0))
      throw Error(ErrorCode::InvalidArgument,
                  std::string("RenderSettings: ") + field + " components must be in [0, 1] (got (" +
                      detail::num(c.x) + ", " + detail::num(c.y) + ", " + detail::num(c.z) + "))");
}

void check_nonneg(const char* field, double v) {
  if (!(v >= 0.0) || !std::isfinite(v))
    throw Error(ErrorCode::InvalidArgument, std::string("RenderSettings: ") + field +
                                                " must be finite and >= 0 (got " + detail::num(v) + ")");
}

vec3 srgb_to_linear(const vec3& c) {
  return {srgb_decode(c.x), srgb_decode(c.y), srgb_decode(c.z)};
}

}  // namespace

std::vector<Light> default_lights() {
  return {Light::directional(vec3(-0.45, 0.65, 0.75), 0.85, LightSpace::Camera),
          Light::directional(vec3(0.7, -0.1, 0.45), 0.30, LightSpace::Camera)};
}

void RenderSettings::validate() const {
  if (width < 1 || height < 1 || width > 16384 || height > 16384)
    throw Error(ErrorCode::InvalidArgument,
                "RenderSettings: width and height must be in [1, 16384] (got " +
                    std::to_string(width) + "x" + std::to_string(height) + ")");
  samples.validate();
  const long long total = static_cast<long long>(width) * height * samples.k * samples.k;
  if (total > (1LL << 28))
    throw Error(ErrorCode::InvalidArgument,
                "RenderSettings: width*height*k^2 must be at most 2^28 samples (got " +
                    std::to_string(width) + "x" + std::to_string(height) + " with k=" +
                    std::to_string(samples.k) + ")");
  check_unit_color("background", background);
  check_unit_color("material.color", material.color);
  check_unit_color("wire_color", wire_color);
  check_nonneg("material.ambient", material.ambient);
  check_nonneg("material.diffuse", material.diffuse);
  check_nonneg("material.specular", material.specular);
  if (!(material.shininess >= 1.0) || !std::isfinite(material.shininess))
    throw Error(ErrorCode::InvalidArgument, "RenderSettings: material.shininess must be >= 1 (got " +
                                                detail::num(material.shininess) + ")");
  if (!(wire_width > 0.0) || !std::isfinite(wire_width))
    throw Error(ErrorCode::InvalidArgument,
                "RenderSettings: wire_width must be positive (got " + detail::num(wire_width) + ")");
  if (!(shadow_strength >= 0.0 && shadow_strength <= 1.0))
    throw Error(ErrorCode::InvalidArgument, "RenderSettings: shadow_strength must be in [0, 1] (got " +
                                                detail::num(shadow_strength) + ")");
  if (!(hit_tolerance > 0.0 && hit_tolerance < 0.1))
    throw Error(ErrorCode::InvalidArgument, "RenderSettings: hit_tolerance must be in (0, 0.1) (got " +
                                                detail::num(hit_tolerance) + ")");
  if (threads < 0 || threads > 1024)
    throw Error(ErrorCode::InvalidArgument,
                "RenderSettings: threads must be in [0, 1024] (got " + std::to_string(threads) + ")");
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const Light& l = lights[i];
    const std::string name = "RenderSettings: lights[" + std::to_string(i) + "]";
    if (!finite3(l.vector) || !finite3(l.color) || !std::isfinite(l.intensity))
      throw Error(ErrorCode::InvalidArgument, name + " must have finite vector, color and intensity");
    if (l.kind == LightKind::Directional && glm::length(l.vector) == 0.0)
      throw Error(ErrorCode::InvalidArgument, name + ": a directional light needs a nonzero direction");
    if (l.intensity < 0.0 || l.color.x < 0.0 || l.color.y < 0.0 || l.color.z < 0.0)
      throw Error(ErrorCode::InvalidArgument,
                  name + ": intensity and color must be >= 0 (got intensity " + detail::num(l.intensity) + ")");
  }
}

namespace detail {

ShadeContext make_shade_context(const RenderSettings& s, const Camera& camera, const Box3& bounds) {
  ShadeContext c;
  c.material = s.material;
  c.albedo = srgb_to_linear(s.material.color);
  c.background = srgb_to_linear(s.background);
  c.transparent = s.transparent_background;
  const std::vector<Light> lights = s.lights.empty() ? default_lights() : s.lights;
  for (const Light& l : lights) {
    ResolvedLight r;
    r.directional = l.kind == LightKind::Directional;
    vec3 v = l.vector;
    if (l.space == LightSpace::Camera) {
      // Camera frame: x right, y up, z towards the viewer.
      v = v.x * camera.right() + v.y * camera.true_up() - v.z * camera.forward();
      if (!r.directional) v += camera.eye();
    }
    r.v = r.directional ? glm::normalize(v) : v;
    r.radiance = l.color * l.intensity;
    c.lights.push_back(r);
  }
  c.ground = s.ground_shadow && !bounds.is_empty() && !c.lights.empty();
  if (c.ground) {
    // A hair below the object so that its lowest face does not shadow itself.
    c.ground_z = bounds.min.z - 1e-6 * std::max(bounds.diagonal(), 1e-300);
    c.shadow_strength = s.shadow_strength;
  }
  return c;
}

Image in_arena(int threads, const std::function<Image()>& fn) {
  if (threads <= 0) return fn();
  tbb::task_arena arena(detail::arena_threads(threads));
  Image result;
  arena.execute([&] { result = fn(); });
  return result;
}

void parallel_tiles(const TileGrid& grid, ProgressReporter& progress,
                    const std::function<void(int)>& fn) {
  const auto caller = std::this_thread::get_id();
  std::atomic<int> done{0};
  std::atomic<bool> stop{false};
  tbb::parallel_for(0, grid.count(), [&](int t) {
    if (stop.load(std::memory_order_relaxed)) return;
    if (progress.cancelled()) {
      stop = true;
      return;
    }
    fn(t);
    const int d = ++done;
    if (std::this_thread::get_id() == caller) {
      try {
        progress.update(static_cast<double>(d) / grid.count());
      } catch (const Error&) {
        stop = true;
      }
    }
  });
  // A callback that returns false cancels the reporter's token, so one
  // check covers both ways of stopping.
  progress.check();
  LIBGEOM_ASSERT(!stop, "render: tiles stopped without cancellation");
}

Box3 bounds_of(const Mesh& mesh) {
  Box3 b;
  for (const auto& t : mesh.triangles)
    for (index_t i : t) b.expand(mesh.positions[i]);
  return b;
}

}  // namespace detail
}  // namespace geom
