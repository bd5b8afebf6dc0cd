#pragma once
// Small hand-made meshes for the mesh tests.

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include <geom/mesh/mesh.hpp>

namespace fixture {

using geom::Mesh;
using geom::vec3;

/// Axis-aligned box [lo, hi], 8 vertices, 12 outward triangles.
inline Mesh cube(const vec3& lo = vec3(0.0), const vec3& hi = vec3(1.0)) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.emplace_back((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

/// Tetrahedron with corners 0, e_x, e_y, e_z (volume 1/6), outward.
inline Mesh tetrahedron() {
  Mesh m;
  m.positions = {vec3(0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0), vec3(0, 0, 1)};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

/// UV sphere of radius r: rings × segments grid with poles.
inline Mesh sphere(double r, int rings, int segments) {
  Mesh m;
  using geom::index_t;
  m.positions.emplace_back(0, 0, r);
  for (int i = 1; i < rings; ++i) {
    const double th = std::numbers::pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * std::numbers::pi * j / segments;
      m.positions.emplace_back(r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph),
                               r * std::cos(th));
    }
  }
  m.positions.emplace_back(0, 0, -r);
  const auto ring = [&](int i, int j) {
    return static_cast<index_t>(1 + (i - 1) * segments + (j % segments));
  };
  const auto south = static_cast<index_t>(m.positions.size() - 1);
  for (int j = 0; j < segments; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i + 1 < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      m.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  for (int j = 0; j < segments; ++j) m.triangles.push_back({south, ring(rings - 1, j + 1), ring(rings - 1, j)});
  return m;
}

/// Torus with major radius R, minor r, n × k grid, outward.
inline Mesh torus(double R, double r, int n, int k) {
  Mesh m;
  using geom::index_t;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      const double u = 2 * std::numbers::pi * i / n, v = 2 * std::numbers::pi * j / k;
      m.positions.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                               r * std::sin(v));
    }
  const auto id = [&](int i, int j) { return static_cast<index_t>((i % n) * k + (j % k)); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

/// A fresh empty folder under the build tree's temp dir.
inline std::filesystem::path temp_dir(const std::string& name) {
  const auto p = std::filesystem::temp_directory_path() / ("libgeom_mesh_test_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

/// Write raw bytes to a file.
inline std::string write_file(const std::filesystem::path& p, const std::string& bytes) {
  FILE* f = std::fopen(p.string().c_str(), "wb");
  std::fwrite(bytes.data(), 1, bytes.size(), f);
  std::fclose(f);
  return p.string();
}

}  // namespace fixture
