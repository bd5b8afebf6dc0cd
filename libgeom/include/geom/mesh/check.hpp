#pragma once
/// @file
/// check_mesh: topology and geometry checks that report the offending
/// elements instead of failing.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include <geom/core/progress.hpp>
#include <geom/mesh/mesh.hpp>

namespace geom {

/// What check_mesh computes.
struct CheckOptions {
  /// Run the (expensive, O(m log m) with CGAL box intersection and exact
  /// predicates) self-intersection test. Every other check is linear in the
  /// mesh size and hash-free (bucketed edge lists).
  bool self_intersections = true;
  /// A triangle is degenerate when its area is <= area_tolerance (0 by
  /// default: exactly zero area, i.e. collinear or repeated corners).
  double area_tolerance = 0.0;
  /// Stop collecting offending elements of one kind after this many (the
  /// booleans and counts stay exact).
  std::size_t max_reported = 1000;
  /// cancel() from another thread stops the self-intersection test (the long
  /// part) within a fraction of a second: Error(Cancelled).
  CancelToken cancel{};
};

/// The result of check_mesh. A mesh with defects is a result, not an error.
struct MeshReport {
  using Edge = std::array<index_t, 2>;      ///< vertex indices, first < second
  using TrianglePair = std::array<index_t, 2>;  ///< triangle indices, first < second

  std::size_t num_vertices = 0;
  std::size_t num_triangles = 0;
  std::size_t num_edges = 0;  ///< distinct undirected edges

  bool closed = false;           ///< no boundary edge (an empty mesh is not closed)
  bool edge_manifold = false;    ///< every edge has at most two triangles
  bool vertex_manifold = false;  ///< every vertex's triangle fan is one disk/half-disk
  /// Every interior manifold edge is used once in each direction.
  bool oriented = false;
  /// Closed, oriented and with positive signed volume per component.
  bool outward = false;
  bool has_degenerate = false;   ///< some triangle with (near) zero area
  bool has_duplicates = false;   ///< some triangle repeats the vertices of another
  bool self_intersections_checked = false;
  bool self_intersecting = false;  ///< only meaningful if self_intersections_checked

  std::vector<Edge> boundary_edges;      ///< edges with exactly one triangle
  std::vector<Edge> non_manifold_edges;  ///< edges with three or more triangles
  std::vector<index_t> non_manifold_vertices;
  /// Edges whose two triangles traverse them in the same direction.
  std::vector<Edge> misoriented_edges;
  std::vector<index_t> degenerate_triangles;
  /// The later triangle of each pair with the same vertex set.
  std::vector<index_t> duplicate_triangles;
  /// Components (numbered as connected_components()) oriented against their
  /// nesting: outer shells must have positive volume, cavities (components
  /// inside an odd number of others, by ray parity) negative volume.
  std::vector<index_t> inward_components;
  std::vector<TrianglePair> intersecting_pairs;
  std::size_t num_boundary_edges = 0;       ///< exact counts even when lists are capped
  std::size_t num_non_manifold_edges = 0;
  std::size_t num_misoriented_edges = 0;
  std::size_t num_intersecting_pairs = 0;

  double area = 0.0;
  double volume = 0.0;  ///< signed volume
  std::size_t components = 0;
  int euler_characteristic = 0;
  int genus = 0;  ///< sum over components of (2 - χ_c - b_c) / 2

  /// Closed, manifold, oriented, outward, no degenerate or duplicate triangle
  /// and (if checked) no self-intersection: what a tessellator must produce.
  [[nodiscard]] bool is_valid_solid() const noexcept {
    return closed && edge_manifold && vertex_manifold && oriented && outward &&
           !has_degenerate && !has_duplicates &&
           !(self_intersections_checked && self_intersecting);
  }
  /// One-line summary, e.g. "closed, manifold, oriented, outward, 12
  /// triangles, volume 1, genus 0, 1 component".
  [[nodiscard]] std::string summary() const;
};

/// Check a mesh. Cost O(n + m) plus, with options.self_intersections,
/// O(m log m + k) for k candidate pairs of overlapping boxes.
/// @throws Error(InvalidArgument) if the mesh fails Mesh::validate().
[[nodiscard]] MeshReport check_mesh(const Mesh& mesh, const CheckOptions& options = {});

/// The pairs of triangles that intersect other than along their shared
/// edges and corners (exact predicates, as check_mesh's self-intersection
/// test), sorted; degenerate triangles (zero area, repeated corners) are left
/// out. With `seed` (one flag per triangle), only pairs involving a seed
/// triangle are tested: the check of a local change to a mesh known to be
/// free of self-intersections. `grid_cell` > 0: candidate pairs from a uniform
/// grid of that cell (for meshes of small triangles of about that size, such
/// as a marching-cubes mesh; faster than the box sweep on flat axis-aligned
/// regions); the result is the same.
/// @throws Error(InvalidArgument) if the mesh fails Mesh::validate(), seed
/// has the wrong size, or grid_cell is negative or not finite.
[[nodiscard]] std::vector<std::array<index_t, 2>> intersecting_triangles(
    const Mesh& mesh, const std::vector<char>* seed = nullptr, double grid_cell = 0.0);

}  // namespace geom
