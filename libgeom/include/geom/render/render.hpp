#pragma once
/// @file
/// Preview pictures: a z-buffer rasterizer for meshes and a ray caster for
/// anything that answers ray queries (implicit solids), sharing one camera,
/// one Phong shading model and one antialiasing pipeline so that both
/// pictures of the same part match.

#include <cstdint>
#include <functional>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/progress.hpp>
#include <geom/core/types.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/render/camera.hpp>
#include <geom/render/filter.hpp>
#include <geom/render/image.hpp>

namespace geom {

enum class LightKind { Directional, Point };
/// Frame a light's vector is given in. Camera: x right, y up, z towards the
/// viewer, so the light moves with the view (the default rig does this).
enum class LightSpace { World, Camera };

/// A light without attenuation (previews, not physics).
struct Light {
  LightKind kind = LightKind::Directional;
  /// Directional: direction *towards* the light (need not be unit).
  /// Point: position.
  vec3 vector{0.0, 0.0, 1.0};
  vec3 color{1.0, 1.0, 1.0};  ///< linear RGB
  double intensity = 1.0;
  LightSpace space = LightSpace::World;

  [[nodiscard]] static Light directional(const vec3& towards_light, double intensity = 1.0,
                                         LightSpace space = LightSpace::World,
                                         const vec3& color = vec3(1.0)) {
    return {LightKind::Directional, towards_light, color, intensity, space};
  }
  [[nodiscard]] static Light point(const vec3& position, double intensity = 1.0,
                                   LightSpace space = LightSpace::World,
                                   const vec3& color = vec3(1.0)) {
    return {LightKind::Point, position, color, intensity, space};
  }
};

/// The rig used when RenderSettings::lights is empty: a key light from the
/// upper left behind the viewer and a weaker fill light from the right, both
/// in camera space.
[[nodiscard]] std::vector<Light> default_lights();

enum class Shading {
  Phong,  ///< per-pixel interpolation of vertex normals (solids: the gradient)
  Flat,   ///< one normal per triangle (solids: same as Phong)
};
enum class SpecularModel {
  Phong,  ///< (R·V)^n with R the mirror direction of the light
  Blinn,  ///< (N·H)^n with H the halfway vector between light and view
};

/// Phong local reflection: ambient + diffuse + specular. Colors are sRGB
/// display values in [0, 1] (converted to linear light for shading).
struct Material {
  vec3 color{0.72, 0.75, 0.80};
  double ambient = 0.12;
  double diffuse = 0.78;
  double specular = 0.30;
  double shininess = 48.0;
  SpecularModel specular_model = SpecularModel::Blinn;
};

/// Everything a picture needs besides the object and the camera.
struct RenderSettings {
  int width = 800;
  int height = 600;
  /// k×k samples per pixel (k = 4: 16 samples), regular or jittered.
  SamplePattern samples{4, SampleLayout::Regular, 0};
  FilterKind filter = FilterKind::Lanczos3;
  vec3 background{1.0, 1.0, 1.0};  ///< sRGB display values
  /// RGBA output whose alpha is coverage; the background is then left out.
  bool transparent_background = false;
  std::vector<Light> lights;  ///< empty: default_lights()
  Material material;
  Shading shading = Shading::Phong;
  /// Skip triangles facing away from the camera (only for closed meshes:
  /// an open mesh would show holes). Back faces that are drawn are lit as
  /// seen from the viewer's side (two-sided lighting).
  bool cull_back_faces = false;
  /// Overdraw the visible triangle edges (meshes only).
  bool wireframe = false;
  vec3 wire_color{0.08, 0.09, 0.11};
  double wire_width = 1.0;  ///< in pixels
  /// Darken the ground plane z = bounds.min.z where the first light is
  /// blocked by the object (the plane itself is drawn in the background color).
  bool ground_shadow = false;
  double shadow_strength = 0.35;  ///< fraction of the light removed in a shadow
  /// Ray casting: test every light with a shadow ray (hard shadows).
  bool shadows = true;
  /// Ray casting: supersample only the pixels that differ from a neighbour.
  bool adaptive = true;
  /// Ray casting: accuracy of a hit, relative to the bounds' diagonal.
  double hit_tolerance = 1e-6;
  /// Worker threads (0: all cores). The picture does not depend on it.
  int threads = 0;
  ProgressFn progress;
  CancelToken cancel;

  /// @throws Error(InvalidArgument) naming the bad field and its value.
  void validate() const;
};

/// Rasterizes `mesh` as seen by `camera`: triangles are clipped against the
/// near plane, optionally culled, resolved with a z-buffer at sample
/// resolution, shaded once per pixel and visible triangle, and the samples
/// are reconstructed with the settings' filter. Parallel over image tiles;
/// the picture is the same for any number of threads.
/// Cost: O(triangles + width * height * k²).
/// @throws Error(InvalidArgument) for invalid settings or an invalid mesh,
/// Error(Cancelled) when cancelled.
[[nodiscard]] Image render(const Mesh& mesh, const Camera& camera,
                           const RenderSettings& settings = {});
/// The same with Camera::framing(mesh bounds, view, projection) for the
/// settings' aspect ratio. An empty mesh gives the background.
[[nodiscard]] Image render(const Mesh& mesh, const RenderSettings& settings = {},
                           View view = View::ThreeQuarter,
                           Projection projection = Projection::Perspective);

/// The answer to a ray query: the first surface point at ray.at(t) and the
/// unit normal there (any orientation; the shader turns it to the viewer).
struct SurfaceHit {
  double t = 0.0;
  vec3 normal{0.0, 0.0, 1.0};
};
/// First hit of `ray` with t in [t_min, t_max]; false if none.
using HitFunction = std::function<bool(const Ray& ray, double t_min, double t_max, SurfaceHit& hit)>;
/// Makes a HitFunction that answers correctly for every ray segment inside
/// `region`, or an empty function when it can prove that no surface lies in
/// the region. The ray caster cuts the frustum of each image tile into depth
/// slabs and asks for one function per slab region (so that a factory may
/// skip empty space and specialise, e.g. shorten a CSG tape to the
/// primitives there), one per light for the tile's shadow rays, and one per
/// thread with the whole bounds. A factory may ignore `region`; the
/// functions it makes are used by one thread each and must answer
/// identically.
using HitFunctionFactory = std::function<HitFunction(const Box3& region)>;

/// Ray casts the object answered by the hit functions made by `make_hit`,
/// which lies inside `bounds` (rays are clipped to it), with the same camera,
/// shading and reconstruction as render(Mesh): shadow rays towards every
/// light when settings.shadows, the ground shadow by a shadow ray from the
/// ground plane. With settings.adaptive, one ray per pixel centre is cast
/// first and only pixels that differ from a neighbour (silhouettes, shadow
/// and highlight boundaries, creases) get all k² rays; the others are shaded
/// once, as the rasterizer does. Parallel over image tiles, deterministic.
/// Cost: up to width * height * k² primary rays, plus one shadow ray per
/// light and hit.
/// @throws Error(InvalidArgument) for invalid settings or bounds.
[[nodiscard]] Image render_hits(const HitFunctionFactory& make_hit, const Box3& bounds,
                                const Camera& camera, const RenderSettings& settings = {});

}  // namespace geom
