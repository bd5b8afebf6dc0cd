#pragma once
// Linear-time edge and vertex adjacency of a triangle mesh, without hashing:
// half-edges are bucketed by their smaller vertex (counting sort), and each
// (small) bucket is sorted by the larger vertex.

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include <geom/core/progress.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/mesh/mesh_ops.hpp>

namespace geom::detail {

/// One half-edge: the directed edge from corner c to corner c+1 of triangle
/// t, stored in the bucket of min(a, b).
struct HalfEdge {
  index_t hi;         // the larger vertex
  index_t triangle;   // triangle index
  std::uint8_t corner;  // 0..2: edge tri[corner] -> tri[corner+1]
  bool forward;       // true when tri[corner] < tri[corner+1]
};

/// Undirected edges of a mesh grouped from half-edges. Edge e has vertices
/// (lo[e], hi[e]) and half-edges half[first[e] .. first[e+1]).
struct EdgeTable {
  std::vector<index_t> lo, hi;
  std::vector<std::size_t> first;  // edges + 1 entries, into `half`
  std::vector<HalfEdge> half;      // grouped by edge
  [[nodiscard]] std::size_t size() const noexcept { return lo.size(); }
  [[nodiscard]] std::size_t count(std::size_t e) const noexcept {
    return first[e + 1] - first[e];
  }
};

/// Builds the edge table; triangles with a repeated corner contribute no
/// half-edge for the collapsed edge. Indices must be < n (validated before).
inline EdgeTable build_edges(const Mesh& mesh) {
  const std::size_t n = mesh.positions.size();
  const std::size_t m = mesh.triangles.size();
  std::vector<std::size_t> start(n + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const index_t a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      if (a != b) ++start[std::min(a, b) + 1];
    }
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<HalfEdge> bucket(start[n]);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t ti = 0; ti < m; ++ti) {
      const auto& t = mesh.triangles[ti];
      for (int k = 0; k < 3; ++k) {
        const index_t a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
        if (a == b) continue;
        const index_t lo = std::min(a, b);
        bucket[fill[lo]++] = HalfEdge{std::max(a, b), static_cast<index_t>(ti),
                                      static_cast<std::uint8_t>(k), a < b};
      }
    }
  }
  EdgeTable et;
  et.lo.reserve(bucket.size() / 2 + 1);
  et.hi.reserve(bucket.size() / 2 + 1);
  et.first.reserve(bucket.size() / 2 + 2);
  for (std::size_t v = 0; v < n; ++v) {
    const auto b = bucket.begin() + static_cast<std::ptrdiff_t>(start[v]);
    const auto e = bucket.begin() + static_cast<std::ptrdiff_t>(start[v + 1]);
    // Stable order (by hi, then triangle) keeps results deterministic.
    std::sort(b, e, [](const HalfEdge& x, const HalfEdge& y) {
      return x.hi != y.hi ? x.hi < y.hi : x.triangle < y.triangle;
    });
    for (auto it = b; it != e; ++it) {
      if (it == b || it->hi != (it - 1)->hi) {
        et.lo.push_back(static_cast<index_t>(v));
        et.hi.push_back(it->hi);
        et.first.push_back(static_cast<std::size_t>(it - bucket.begin()));
      }
    }
  }
  et.first.push_back(bucket.size());
  et.half = std::move(bucket);
  return et;
}

/// Vertex → incident triangles in CSR form (a triangle with a repeated corner
/// is listed once per distinct corner).
struct VertexTriangles {
  std::vector<std::size_t> start;  // n + 1
  std::vector<index_t> tri;
};
inline VertexTriangles build_vertex_triangles(const Mesh& mesh) {
  const std::size_t n = mesh.positions.size();
  VertexTriangles vt;
  vt.start.assign(n + 1, 0);
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const index_t v = t[static_cast<std::size_t>(k)];
      if (k > 0 && v == t[0]) continue;
      if (k > 1 && v == t[1]) continue;
      ++vt.start[v + 1];
    }
  std::partial_sum(vt.start.begin(), vt.start.end(), vt.start.begin());
  vt.tri.resize(vt.start[n]);
  std::vector<std::size_t> fill(vt.start.begin(), vt.start.end() - 1);
  for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
    const auto& t = mesh.triangles[ti];
    for (int k = 0; k < 3; ++k) {
      const index_t v = t[static_cast<std::size_t>(k)];
      if (k > 0 && v == t[0]) continue;
      if (k > 1 && v == t[1]) continue;
      vt.tri[fill[v]++] = static_cast<index_t>(ti);
    }
  }
  return vt;
}

/// Union-find with path halving; a root is the smallest index of its set
/// (parent[x] <= x always).
struct UnionFind {
  std::vector<index_t> parent;
  UnionFind() = default;
  explicit UnionFind(std::size_t n) { reset(n); }
  /// n singletons (the storage is kept for reuse).
  void reset(std::size_t n) {
    parent.resize(n);
    std::iota(parent.begin(), parent.end(), index_t{0});
  }
  index_t find(index_t x) noexcept {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  void unite(index_t a, index_t b) noexcept {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) parent[b] = a; else parent[a] = b;
  }
};

/// component_info() from already computed components and edges.
std::vector<ComponentInfo> component_info(const Mesh& mesh, const Components& comp,
                                          const EdgeTable& et);

/// Self-intersecting triangle pairs (CGAL box intersection + exact
/// predicates; check_cgal.cpp). Triangles in `skip` (degenerate) are ignored;
/// with `seed`, only pairs with at least one seed triangle are tested;
/// grid_cell > 0: candidate pairs from a uniform grid of that cell instead of
/// CGAL's box sweep (small triangles; the sweep is used when a triangle spans
/// more than 8 cells). Returns the number of pairs; at most max_reported are
/// stored in `pairs` (sorted).
/// `cancel` (may be null): checked while the pairs are decided.
std::size_t self_intersections(const Mesh& mesh, const std::vector<char>& skip,
                               std::size_t max_reported,
                               std::vector<std::array<index_t, 2>>& pairs,
                               const std::vector<char>* seed = nullptr, double grid_cell = 0.0,
                               const CancelToken* cancel = nullptr);

}  // namespace geom::detail
