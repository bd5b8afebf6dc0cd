#pragma once
// Control cages shared by the subdiv tests (built in code so the tests do not
// depend on file readers).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <geom/subdiv/subdivision_surface.hpp>

namespace test {

/// The cube [-1, 1]^3: vertex x + 2y + 4z at (2x-1, 2y-1, 2z-1), six quads
/// counter-clockwise seen from outside.
inline geom::SubdivCage cube_cage() {
  geom::SubdivCage c;
  for (int i = 0; i < 8; ++i) c.positions.push_back({2.0 * (i & 1) - 1, 2.0 * ((i >> 1) & 1) - 1, 2.0 * ((i >> 2) & 1) - 1});
  c.face_sizes.assign(6, 4);
  c.face_indices = {0, 2, 3, 1, 4, 5, 7, 6, 0, 1, 5, 4, 2, 6, 7, 3, 0, 4, 6, 2, 1, 3, 7, 5};
  return c;
}

/// The 12 edges of cube_cage() as creases of sharpness s.
inline std::vector<geom::Crease> cube_edges(double s) {
  std::vector<geom::Crease> e;
  for (geom::index_t a = 0; a < 8; ++a)
    for (int bit = 0; bit < 3; ++bit) {
      const geom::index_t b = a | (1u << bit);
      if (b != a) e.push_back({a, b, s});
    }
  return e;
}

/// Regular icosahedron with vertices on the sphere of radius sqrt(1 + phi^2),
/// faces oriented outward.
inline geom::SubdivCage icosahedron_cage() {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  geom::SubdivCage c;
  c.positions = {{-1, p, 0}, {1, p, 0}, {-1, -p, 0}, {1, -p, 0}, {0, -1, p}, {0, 1, p},
                 {0, -1, -p}, {0, 1, -p}, {p, 0, -1}, {p, 0, 1}, {-p, 0, -1}, {-p, 0, 1}};
  const int f[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                        {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                        {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (const auto& t : f) {
    geom::index_t a = static_cast<geom::index_t>(t[0]), b = static_cast<geom::index_t>(t[1]),
                  d = static_cast<geom::index_t>(t[2]);
    const geom::vec3 n = glm::cross(c.positions[b] - c.positions[a], c.positions[d] - c.positions[a]);
    if (glm::dot(n, c.positions[a] + c.positions[b] + c.positions[d]) < 0) std::swap(b, d);
    c.face_sizes.push_back(3);
    c.face_indices.insert(c.face_indices.end(), {a, b, d});
  }
  return c;
}

/// An (n+1)×(n+1) grid of vertices over [0, n]^2 with heights z(i, j), n×n quads.
template <class Z>
geom::SubdivCage grid_cage(int n, Z z) {
  geom::SubdivCage c;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) c.positions.push_back({double(i), double(j), z(i, j)});
  auto id = [n](int i, int j) { return static_cast<geom::index_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      c.face_sizes.push_back(4);
      c.face_indices.insert(c.face_indices.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return c;
}

/// An open cage: a pentagon with a triangle and a quad on two of its edges.
inline geom::SubdivCage mixed_cage() {
  geom::SubdivCage c;
  c.positions = {{0, 0, 0}, {2, 0, 0.2}, {2.6, 1.6, 0.1}, {1, 2.6, 0.3}, {-0.6, 1.6, 0},
                 {1, -1.5, 0.4}, {3.5, 0.5, 0}, {3.2, 2.8, 0.5}};
  c.face_sizes = {5, 3, 4};
  c.face_indices = {0, 1, 2, 3, 4, 0, 5, 1, 1, 6, 7, 2};
  return c;
}

/// Counts of a triangle mesh's edges by the number of triangles using them:
/// returns true when every edge has exactly two triangles (closed 2-manifold
/// without boundary), with opposite orientations.
inline bool closed_and_oriented(const geom::Mesh& m) {
  std::vector<std::pair<std::uint64_t, int>> half;
  half.reserve(m.triangles.size() * 3);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const auto a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      half.push_back({(std::uint64_t(a) << 32) | b, 1});
    }
  std::sort(half.begin(), half.end());
  for (std::size_t i = 1; i < half.size(); ++i)
    if (half[i].first == half[i - 1].first) return false;  // same directed edge twice
  for (const auto& h : half) {
    const std::uint64_t rev = (h.first << 32) | (h.first >> 32);
    if (!std::binary_search(half.begin(), half.end(), std::make_pair(rev, 1))) return false;
  }
  return true;
}

/// Signed volume of a triangle mesh (divergence theorem).
inline double volume(const geom::Mesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += glm::dot(m.positions[t[0]], glm::cross(m.positions[t[1]], m.positions[t[2]])) / 6.0;
  return v;
}

}  // namespace test
