// The coarsening's surface -> mesh test (detail::NearTriangle, an internal
// header-only helper): its shortcuts (plane distance, projection inside)
// must give the answer of the point-triangle distance, on well-shaped
// triangles and on slivers as thin as the coarsening lets through (height
// 1e-9 of the longest side; degenerate ones are rejected before any
// distance is asked for), for points on either side of the bound. Checked
// against the distance in long double wherever the bound is farther from it
// than the rounding of either double computation (a relative 1e-9, or the
// coordinates' rounding where the distance is tiny next to them).
#include <algorithm>
#include <cmath>
#include <random>

#include "../../../libgeom/src/tessellate/near_triangle.hpp"

#include "support/test_support.hpp"

using geom::vec3;
using geom::detail::dist2_point_triangle;
using geom::detail::NearTriangle;

namespace {

using L = long double;
struct LV {
  L x, y, z;
};
LV lv(const vec3& v) { return {v.x, v.y, v.z}; }
LV operator-(const LV& a, const LV& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
LV operator+(const LV& a, const LV& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
LV operator*(L s, const LV& a) { return {s * a.x, s * a.y, s * a.z}; }
L dot(const LV& a, const LV& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

// Squared distance from p to the segment ab.
L seg2(const LV& p, const LV& a, const LV& b) {
  const LV ab = b - a;
  const L n = dot(ab, ab);
  L t = n > 0 ? dot(p - a, ab) / n : 0;
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  const LV d = p - (a + t * ab);
  return dot(d, d);
}

LV cross(const LV& a, const LV& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// The reference: the plane distance when the point is over the triangle
// (signs of triple products), else the nearest edge; a triangle that is a
// segment up to rounding (normal below 1e-10 of its sides) has only edges.
L reference2(const vec3& pd, const vec3& ad, const vec3& bd, const vec3& cd) {
  const LV p = lv(pd), a = lv(ad), b = lv(bd), c = lv(cd);
  const LV n = cross(b - a, c - a);
  const L nn = dot(n, n);
  if (nn > 1e-20L * dot(b - a, b - a) * dot(c - a, c - a) &&
      dot(cross(b - a, p - a), n) >= 0 && dot(cross(c - b, p - b), n) >= 0 && dot(cross(a - c, p - c), n) >= 0) {
    const L s = dot(p - a, n);
    return s * s / nn;
  }
  return std::min({seg2(p, a, b), seg2(p, b, c), seg2(p, c, a)});
}

}  // namespace

TEST_CASE("adaptive: the quick surface-to-mesh test answers like the exact distance", "[tessellate][adaptive]") {
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  const auto rv = [&] { return vec3(u(rng), u(rng), u(rng)); };
  long total = 0, inside = 0;
  for (int t = 0; t < 4000; ++t) {
    vec3 a = rv(), b = rv(), c = rv();
    switch (t % 5) {
      case 1: c = a + (b - a) * unit(rng) + 1e-7 * rv(); break;  // sliver
      case 2: c = a + (b - a) * unit(rng) + 1e-9 * glm::length(b - a) * rv(); break;  // the thinnest used
      case 3: c = 0.5 * (a + b) + 1e-4 * rv(); break;             // a flat obtuse one
      case 4: a *= 1e3; b = a + 1e-3 * rv(); c = a + 1e-3 * rv(); break;  // small, far from the origin
      default: break;
    }
    const NearTriangle near(a, b, c);
    const double scale = std::sqrt(std::max({glm::dot(b - a, b - a), glm::dot(c - a, c - a), 1e-30}));
    for (int k = 0; k < 60; ++k) {
      // A point of the triangle (inside, on an edge or a corner) moved off
      // it, and bounds just above and below its distance, and far from it.
      double w0 = unit(rng), w1 = unit(rng);
      if (w0 + w1 > 1.0) w0 = 1.0 - w0, w1 = 1.0 - w1;
      if (k % 4 == 1) w1 = 0.0;
      if (k % 4 == 2) w0 = w1 = 0.0;
      const vec3 on = a + w0 * (b - a) + w1 * (c - a);
      const vec3 p = on + (k % 3 == 0 ? 1e-3 : 0.3) * scale * rv();
      const double ref = static_cast<double>(reference2(p, a, b, c));
      const double coords = glm::length(p) + glm::length(a) + glm::length(b) + glm::length(c);
      for (const double rel : {1.0 + 1e-8, 1.0 - 1e-8, 1.0 + 1e-6, 1.0 - 1e-6, 2.0, 0.5}) {
        const double r2 = ref * rel;
        // (Within the rounding of the double computations, either answer is right.)
        if (std::fabs(ref - r2) <= 1e-9 * r2 + 64.0 * 2.2e-16 * coords * std::sqrt(std::max(r2, ref))) continue;
        const bool truth = ref <= r2;
        CHECK(near.within(p, r2) == truth);
        CHECK((dist2_point_triangle(p, a, b, c) <= r2) == truth);
        ++total;
        inside += truth ? 1 : 0;
      }
    }
  }
  // Both answers occur often.
  CHECK(inside > total / 4);
  CHECK(inside < 3 * total / 4);
}
