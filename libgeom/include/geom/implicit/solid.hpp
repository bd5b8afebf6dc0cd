#pragma once
/// @file
/// geom::Solid: the region {p : f(p) < 0} of a field, with CSG, transforms,
/// blends and the primitive builders. Fields are negative inside, positive
/// outside and zero on the surface. Each primitive documents its field and
/// whether it is an exact signed distance (|∇f| = 1 and |f| = distance to the
/// surface) or only distance-like (same zero set and sign).

#include <span>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/types.hpp>
#include <geom/implicit/expr.hpp>

namespace geom {

/// A solid region {p : field(p) < 0}. Immutable; operations return new
/// solids that share their operands' expression DAGs.
///
/// Every solid carries a conservative bounding box hint (infinite when
/// unknown or unbounded) derived structurally from its construction; the
/// tight bounds come from interval arithmetic (solid_bounds() in query.hpp).
class Solid {
 public:
  /// The region where `field` < 0; `hint` is a box known to contain it.
  explicit Solid(Expr field, const Box3& hint = Box3::everything());

  [[nodiscard]] const Expr& field() const noexcept { return field_; }
  [[nodiscard]] const Box3& bounds_hint() const noexcept { return hint_; }

  // --- transforms (the inverse map is applied to the coordinates) ----------
  [[nodiscard]] Solid translate(const vec3& offset) const;
  /// Rotation about an axis through the origin by `angle` radians (right hand).
  [[nodiscard]] Solid rotate(const vec3& axis, double angle) const;
  /// Rotation by a unit quaternion (w, x, y, z); @throws Error if not finite or zero.
  [[nodiscard]] Solid rotate(const vec4& quaternion_wxyz) const;
  /// Rotation by Euler angles (radians) about x, then y, then z (extrinsic).
  [[nodiscard]] Solid rotate_euler(const vec3& angles) const;
  /// Uniform scale about the origin: an exact distance stays exact (f is
  /// multiplied back by s). @throws Error if s <= 0 or not finite.
  [[nodiscard]] Solid scale(double s) const;
  /// Non-uniform scale: the field is f(x/sx, y/sy, z/sz) · min(s) — a
  /// distance bound (never overestimates), not exact. @throws Error if any s <= 0.
  [[nodiscard]] Solid scale(const vec3& s) const;
  /// Mirror image in the plane n·x = d (n need not be unit).
  [[nodiscard]] Solid mirror(const vec3& normal, double d = 0.0) const;
  /// General affine map (the last row must be 0 0 0 1 and the 3×3 part
  /// invertible): the field is f(M⁻¹ p). @throws Error otherwise.
  [[nodiscard]] Solid transform(const mat4& m) const;

  // --- offsets -------------------------------------------------------------
  /// Dilate (r > 0) or erode (r < 0) by r: field − r (exact for exact fields).
  [[nodiscard]] Solid offset(double r) const;
  /// Shell of the given thickness centered on the surface: |f| − t/2.
  /// @throws Error if thickness <= 0.
  [[nodiscard]] Solid shell(double thickness) const;

 private:
  Expr field_;
  Box3 hint_;
};

// --- CSG -------------------------------------------------------------------
/// Union min(a, b), intersection max(a, b), difference max(a, −b),
/// complement −a. Exact distances stay exact outside (union) or inside
/// (intersection); elsewhere the result is a distance bound.
[[nodiscard]] Solid unite(const Solid& a, const Solid& b);
[[nodiscard]] Solid intersect(const Solid& a, const Solid& b);
[[nodiscard]] Solid difference(const Solid& a, const Solid& b);
[[nodiscard]] Solid complement(const Solid& a);
/// n-ary forms as balanced trees; @throws Error if empty.
[[nodiscard]] Solid unite(std::span<const Solid> solids);
[[nodiscard]] Solid intersect(std::span<const Solid> solids);
inline Solid operator|(const Solid& a, const Solid& b) { return unite(a, b); }
inline Solid operator&(const Solid& a, const Solid& b) { return intersect(a, b); }
inline Solid operator-(const Solid& a, const Solid& b) { return difference(a, b); }
inline Solid operator~(const Solid& a) { return complement(a); }

/// Smooth (blended) Booleans with blend radius r > 0 (polynomial smooth
/// min/max: the result differs from the sharp one only where the fields are
/// within r of each other, by at most r/4). @throws Error if r <= 0.
[[nodiscard]] Solid smooth_union(const Solid& a, const Solid& b, double r);
[[nodiscard]] Solid smooth_intersection(const Solid& a, const Solid& b, double r);
[[nodiscard]] Solid smooth_difference(const Solid& a, const Solid& b, double r);
/// The polynomial smooth minimum used above, on raw fields.
[[nodiscard]] Expr smooth_min(const Expr& a, const Expr& b, double r);
[[nodiscard]] Expr smooth_max(const Expr& a, const Expr& b, double r);

/// The most copies of linear_array / polar_array: more would build a tape of
/// millions of instructions (minutes, gigabytes) rather than a solid.
inline constexpr int kMaxArrayCount = 100000;
/// `count` copies of s translated by i·step (i = 0..count−1), united.
/// @throws Error(InvalidArgument) unless 1 <= count <= kMaxArrayCount.
[[nodiscard]] Solid linear_array(const Solid& s, int count, const vec3& step);
/// `count` copies of s rotated about the axis through the origin by
/// i·angle/count (angle = 2π: full circle), united. Count as linear_array.
[[nodiscard]] Solid polar_array(const Solid& s, int count, const vec3& axis,
                                double angle = 6.283185307179586);

// --- primitives ------------------------------------------------------------
/// Half-space n·p + d < 0 (field (n·p + d)/|n|: exact). Unbounded.
[[nodiscard]] Solid half_space(const vec3& normal, double d);
/// Sphere |p − c| − r: exact.
[[nodiscard]] Solid sphere(double radius, const vec3& center = vec3(0.0));
/// Ellipsoid (x/a)² + (y/b)² + (z/c)² − 1: algebraic, not a distance.
[[nodiscard]] Solid ellipsoid(const vec3& radii);
/// Ellipsoid with the distance-like field k0 (k0 − 1) / k1, k0 = |p/r|,
/// k1 = |p/r²| (close to the distance near the surface; a bound for spheres).
[[nodiscard]] Solid ellipsoid_distance(const vec3& radii);
/// Axis-aligned box of the given full size centered at c: exact distance.
[[nodiscard]] Solid box(const vec3& size, const vec3& center = vec3(0.0));
/// Box with edges and corners rounded by `radius` (<= half the smallest
/// size): exact distance.
[[nodiscard]] Solid rounded_box(const vec3& size, double radius);
/// Infinite cylinder about the z axis: √(x² + y²) − r, exact.
[[nodiscard]] Solid cylinder(double radius);
/// Cylinder about the z axis, |z| <= height/2, with flat caps: exact.
[[nodiscard]] Solid cylinder(double radius, double height);
/// Infinite double cone about z with apex at the origin and half-angle a
/// (0 < a < π/2): √(x² + y²) cos a − |z| sin a, exact distance to the cone.
[[nodiscard]] Solid cone(double half_angle);
/// Capped cone: base disc of `radius` at z = 0, apex at z = height:
/// intersection of the lateral cone's exact field with the base plane
/// (a distance bound, exact near the lateral surface and the base).
[[nodiscard]] Solid cone(double radius, double height);
/// Capsule: points within r of the segment ab; exact.
[[nodiscard]] Solid capsule(const vec3& a, const vec3& b, double radius);
/// Torus about the z axis: |(√(x² + y²) − R, z)| − r, exact. Needs 0 < r < R.
[[nodiscard]] Solid torus(double major_radius, double minor_radius);
/// General quadric pᵀ M p + b·p + d (M symmetric; the symmetric part of M is
/// used): algebraic. Unbounded unless M is positive definite.
[[nodiscard]] Solid quadric(const mat3& m, const vec3& b, double d);
/// Superellipsoid |x/a|^k + |y/b|^k + |z/c|^k − r (k > 0): algebraic.
[[nodiscard]] Solid superellipsoid(const vec3& radii, double k, double r = 1.0);
/// Two-exponent superellipsoid (Barr's superquadric):
/// (|x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1) − 1, e1, e2 > 0.
[[nodiscard]] Solid superquadric(const vec3& radii, double e1, double e2);

/// Triply periodic surfaces with period `period` (one cell), as sheet solids
/// of the given thickness in field units (|g| − t) or, with thickness 0, the
/// network solid g < 0. Unbounded: intersect with a part before meshing.
enum class Tpms { Gyroid, SchwarzP, Diamond };
[[nodiscard]] Expr tpms_field(Tpms kind, double period);
[[nodiscard]] Solid gyroid(double period, double thickness);
[[nodiscard]] Solid tpms(Tpms kind, double period, double thickness);

// --- skeletal ("blobby") primitives ------------------------------------------
/// Falloff F(r) of a skeleton's density with the distance r to it, R its
/// radius of influence:
/// - Wyvill: −4/9 s³ + 17/9 s² − 22/9 s + 1 with s = r²/R² (zero beyond R);
/// - Blinn:  exp(−B r²/R²) (B = blobbiness; infinite support);
/// - Metaball (Nishimura): 1 − 3r²/R² for r <= R/3, 3/2 (1 − r/R)² up to R.
enum class Falloff { Wyvill, Blinn, Metaball };

/// One skeleton element: a point (a), a segment (a, b) or a triangle (a, b, c),
/// its radius of influence and its weight (density scale; negative subtracts).
struct Skeleton {
  enum class Kind { Point, Segment, Triangle };
  Kind kind = Kind::Point;
  vec3 a{0.0}, b{0.0}, c{0.0};
  double radius = 1.0;
  double weight = 1.0;
  static Skeleton point(const vec3& p, double radius, double weight = 1.0);
  static Skeleton segment(const vec3& a, const vec3& b, double radius, double weight = 1.0);
  static Skeleton triangle(const vec3& a, const vec3& b, const vec3& c, double radius,
                           double weight = 1.0);
};

/// Exact distance field to a skeleton element (point, segment, triangle).
[[nodiscard]] Expr skeleton_distance(const Skeleton& s);
/// Density Σ wᵢ F(rᵢ) of the skeletons (a field, positive near them).
[[nodiscard]] Expr blobby_density(std::span<const Skeleton> skeletons, Falloff falloff,
                                  double blobbiness = 1.0);
/// The solid where the density exceeds `iso` (field iso − density).
/// @throws Error if there are no skeletons, radii <= 0 or iso <= 0.
[[nodiscard]] Solid blobby(std::span<const Skeleton> skeletons, Falloff falloff = Falloff::Wyvill,
                           double iso = 0.5, double blobbiness = 1.0);

// --- density fields and hypertexture ---------------------------------------
/// Density of a soft sphere (Perlin–Hoffert): 1 within `inner` of c, falling
/// to 0 at `outer` along the C¹ cubic 1 − 3t² + 2t³, t = (r − inner) /
/// (outer − inner), and 0 beyond. @throws Error unless 0 <= inner < outer.
[[nodiscard]] Expr soft_sphere_density(const vec3& center, double inner, double outer);
/// The solid where `density` exceeds `level` (field level − density), with
/// the bounds hint given. @throws Error if level is not finite.
[[nodiscard]] Solid threshold(const Expr& density, double level, const Box3& hint = Box3::everything());
/// Hypertexture: the solid with field f + d (d > 0 carves, d < 0 grows; e.g.
/// d = a · turbulence). The hint grows by a bound on |d| from interval
/// arithmetic (exact displacement distance when f is a distance field; for
/// other fields the surface moves by |d| / |∇f|).
[[nodiscard]] Solid displace(const Solid& s, const Expr& d);

}  // namespace geom
