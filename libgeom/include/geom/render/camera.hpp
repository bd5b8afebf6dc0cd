#pragma once
/// @file
/// geom::Camera: the viewing transform shared by the rasterizer and the ray
/// caster, standard views, and framing of a bounding box.

#include <string_view>

#include <geom/core/box.hpp>
#include <geom/core/types.hpp>

namespace geom {

enum class Projection { Perspective, Orthographic };

/// Standard view directions. The world is z-up; "front" looks along +y.
enum class View {
  Front,         ///< from -y, up +z
  Back,          ///< from +y, up +z
  Left,          ///< from -x, up +z
  Right,         ///< from +x, up +z (also called "side")
  Top,           ///< from +z, up +y
  Bottom,        ///< from -z, up -y
  Iso,           ///< isometric: from (+1, -1, +1), up +z
  ThreeQuarter,  ///< the default preview: from (0.9, -1.6, 1.0), up +z
};

/// Name: "front", "back", "left", "right", "top", "bottom", "iso", "three-quarter".
[[nodiscard]] std::string_view to_string(View view) noexcept;
/// View from its name (case-insensitive; "side" = right, "isometric" = iso,
/// "three_quarter", "default" = three-quarter).
/// @throws Error(InvalidArgument) naming the unknown name and the valid ones.
[[nodiscard]] View parse_view(std::string_view name);
/// Projection from "perspective" or "orthographic" (or "ortho").
/// @throws Error(InvalidArgument) for another name.
[[nodiscard]] Projection parse_projection(std::string_view name);
/// Unit vector from the centre of interest towards the eye of `view`.
[[nodiscard]] vec3 view_direction(View view) noexcept;

/// A ray origin + t * direction, t >= 0; the direction is a unit vector.
struct Ray {
  vec3 origin;
  vec3 direction;
  [[nodiscard]] vec3 at(double t) const noexcept { return origin + t * direction; }
};

/// Pinhole (perspective) or parallel (orthographic) camera. Immutable.
///
/// The camera looks from `eye` towards `center`; `up` fixes the roll. The
/// image plane spans `fov_y` degrees vertically (perspective) or a height of
/// `ortho_height` world units (orthographic); the horizontal extent follows
/// from the image's aspect ratio width / height. `near` and `far` bound the
/// visible depth along the view direction (near > 0 for both projections;
/// orthographic rays start on the near plane).
///
/// Construction checks eye != center, up not parallel to the view direction,
/// 0 < fov_y < 180, ortho_height > 0, 0 < near < far, all finite, and throws
/// Error(InvalidArgument) otherwise.
class Camera {
 public:
  Camera(const vec3& eye, const vec3& center, const vec3& up, double fov_y = 30.0,
         Projection projection = Projection::Perspective, double ortho_height = 2.0,
         double near = 0.01, double far = 1000.0);

  /// Camera looking at the centre of `box` from `view`, placed so that the
  /// eight corners of the box fit the image of the given aspect ratio
  /// (width / height) with a margin of `margin` (fraction of the half
  /// extent), near and far bracketing the box.
  /// @throws Error(InvalidArgument) for an empty or infinite box, aspect <= 0.
  [[nodiscard]] static Camera framing(const Box3& box, View view = View::ThreeQuarter,
                                      Projection projection = Projection::Perspective,
                                      double aspect = 4.0 / 3.0, double fov_y = 30.0,
                                      double margin = 0.08);

  [[nodiscard]] const vec3& eye() const noexcept { return eye_; }
  [[nodiscard]] const vec3& center() const noexcept { return center_; }
  [[nodiscard]] const vec3& up() const noexcept { return up_; }
  [[nodiscard]] double fov_y() const noexcept { return fov_y_; }
  [[nodiscard]] Projection projection() const noexcept { return projection_; }
  [[nodiscard]] double ortho_height() const noexcept { return ortho_height_; }
  [[nodiscard]] double near() const noexcept { return near_; }
  [[nodiscard]] double far() const noexcept { return far_; }

  /// Orthonormal camera frame: right, true up, and forward (eye → center).
  [[nodiscard]] const vec3& right() const noexcept { return right_; }
  [[nodiscard]] const vec3& true_up() const noexcept { return true_up_; }
  [[nodiscard]] const vec3& forward() const noexcept { return forward_; }

  /// World → camera transform (camera at the origin looking down -z, y up).
  [[nodiscard]] mat4 view_matrix() const noexcept;
  /// Camera → clip transform (OpenGL convention, depth in [-1, 1]) for an
  /// image of the given aspect ratio.
  [[nodiscard]] mat4 projection_matrix(double aspect) const noexcept;

  /// Ray through the image point (px, py) in pixels (x right, y down from the
  /// top-left corner) of a width × height image. Perspective rays start at the
  /// eye, orthographic rays on the near plane.
  [[nodiscard]] Ray ray(double px, double py, int width, int height) const noexcept;
  /// Image point (px, py) in pixels and view depth (distance along forward()
  /// from the eye) of a world point; the inverse of ray() for points in front.
  [[nodiscard]] vec3 project(const vec3& p, int width, int height) const noexcept;

 private:
  vec3 eye_, center_, up_;
  double fov_y_;
  Projection projection_;
  double ortho_height_, near_, far_;
  vec3 right_, true_up_, forward_;
  double tan_half_ = 0.0;  // tan(fov_y / 2), cached: ray() runs per sample
};

}  // namespace geom
