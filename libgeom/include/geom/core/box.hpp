#pragma once
/// @file
/// Axis-aligned box in 3D.

#include <algorithm>
#include <limits>

#include <geom/core/types.hpp>

namespace geom {

/// Axis-aligned box [min, max]. The default box is empty (min = +inf,
/// max = -inf), the identity of unite(); a box with min == max is a point and
/// not empty. Plain value type; all operations are O(1).
struct Box3 {
  vec3 min{std::numeric_limits<double>::infinity()};
  vec3 max{-std::numeric_limits<double>::infinity()};

  Box3() = default;
  Box3(const vec3& lo, const vec3& hi) : min(lo), max(hi) {}

  /// The empty box.
  [[nodiscard]] static Box3 empty() noexcept { return {}; }
  /// The box of all space (infinite extent).
  [[nodiscard]] static Box3 everything() noexcept {
    const double inf = std::numeric_limits<double>::infinity();
    return {vec3(-inf), vec3(inf)};
  }

  [[nodiscard]] bool is_empty() const noexcept {
    return !(min.x <= max.x && min.y <= max.y && min.z <= max.z);
  }
  /// True when every bound is finite (and the box is not empty).
  [[nodiscard]] bool is_finite() const noexcept;

  /// Grow to contain p (returns *this for chaining).
  Box3& expand(const vec3& p) noexcept {
    min = glm::min(min, p);
    max = glm::max(max, p);
    return *this;
  }
  /// Grow to contain b.
  Box3& expand(const Box3& b) noexcept {
    if (!b.is_empty()) {
      min = glm::min(min, b.min);
      max = glm::max(max, b.max);
    }
    return *this;
  }

  [[nodiscard]] bool contains(const vec3& p) const noexcept {
    return p.x >= min.x && p.x <= max.x && p.y >= min.y && p.y <= max.y &&
           p.z >= min.z && p.z <= max.z;
  }
  /// True when b lies inside this box; the empty box is inside every box.
  [[nodiscard]] bool contains(const Box3& b) const noexcept {
    return b.is_empty() || (contains(b.min) && contains(b.max));
  }
  [[nodiscard]] bool intersects(const Box3& b) const noexcept {
    return !intersection(*this, b).is_empty();
  }

  /// Center; undefined (NaN) for an empty box.
  [[nodiscard]] vec3 center() const noexcept { return 0.5 * (min + max); }
  /// Extent per axis; zero for an empty box.
  [[nodiscard]] vec3 size() const noexcept {
    return is_empty() ? vec3(0.0) : max - min;
  }
  [[nodiscard]] double volume() const noexcept {
    const vec3 s = size();
    return s.x * s.y * s.z;
  }
  [[nodiscard]] double diagonal() const noexcept { return glm::length(size()); }
  /// Index (0, 1, 2) of the longest axis.
  [[nodiscard]] int longest_axis() const noexcept {
    const vec3 s = size();
    return s.x >= s.y ? (s.x >= s.z ? 0 : 2) : (s.y >= s.z ? 1 : 2);
  }
  /// Box grown by d on every side (shrunk for d < 0; may become empty).
  [[nodiscard]] Box3 padded(double d) const noexcept {
    if (is_empty()) return *this;
    return {min - vec3(d), max + vec3(d)};
  }
  /// Corner i (bit 0: x, bit 1: y, bit 2: z select max over min).
  [[nodiscard]] vec3 corner(int i) const noexcept {
    return {(i & 1) ? max.x : min.x, (i & 2) ? max.y : min.y,
            (i & 4) ? max.z : min.z};
  }

  friend Box3 unite(const Box3& a, const Box3& b) noexcept {
    Box3 r = a;
    r.expand(b);
    return r;
  }
  friend Box3 intersection(const Box3& a, const Box3& b) noexcept {
    if (a.is_empty() || b.is_empty()) return {};
    Box3 r{glm::max(a.min, b.min), glm::min(a.max, b.max)};
    return r.is_empty() ? Box3{} : r;
  }
  /// Equal bounds, or both empty.
  friend bool operator==(const Box3& a, const Box3& b) noexcept {
    if (a.is_empty() || b.is_empty()) return a.is_empty() == b.is_empty();
    return a.min == b.min && a.max == b.max;
  }
};

}  // namespace geom
