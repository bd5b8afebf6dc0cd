// OpenMesh conversion and check_mesh timings on a ~1M-triangle mesh.
// Prints one markdown table row per case (best of 5 runs, seconds).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include <geom/mesh/check.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/mesh/openmesh.hpp>

namespace {

geom::Mesh sphere(int rings, int segments) {
  using geom::index_t;
  geom::Mesh m;
  m.positions.emplace_back(0, 0, 1);
  for (int i = 1; i < rings; ++i) {
    const double th = std::numbers::pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * std::numbers::pi * j / segments;
      m.positions.emplace_back(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    }
  }
  m.positions.emplace_back(0, 0, -1);
  const auto ring = [&](int i, int j) { return static_cast<index_t>(1 + (i - 1) * segments + (j % segments)); };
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

template <class F>
double best(F&& f, int repeat = 5) {
  double b = 1e30;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    b = std::min(b, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return b;
}

}  // namespace

int main() {
  const geom::Mesh m = sphere(501, 1000);  // 1,000,000 triangles
  std::size_t sink = 0;
  const double to = best([&] { sink += geom::to_openmesh(m).n_faces(); });
  const geom::TriMesh om = geom::to_openmesh(m);
  const double from = best([&] { sink += geom::from_openmesh(om).num_triangles(); });
  geom::CheckOptions fast;
  fast.self_intersections = false;
  const double check = best([&] { sink += geom::check_mesh(m, fast).num_edges; });
  const double full = best([&] { sink += geom::check_mesh(m).num_intersecting_pairs; }, 1);
  std::printf("| Mesh -> OpenMesh TriMesh, %zu triangles | %.3f s |\n", m.num_triangles(), to);
  std::printf("| OpenMesh TriMesh -> Mesh | %.3f s |\n", from);
  std::printf("| check_mesh without self-intersections | %.3f s |\n", check);
  std::printf("| check_mesh with self-intersections (CGAL) | %.3f s |\n", full);
  return sink == 0;
}
