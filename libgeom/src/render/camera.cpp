#include <geom/render/camera.hpp>

#include <cctype>
#include <cmath>
#include <numbers>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include <geom/core/error.hpp>
#include "core/format_impl.hpp"

namespace geom {

namespace {

std::string lower(std::string_view s) {
  std::string r;
  for (char c : s) r += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return r;
}

std::string str(const vec3& v) {
  return "(" + detail::num(v.x) + ", " + detail::num(v.y) + ", " + detail::num(v.z) + ")";
}

bool finite(const vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

vec3 view_up(View view) noexcept {
  switch (view) {
    case View::Top: return {0, 1, 0};
    case View::Bottom: return {0, -1, 0};
    default: return {0, 0, 1};
  }
}

}  // namespace

std::string_view to_string(View view) noexcept {
  switch (view) {
    case View::Front: return "front";
    case View::Back: return "back";
    case View::Left: return "left";
    case View::Right: return "right";
    case View::Top: return "top";
    case View::Bottom: return "bottom";
    case View::Iso: return "iso";
    case View::ThreeQuarter: return "three-quarter";
  }
  return "?";
}

View parse_view(std::string_view name) {
  const std::string s = lower(name);
  if (s == "front") return View::Front;
  if (s == "back") return View::Back;
  if (s == "left") return View::Left;
  if (s == "right" || s == "side") return View::Right;
  if (s == "top") return View::Top;
  if (s == "bottom") return View::Bottom;
  if (s == "iso" || s == "isometric") return View::Iso;
  if (s == "three-quarter" || s == "three_quarter" || s == "default") return View::ThreeQuarter;
  throw Error(ErrorCode::InvalidArgument,
              "parse_view: unknown view '" + std::string(name) +
                  "' (expected front, back, left, right, side, top, bottom, iso or three-quarter)");
}

Projection parse_projection(std::string_view name) {
  const std::string s = lower(name);
  if (s == "perspective") return Projection::Perspective;
  if (s == "orthographic" || s == "ortho") return Projection::Orthographic;
  throw Error(ErrorCode::InvalidArgument, "parse_projection: unknown projection '" +
                                              std::string(name) +
                                              "' (expected perspective or orthographic)");
}

vec3 view_direction(View view) noexcept {
  switch (view) {
    case View::Front: return {0, -1, 0};
    case View::Back: return {0, 1, 0};
    case View::Left: return {-1, 0, 0};
    case View::Right: return {1, 0, 0};
    case View::Top: return {0, 0, 1};
    case View::Bottom: return {0, 0, -1};
    case View::Iso: return glm::normalize(vec3(1, -1, 1));
    case View::ThreeQuarter: return glm::normalize(vec3(0.9, -1.6, 1.0));
  }
  return {0, -1, 0};
}

Camera::Camera(const vec3& eye, const vec3& center, const vec3& up, double fov_y,
               Projection projection, double ortho_height, double near, double far)
    : eye_(eye), center_(center), up_(up), fov_y_(fov_y), projection_(projection),
      ortho_height_(ortho_height), near_(near), far_(far) {
  if (!finite(eye) || !finite(center) || !finite(up))
    throw Error(ErrorCode::InvalidArgument, "Camera: eye, center and up must be finite (eye=" +
                                                str(eye) + ", center=" + str(center) +
                                                ", up=" + str(up) + ")");
  const vec3 d = center - eye;
  if (glm::length(d) == 0.0)
    throw Error(ErrorCode::InvalidArgument,
                "Camera: eye must differ from center (both " + str(eye) + ")");
  forward_ = glm::normalize(d);
  const double ul = glm::length(up);
  if (ul == 0.0 || glm::length(glm::cross(forward_, up / ul)) < 1e-9)
    throw Error(ErrorCode::InvalidArgument, "Camera: up must not be zero or parallel to the view direction (up=" +
                                                str(up) + ", view direction=" + str(forward_) + ")");
  if (!(fov_y > 0.0 && fov_y < 180.0))
    throw Error(ErrorCode::InvalidArgument,
                "Camera: fov_y must be in (0, 180) degrees (got " + detail::num(fov_y) + ")");
  if (!(ortho_height > 0.0) || !std::isfinite(ortho_height))
    throw Error(ErrorCode::InvalidArgument,
                "Camera: ortho_height must be positive (got " + detail::num(ortho_height) + ")");
  if (!(near > 0.0 && near < far) || !std::isfinite(far))
    throw Error(ErrorCode::InvalidArgument, "Camera: need 0 < near < far (got near=" +
                                                detail::num(near) + ", far=" + detail::num(far) + ")");
  right_ = glm::normalize(glm::cross(forward_, up));
  true_up_ = glm::cross(right_, forward_);
  tan_half_ = std::tan(0.5 * fov_y_ * std::numbers::pi / 180.0);
}

Camera Camera::framing(const Box3& box, View view, Projection projection, double aspect,
                       double fov_y, double margin) {
  if (box.is_empty() || !box.is_finite())
    throw Error(ErrorCode::InvalidArgument, "Camera::framing: box must be finite and not empty");
  if (!(aspect > 0.0) || !std::isfinite(aspect))
    throw Error(ErrorCode::InvalidArgument,
                "Camera::framing: aspect must be positive (got " + detail::num(aspect) + ")");
  if (!(fov_y > 0.0 && fov_y < 180.0))
    throw Error(ErrorCode::InvalidArgument,
                "Camera::framing: fov_y must be in (0, 180) degrees (got " + detail::num(fov_y) + ")");
  if (!(margin >= 0.0) || !std::isfinite(margin))
    throw Error(ErrorCode::InvalidArgument,
                "Camera::framing: margin must be >= 0 (got " + detail::num(margin) + ")");
  const vec3 c = box.center();
  double r = 0.5 * box.diagonal();
  Box3 b = box;
  if (r == 0.0) {  // a point: frame a unit cube around it
    r = std::sqrt(3.0);
    b = Box3(c - vec3(1.0), c + vec3(1.0));
  }
  const vec3 dir = view_direction(view);
  const vec3 up = view_up(view);
  // The camera frame for this direction (as the constructor will build it).
  const vec3 fwd = -dir;
  const vec3 right = glm::normalize(glm::cross(fwd, up));
  const vec3 tup = glm::cross(right, fwd);
  // Fit the eight corners of the box, not its bounding sphere: a tight
  // picture for flat or long parts too.
  double zmax = -1e300, zmin = 1e300, xmax = 0.0, ymax = 0.0;
  for (int i = 0; i < 8; ++i) {
    const vec3 q = b.corner(i) - c;
    zmax = std::max(zmax, glm::dot(q, dir));
    zmin = std::min(zmin, glm::dot(q, dir));
    xmax = std::max(xmax, std::fabs(glm::dot(q, right)));
    ymax = std::max(ymax, std::fabs(glm::dot(q, tup)));
  }
  const double keep = 1.0 / (1.0 + margin);
  if (projection == Projection::Orthographic) {
    const double height = 2.0 * std::max(ymax, xmax / aspect) * (1.0 + margin);
    const double dist = zmax + r;
    return Camera(c + dist * dir, c, up, fov_y, projection, height, dist - zmax - 0.5 * r,
                  dist - zmin + 0.5 * r);
  }
  const double ty = std::tan(0.5 * fov_y * std::numbers::pi / 180.0) * keep;
  const double tx = ty * aspect;
  double dist = zmax + 0.05 * r;
  for (int i = 0; i < 8; ++i) {
    const vec3 q = b.corner(i) - c;
    const double z = glm::dot(q, dir);
    dist = std::max({dist, z + std::fabs(glm::dot(q, right)) / tx, z + std::fabs(glm::dot(q, tup)) / ty});
  }
  const double near = std::max(0.5 * (dist - zmax), 1e-4 * dist);
  return Camera(c + dist * dir, c, up, fov_y, projection, 2.0 * r, near, dist - zmin + 0.5 * r);
}

mat4 Camera::view_matrix() const noexcept { return glm::lookAt(eye_, center_, up_); }

mat4 Camera::projection_matrix(double aspect) const noexcept {
  if (projection_ == Projection::Orthographic) {
    const double h = 0.5 * ortho_height_, w = h * aspect;
    return glm::ortho(-w, w, -h, h, near_, far_);
  }
  return glm::perspective(fov_y_ * std::numbers::pi / 180.0, aspect, near_, far_);
}

Ray Camera::ray(double px, double py, int width, int height) const noexcept {
  const double aspect = static_cast<double>(width) / height;
  // Normalised device coordinates in [-1, 1], y up.
  const double nx = 2.0 * px / width - 1.0;
  const double ny = 1.0 - 2.0 * py / height;
  if (projection_ == Projection::Orthographic) {
    const double h = 0.5 * ortho_height_;
    const vec3 o = eye_ + nx * h * aspect * right_ + ny * h * true_up_ + near_ * forward_;
    return {o, forward_};
  }
  const double t = tan_half_;
  const vec3 d = forward_ + nx * t * aspect * right_ + ny * t * true_up_;
  return {eye_, glm::normalize(d)};
}

vec3 Camera::project(const vec3& p, int width, int height) const noexcept {
  const double aspect = static_cast<double>(width) / height;
  const vec3 q = p - eye_;
  const double depth = glm::dot(q, forward_);
  const double x = glm::dot(q, right_), y = glm::dot(q, true_up_);
  double nx, ny;
  if (projection_ == Projection::Orthographic) {
    const double h = 0.5 * ortho_height_;
    nx = x / (h * aspect);
    ny = y / h;
  } else {
    const double t = tan_half_;
    nx = x / (depth * t * aspect);
    ny = y / (depth * t);
  }
  return {0.5 * (nx + 1.0) * width, 0.5 * (1.0 - ny) * height, depth};
}

}  // namespace geom
