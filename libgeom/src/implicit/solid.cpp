// Solid: CSG, transforms, offsets, blends and primitives as expression
// builders, with structural bounding-box hints.
#include <geom/implicit/solid.hpp>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <geom/core/error.hpp>
#include <geom/implicit/tape.hpp>
#include "core/format_impl.hpp"

namespace geom {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using detail::num;

void require_finite(const char* where, const char* what, double v) {
  if (!std::isfinite(v))
    throw Error(ErrorCode::InvalidArgument,
                std::string(where) + ": " + what + " must be finite, got " + num(v));
}
void require_positive(const char* where, const char* what, double v) {
  if (!(v > 0.0) || !std::isfinite(v))
    throw Error(ErrorCode::InvalidArgument,
                std::string(where) + ": " + what + " must be a positive number, got " + num(v));
}
void require_finite(const char* where, const char* what, const vec3& v) {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(v[i]))
      throw Error(ErrorCode::InvalidArgument,
                  std::string(where) + ": " + what + " must be finite, got (" + num(v.x) + ", " +
                      num(v.y) + ", " + num(v.z) + ")");
}
void require_positive(const char* where, const char* what, const vec3& v) {
  for (int i = 0; i < 3; ++i)
    if (!(v[i] > 0.0) || !std::isfinite(v[i]))
      throw Error(ErrorCode::InvalidArgument,
                  std::string(where) + ": " + what + " must be positive, got (" + num(v.x) +
                      ", " + num(v.y) + ", " + num(v.z) + ")");
}

Box3 centered_box(const vec3& half, const vec3& c = vec3(0.0)) { return {c - half, c + half}; }

// Image of a box under an affine map (corners; infinite boxes stay infinite).
Box3 map_box(const Box3& b, const mat4& m) {
  if (b.is_empty()) return b;
  if (!b.is_finite()) return Box3::everything();
  Box3 r;
  for (int i = 0; i < 8; ++i) r.expand(vec3(m * vec4(b.corner(i), 1.0)));
  return r;
}

// Coordinates as expressions of the inverse map: p' = inv * p.
Solid apply_affine(const Solid& s, const mat4& forward, double field_scale = 1.0) {
  const mat4 inv = glm::inverse(forward);
  const Expr X = x(), Y = y(), Z = z();
  Expr c[3];
  for (int r = 0; r < 3; ++r) {
    // glm is column-major: inv[col][row]. Zero terms are dropped so that
    // axis-aligned maps stay short.
    Expr t = Expr(inv[3][r]);
    if (inv[0][r] != 0.0) t = t + (inv[0][r] == 1.0 ? X : Expr(inv[0][r]) * X);
    if (inv[1][r] != 0.0) t = t + (inv[1][r] == 1.0 ? Y : Expr(inv[1][r]) * Y);
    if (inv[2][r] != 0.0) t = t + (inv[2][r] == 1.0 ? Z : Expr(inv[2][r]) * Z);
    c[r] = t;
  }
  Expr f = s.field().remap(c[0], c[1], c[2]);
  if (field_scale != 1.0) f = f * Expr(field_scale);
  return Solid(f, map_box(s.bounds_hint(), forward));
}

}  // namespace

Solid::Solid(Expr field, const Box3& hint) : field_(std::move(field)), hint_(hint) {}

Solid Solid::translate(const vec3& t) const {
  require_finite("Solid::translate", "offset", t);
  const Expr f = field_.remap(x() - Expr(t.x), y() - Expr(t.y), z() - Expr(t.z));
  Box3 h = hint_;
  if (!h.is_empty()) h = Box3(h.min + t, h.max + t);
  return Solid(f, h);
}

Solid Solid::rotate(const vec3& axis, double angle) const {
  require_finite("Solid::rotate", "axis", axis);
  require_finite("Solid::rotate", "angle", angle);
  const double len = glm::length(axis);
  if (!(len > 0.0))
    throw Error(ErrorCode::InvalidArgument, "Solid::rotate: the axis must not be zero");
  const mat4 m = glm::rotate(mat4(1.0), angle, axis / len);
  return apply_affine(*this, m);
}

Solid Solid::rotate(const vec4& q) const {
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(q[i]))
      throw Error(ErrorCode::InvalidArgument, "Solid::rotate: quaternion must be finite");
  const double len = glm::length(q);
  if (!(len > 0.0))
    throw Error(ErrorCode::InvalidArgument, "Solid::rotate: quaternion must not be zero");
  const glm::dquat qq(q[0] / len, q[1] / len, q[2] / len, q[3] / len);
  return apply_affine(*this, mat4(glm::mat4_cast(qq)));
}

Solid Solid::rotate_euler(const vec3& a) const {
  require_finite("Solid::rotate_euler", "angles", a);
  mat4 m(1.0);
  m = glm::rotate(mat4(1.0), a.z, vec3(0, 0, 1)) * glm::rotate(mat4(1.0), a.y, vec3(0, 1, 0)) *
      glm::rotate(mat4(1.0), a.x, vec3(1, 0, 0));
  return apply_affine(*this, m);
}

Solid Solid::scale(double s) const {
  require_positive("Solid::scale", "the factor", s);
  const Expr f = field_.remap(x() / Expr(s), y() / Expr(s), z() / Expr(s)) * Expr(s);
  Box3 h = hint_;
  if (!h.is_empty() && h.is_finite()) h = Box3(h.min * s, h.max * s);
  return Solid(f, h);
}

Solid Solid::scale(const vec3& s) const {
  require_positive("Solid::scale", "the factors", s);
  const double m = std::min({s.x, s.y, s.z});
  const Expr f = field_.remap(x() / Expr(s.x), y() / Expr(s.y), z() / Expr(s.z)) * Expr(m);
  Box3 h = hint_;
  if (!h.is_empty() && h.is_finite()) h = Box3(h.min * s, h.max * s);
  return Solid(f, h);
}

Solid Solid::mirror(const vec3& n, double d) const {
  require_finite("Solid::mirror", "normal", n);
  require_finite("Solid::mirror", "offset", d);
  const double len2 = glm::dot(n, n);
  if (!(len2 > 0.0))
    throw Error(ErrorCode::InvalidArgument, "Solid::mirror: the normal must not be zero");
  // Householder reflection about the plane n·p = d.
  mat4 m(1.0);
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m[c][r] -= 2.0 * n[r] * n[c] / len2;
  for (int r = 0; r < 3; ++r) m[3][r] = 2.0 * d * n[r] / len2;
  return apply_affine(*this, m);
}

Solid Solid::transform(const mat4& m) const {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r]))
        throw Error(ErrorCode::InvalidArgument, "Solid::transform: the matrix must be finite");
  if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0)
    throw Error(ErrorCode::InvalidArgument,
                "Solid::transform: the last row must be (0, 0, 0, 1), got (" + num(m[0][3]) +
                    ", " + num(m[1][3]) + ", " + num(m[2][3]) + ", " + num(m[3][3]) + ")");
  const double det = glm::determinant(mat3(m));
  if (!(std::fabs(det) > 1e-300))
    throw Error(ErrorCode::InvalidArgument,
                "Solid::transform: the 3x3 part must be invertible (determinant " + num(det) + ")");
  return apply_affine(*this, m);
}

Solid Solid::offset(double r) const {
  require_finite("Solid::offset", "the distance", r);
  Box3 h = hint_;
  if (!h.is_empty() && h.is_finite() && r > 0) h = h.padded(r);
  return Solid(field_ - Expr(r), h);
}

Solid Solid::shell(double t) const {
  require_positive("Solid::shell", "the thickness", t);
  Box3 h = hint_;
  if (!h.is_empty() && h.is_finite()) h = h.padded(t / 2);
  return Solid(abs(field_) - Expr(t / 2), h);
}

// ---------------------------------------------------------------- CSG ----

Solid unite(const Solid& a, const Solid& b) {
  return Solid(min(a.field(), b.field()), unite(a.bounds_hint(), b.bounds_hint()));
}
Solid intersect(const Solid& a, const Solid& b) {
  return Solid(max(a.field(), b.field()), intersection(a.bounds_hint(), b.bounds_hint()));
}
Solid difference(const Solid& a, const Solid& b) {
  return Solid(max(a.field(), -b.field()), a.bounds_hint());
}
Solid complement(const Solid& a) { return Solid(-a.field(), Box3::everything()); }

Solid unite(std::span<const Solid> solids) {
  if (solids.empty()) throw Error(ErrorCode::InvalidArgument, "unite: needs at least one solid");
  std::vector<Expr> f;
  Box3 h;
  for (const auto& s : solids) {
    f.push_back(s.field());
    h.expand(s.bounds_hint());
  }
  return Solid(min(f), h);
}

Solid intersect(std::span<const Solid> solids) {
  if (solids.empty())
    throw Error(ErrorCode::InvalidArgument, "intersect: needs at least one solid");
  std::vector<Expr> f;
  Box3 h = Box3::everything();
  for (const auto& s : solids) {
    f.push_back(s.field());
    h = intersection(h, s.bounds_hint());
  }
  return Solid(max(f), h);
}

Expr smooth_min(const Expr& a, const Expr& b, double r) {
  require_positive("smooth_min", "the blend radius", r);
  // The polynomial smooth minimum, mix(b, a, h) − r h (1 − h) with
  // h = clamp(1/2 + (b − a)/(2r), 0, 1), written as
  // min(a, b) − (r/4) max(1 − |a − b|/r, 0)² (the same function): where
  // intervals put a and b more than r apart, the max is decided to 0 and the
  // min to one side, so a simplified tape keeps only that side (the mix form
  // kept both, multiplied by 0 and 1).
  const Expr k = max(Expr(1.0) - abs(a - b) * Expr(1.0 / r), Expr(0.0));
  return min(a, b) - Expr(0.25 * r) * square(k);
}
Expr smooth_max(const Expr& a, const Expr& b, double r) { return -smooth_min(-a, -b, r); }

Solid smooth_union(const Solid& a, const Solid& b, double r) {
  require_positive("smooth_union", "the blend radius", r);
  Box3 h = unite(a.bounds_hint(), b.bounds_hint());
  if (h.is_finite()) h = h.padded(r);
  return Solid(smooth_min(a.field(), b.field(), r), h);
}
Solid smooth_intersection(const Solid& a, const Solid& b, double r) {
  require_positive("smooth_intersection", "the blend radius", r);
  return Solid(smooth_max(a.field(), b.field(), r), intersection(a.bounds_hint(), b.bounds_hint()));
}
Solid smooth_difference(const Solid& a, const Solid& b, double r) {
  require_positive("smooth_difference", "the blend radius", r);
  return Solid(smooth_max(a.field(), -b.field(), r), a.bounds_hint());
}

namespace {
void check_array_count(const char* fn, int count) {
  if (count < 1 || count > kMaxArrayCount)
    throw Error(ErrorCode::InvalidArgument, std::string(fn) + ": count must be in [1, " +
                                                std::to_string(kMaxArrayCount) + "], got " + std::to_string(count));
}
}  // namespace

Solid linear_array(const Solid& s, int count, const vec3& step) {
  check_array_count("linear_array", count);
  require_finite("linear_array", "step", step);
  std::vector<Solid> copies;
  for (int i = 0; i < count; ++i) copies.push_back(s.translate(step * static_cast<double>(i)));
  return unite(copies);
}

Solid polar_array(const Solid& s, int count, const vec3& axis, double angle) {
  check_array_count("polar_array", count);
  require_finite("polar_array", "angle", angle);
  std::vector<Solid> copies;
  for (int i = 0; i < count; ++i) copies.push_back(s.rotate(axis, angle * i / count));
  return unite(copies);
}

// ---------------------------------------------------------- primitives ----

Solid half_space(const vec3& n, double d) {
  require_finite("half_space", "normal", n);
  require_finite("half_space", "offset", d);
  const double len = glm::length(n);
  if (!(len > 0.0))
    throw Error(ErrorCode::InvalidArgument, "half_space: the normal must not be zero");
  Expr f = Expr(d / len);
  if (n.x != 0) f = f + Expr(n.x / len) * x();
  if (n.y != 0) f = f + Expr(n.y / len) * y();
  if (n.z != 0) f = f + Expr(n.z / len) * z();
  return Solid(f);
}

Solid sphere(double r, const vec3& c) {
  require_positive("sphere", "radius", r);
  require_finite("sphere", "center", c);
  const Expr f = length(x() - Expr(c.x), y() - Expr(c.y), z() - Expr(c.z)) - Expr(r);
  return Solid(f, centered_box(vec3(r), c));
}

Solid ellipsoid(const vec3& radii) {
  require_positive("ellipsoid", "radii", radii);
  const Expr f = square(x() / Expr(radii.x)) + square(y() / Expr(radii.y)) +
                 square(z() / Expr(radii.z)) - Expr(1.0);
  return Solid(f, centered_box(radii));
}

Solid ellipsoid_distance(const vec3& r) {
  require_positive("ellipsoid_distance", "radii", r);
  const Expr k0 = length(x() / Expr(r.x), y() / Expr(r.y), z() / Expr(r.z));
  const Expr k1 = length(x() / Expr(r.x * r.x), y() / Expr(r.y * r.y), z() / Expr(r.z * r.z));
  // k1 = 0 only at the center, where the quotient is 0/0: the center is
  // inside, so take the limit's bound -min(r) there.
  const double rmin = std::min({r.x, r.y, r.z});
  return Solid(select(k1 - Expr(1e-300), Expr(-rmin), k0 * (k0 - Expr(1.0)) / k1), centered_box(r));
}

namespace {
// Exact box distance with half extents h centered at c.
Expr box_field(const vec3& h, const vec3& c) {
  const Expr qx = abs(x() - Expr(c.x)) - Expr(h.x);
  const Expr qy = abs(y() - Expr(c.y)) - Expr(h.y);
  const Expr qz = abs(z() - Expr(c.z)) - Expr(h.z);
  const Expr outside = length(max(qx, Expr(0.0)), max(qy, Expr(0.0)), max(qz, Expr(0.0)));
  const Expr inside = min(max(qx, max(qy, qz)), Expr(0.0));
  return outside + inside;
}
}  // namespace

Solid box(const vec3& size, const vec3& c) {
  require_positive("box", "size", size);
  require_finite("box", "center", c);
  return Solid(box_field(size / 2.0, c), centered_box(size / 2.0, c));
}

Solid rounded_box(const vec3& size, double radius) {
  require_positive("rounded_box", "size", size);
  require_positive("rounded_box", "radius", radius);
  const double lim = std::min({size.x, size.y, size.z}) / 2;
  if (radius > lim)
    throw Error(ErrorCode::InvalidArgument,
                "rounded_box: radius must be at most half the smallest size (" + num(lim) +
                    "), got " + num(radius));
  return Solid(box_field(size / 2.0 - vec3(radius), vec3(0.0)) - Expr(radius),
               centered_box(size / 2.0));
}

Solid cylinder(double r) {
  require_positive("cylinder", "radius", r);
  return Solid(length(x(), y()) - Expr(r),
               Box3(vec3(-r, -r, -kInf), vec3(r, r, kInf)));
}

Solid cylinder(double r, double h) {
  require_positive("cylinder", "radius", r);
  require_positive("cylinder", "height", h);
  const Expr dx = length(x(), y()) - Expr(r);
  const Expr dz = abs(z()) - Expr(h / 2);
  const Expr f = min(max(dx, dz), Expr(0.0)) + length(max(dx, Expr(0.0)), max(dz, Expr(0.0)));
  return Solid(f, centered_box(vec3(r, r, h / 2)));
}

Solid cone(double a) {
  if (!(a > 0.0 && a < std::numbers::pi / 2))
    throw Error(ErrorCode::InvalidArgument,
                "cone: the half-angle must be in (0, pi/2) radians, got " + num(a));
  return Solid(length(x(), y()) * Expr(std::cos(a)) - abs(z()) * Expr(std::sin(a)));
}

Solid cone(double r, double h) {
  require_positive("cone", "radius", r);
  require_positive("cone", "height", h);
  const double l = std::hypot(r, h);
  // Lateral surface through the apex (0, 0, h) and the base rim: distance
  // along the outward normal (h, r)/l of the (radial, z) half-plane.
  const Expr lateral = (length(x(), y()) * Expr(h) + (z() - Expr(h)) * Expr(r)) / Expr(l);
  return Solid(max(lateral, -z()), Box3(vec3(-r, -r, 0), vec3(r, r, h)));
}

Solid capsule(const vec3& a, const vec3& b, double r) {
  require_positive("capsule", "radius", r);
  require_finite("capsule", "a", a);
  require_finite("capsule", "b", b);
  Box3 h;
  h.expand(a).expand(b);
  return Solid(skeleton_distance(Skeleton::segment(a, b, r)) - Expr(r), h.padded(r));
}

Solid torus(double R, double r) {
  require_positive("torus", "major radius", R);
  require_positive("torus", "minor radius", r);
  if (!(r < R))
    throw Error(ErrorCode::InvalidArgument,
                "torus: the minor radius must be smaller than the major radius (r=" + num(r) +
                    ", R=" + num(R) + ")");
  return Solid(length(length(x(), y()) - Expr(R), z()) - Expr(r),
               centered_box(vec3(R + r, R + r, r)));
}

Solid quadric(const mat3& m, const vec3& b, double d) {
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) require_finite("quadric", "matrix entries", m[c][r]);
  require_finite("quadric", "b", b);
  require_finite("quadric", "d", d);
  const Expr p[3] = {x(), y(), z()};
  Expr f = Expr(d);
  for (int i = 0; i < 3; ++i) {
    const double mii = m[i][i];
    if (mii != 0.0) f = f + Expr(mii) * square(p[i]);
    for (int j = i + 1; j < 3; ++j) {
      const double mij = m[i][j] + m[j][i];  // symmetric part, both terms
      if (mij != 0.0) f = f + Expr(mij) * p[i] * p[j];
    }
    if (b[i] != 0.0) f = f + Expr(b[i]) * p[i];
  }
  return Solid(f);
}

Solid superellipsoid(const vec3& radii, double k, double r) {
  require_positive("superellipsoid", "radii", radii);
  require_positive("superellipsoid", "exponent", k);
  require_positive("superellipsoid", "level", r);
  const Expr f = pow(abs(x() / Expr(radii.x)), k) + pow(abs(y() / Expr(radii.y)), k) +
                 pow(abs(z() / Expr(radii.z)), k) - Expr(r);
  // |x/a|^k <= r  ⇒  |x| <= a r^(1/k).
  return Solid(f, centered_box(radii * std::pow(r, 1.0 / k)));
}

Solid superquadric(const vec3& radii, double e1, double e2) {
  require_positive("superquadric", "radii", radii);
  require_positive("superquadric", "e1", e1);
  require_positive("superquadric", "e2", e2);
  const Expr xy = pow(pow(abs(x() / Expr(radii.x)), 2.0 / e2) + pow(abs(y() / Expr(radii.y)), 2.0 / e2),
                      e2 / e1);
  return Solid(xy + pow(abs(z() / Expr(radii.z)), 2.0 / e1) - Expr(1.0), centered_box(radii));
}

Expr tpms_field(Tpms kind, double period) {
  require_positive("tpms", "period", period);
  const double w = 2.0 * std::numbers::pi / period;
  const Expr X = x() * Expr(w), Y = y() * Expr(w), Z = z() * Expr(w);
  switch (kind) {
    case Tpms::Gyroid:
      return sin(X) * cos(Y) + sin(Y) * cos(Z) + sin(Z) * cos(X);
    case Tpms::SchwarzP:
      return cos(X) + cos(Y) + cos(Z);
    case Tpms::Diamond:
      return sin(X) * sin(Y) * sin(Z) + sin(X) * cos(Y) * cos(Z) + cos(X) * sin(Y) * cos(Z) +
             cos(X) * cos(Y) * sin(Z);
  }
  return Expr(0.0);
}

Solid tpms(Tpms kind, double period, double thickness) {
  if (!(thickness >= 0.0) || !std::isfinite(thickness))
    throw Error(ErrorCode::InvalidArgument,
                "tpms: thickness must be a non-negative number, got " + num(thickness));
  const Expr g = tpms_field(kind, period);
  return Solid(thickness > 0 ? abs(g) - Expr(thickness) : g);
}

Solid gyroid(double period, double thickness) { return tpms(Tpms::Gyroid, period, thickness); }

// ----------------------------------------------------------- skeletons ----

Skeleton Skeleton::point(const vec3& p, double radius, double weight) {
  Skeleton s;
  s.kind = Kind::Point;
  s.a = p;
  s.radius = radius;
  s.weight = weight;
  return s;
}
Skeleton Skeleton::segment(const vec3& a, const vec3& b, double radius, double weight) {
  Skeleton s = point(a, radius, weight);
  s.kind = Kind::Segment;
  s.b = b;
  return s;
}
Skeleton Skeleton::triangle(const vec3& a, const vec3& b, const vec3& c, double radius,
                            double weight) {
  Skeleton s = segment(a, b, radius, weight);
  s.kind = Kind::Triangle;
  s.c = c;
  return s;
}

namespace {
struct V3 {
  Expr x, y, z;
};
V3 rel(const vec3& o) { return {x() - Expr(o.x), y() - Expr(o.y), z() - Expr(o.z)}; }
Expr dotc(const V3& v, const vec3& c) {
  Expr r = Expr(0.0);
  if (c.x != 0) r = r + v.x * Expr(c.x);
  if (c.y != 0) r = r + v.y * Expr(c.y);
  if (c.z != 0) r = r + v.z * Expr(c.z);
  return r;
}
// Distance from p to the segment a + t (b − a), t in [0, 1].
Expr segment_distance(const vec3& a, const vec3& b) {
  const vec3 ba = b - a;
  const double l2 = glm::dot(ba, ba);
  const V3 pa = rel(a);
  if (l2 == 0.0) return length(pa.x, pa.y, pa.z);
  const Expr t = clamp(dotc(pa, ba / l2), 0.0, 1.0);
  return length(pa.x - t * Expr(ba.x), pa.y - t * Expr(ba.y), pa.z - t * Expr(ba.z));
}
}  // namespace

Expr skeleton_distance(const Skeleton& s) {
  switch (s.kind) {
    case Skeleton::Kind::Point: {
      const V3 p = rel(s.a);
      return length(p.x, p.y, p.z);
    }
    case Skeleton::Kind::Segment:
      return segment_distance(s.a, s.b);
    case Skeleton::Kind::Triangle: {
      const vec3 ab = s.b - s.a, bc = s.c - s.b, ca = s.a - s.c;
      const vec3 nor = glm::cross(ab, -ca);
      const double n2 = glm::dot(nor, nor);
      if (!(n2 > 0.0)) {  // degenerate: distance to the longest edge
        const double l0 = glm::dot(ab, ab), l1 = glm::dot(bc, bc), l2 = glm::dot(ca, ca);
        if (l0 >= l1 && l0 >= l2) return segment_distance(s.a, s.b);
        if (l1 >= l2) return segment_distance(s.b, s.c);
        return segment_distance(s.c, s.a);
      }
      // Outside the prism over the triangle the nearest point is on an edge;
      // inside it, on the plane. The edge planes' signed distances decide.
      const vec3 e[3] = {ab, bc, ca};
      const vec3 o[3] = {s.a, s.b, s.c};
      std::vector<Expr> side;
      for (int i = 0; i < 3; ++i) side.push_back(dotc(rel(o[i]), glm::cross(e[i], nor)));
      const Expr outside = max(side);  // > 0 outside the prism
      const Expr edges = min(min(segment_distance(s.a, s.b), segment_distance(s.b, s.c)),
                             segment_distance(s.c, s.a));
      const Expr plane = abs(dotc(rel(s.a), nor / std::sqrt(n2)));
      return select(outside, plane, edges);
    }
  }
  return Expr(0.0);
}

Expr blobby_density(std::span<const Skeleton> skeletons, Falloff falloff, double blobbiness) {
  std::vector<Expr> terms;
  for (const auto& s : skeletons) {
    const Expr d = skeleton_distance(s);
    const double R = s.radius;
    Expr F;
    switch (falloff) {
      case Falloff::Wyvill: {
        const Expr t = min(square(d) * Expr(1.0 / (R * R)), Expr(1.0));
        F = ((Expr(-4.0 / 9.0) * t + Expr(17.0 / 9.0)) * t - Expr(22.0 / 9.0)) * t + Expr(1.0);
        break;
      }
      case Falloff::Blinn:
        F = exp(square(d) * Expr(-blobbiness / (R * R)));
        break;
      case Falloff::Metaball: {
        // 3/2 (1 − min(t,1))² − 9/2 (min(t,1/3) − 1/3)², t = r/R: equals
        // 1 − 3t² below 1/3 and 3/2 (1 − t)² up to 1, 0 beyond (C¹).
        const Expr t = d * Expr(1.0 / R);
        F = Expr(1.5) * square(Expr(1.0) - min(t, Expr(1.0))) -
            Expr(4.5) * square(min(t, Expr(1.0 / 3.0)) - Expr(1.0 / 3.0));
        break;
      }
    }
    terms.push_back(s.weight == 1.0 ? F : Expr(s.weight) * F);
  }
  return sum(terms);
}

Expr soft_sphere_density(const vec3& center, double inner, double outer) {
  require_finite("soft_sphere_density", "center", center);
  if (!(inner >= 0.0 && inner < outer && std::isfinite(outer)))
    throw Error(ErrorCode::InvalidArgument, "soft_sphere_density: needs 0 <= inner < outer, got inner=" +
                                                num(inner) + ", outer=" + num(outer));
  const Expr r = length(x() - Expr(center.x), y() - Expr(center.y), z() - Expr(center.z));
  const Expr t = clamp((r - Expr(inner)) * Expr(1.0 / (outer - inner)), 0.0, 1.0);
  return Expr(1.0) - square(t) * (Expr(3.0) - Expr(2.0) * t);
}

Solid threshold(const Expr& density, double level, const Box3& hint) {
  require_finite("threshold", "level", level);
  return Solid(Expr(level) - density, hint);
}

Solid displace(const Solid& s, const Expr& d) {
  Box3 h = s.bounds_hint();
  if (h.is_finite()) {
    IntervalEvaluator ev(compile(d));
    // Bound |d| on the hint, then on the hint grown by that bound.
    double reach = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      const Interval r = ev.eval(h.padded(reach));
      const double m = std::max(std::fabs(r.lo), std::fabs(r.hi));
      if (!std::isfinite(m)) {
        reach = kInf;
        break;
      }
      reach = std::max(reach, m);
    }
    h = std::isfinite(reach) ? h.padded(reach) : Box3::everything();
  }
  return Solid(s.field() + d, h);
}

Solid blobby(std::span<const Skeleton> skeletons, Falloff falloff, double iso, double blobbiness) {
  if (skeletons.empty()) throw Error(ErrorCode::InvalidArgument, "blobby: needs at least one skeleton");
  require_positive("blobby", "iso level", iso);
  require_positive("blobby", "blobbiness", blobbiness);
  double total = 0.0;
  for (std::size_t i = 0; i < skeletons.size(); ++i) {
    const auto& s = skeletons[i];
    const std::string where = "blobby: skeleton " + std::to_string(i);
    require_positive(where.c_str(), "radius", s.radius);
    require_finite(where.c_str(), "weight", s.weight);
    require_finite(where.c_str(), "a", s.a);
    require_finite(where.c_str(), "b", s.b);
    require_finite(where.c_str(), "c", s.c);
    if (s.weight > 0) total += s.weight;
  }
  // Bounds: beyond the support (R for Wyvill and metaball; for Blinn where
  // the total positive weight times the falloff drops below iso) no density.
  Box3 h;
  for (const auto& s : skeletons) {
    if (s.weight <= 0) continue;
    double reach = s.radius;
    if (falloff == Falloff::Blinn) {
      const double ratio = total / iso;
      reach = ratio > 1.0 ? s.radius * std::sqrt(std::log(ratio) / blobbiness) : 0.0;
    }
    Box3 e;
    e.expand(s.a);
    if (s.kind != Skeleton::Kind::Point) e.expand(s.b);
    if (s.kind == Skeleton::Kind::Triangle) e.expand(s.c);
    h.expand(e.padded(reach));
  }
  return Solid(Expr(iso) - blobby_density(skeletons, falloff, blobbiness), h);
}

}  // namespace geom
