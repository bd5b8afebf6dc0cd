#pragma once
/// @file
/// Queries and simple edits of a geom::Mesh: bounds, area, volume, mass
/// properties, connected components, Euler characteristic and genus, vertex
/// welding, angle-weighted normals, orientation flip.

#include <cstddef>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/types.hpp>
#include <geom/mesh/mesh.hpp>

namespace geom {

/// Bounding box of the positions (empty box for a mesh without vertices). O(n).
[[nodiscard]] Box3 bounds(const Mesh& mesh) noexcept;

/// Sum of the triangle areas. O(m).
[[nodiscard]] double surface_area(const Mesh& mesh) noexcept;

/// Signed volume enclosed by the triangles (divergence theorem, sum of the
/// signed tetrahedra to the origin): positive for a closed outward-oriented
/// mesh; meaningful only for closed meshes. O(m).
[[nodiscard]] double signed_volume(const Mesh& mesh) noexcept;

/// Volume, centroid and inertia of the solid bounded by a closed mesh, with
/// unit density, exact for the triangle mesh (divergence theorem on the
/// signed tetrahedra to the origin).
struct MassProperties {
  double volume = 0.0;    ///< signed volume (negative for an inward mesh)
  vec3 centroid{0.0};     ///< centre of mass (0 when volume == 0)
  /// Inertia tensor about the centroid: I = ∫ (|r|² E - r rᵀ) dV with r
  /// relative to the centroid (so for a unit cube diag(1/6)).
  mat3 inertia{0.0};
  /// Inertia tensor about the origin.
  mat3 inertia_origin{0.0};
};
/// Mass properties of a closed mesh. O(m).
[[nodiscard]] MassProperties mass_properties(const Mesh& mesh) noexcept;

/// Centroid of the enclosed solid (mass_properties(mesh).centroid).
[[nodiscard]] vec3 centroid(const Mesh& mesh) noexcept;

/// Connected components over shared vertices (triangles that share a vertex
/// index are connected; unreferenced vertices belong to no component).
struct Components {
  std::size_t count = 0;
  /// m entries: component of each triangle, numbered 0..count-1 in order of
  /// their first triangle.
  std::vector<index_t> triangle_component;
  /// n entries: component of each vertex, kNone for unreferenced vertices.
  std::vector<index_t> vertex_component;
  static constexpr index_t kNone = ~index_t{0};
};
/// O(n + m) (union-find). @throws Error(InvalidArgument) on an index out of range.
[[nodiscard]] Components connected_components(const Mesh& mesh);

/// Topological summary of one connected component.
struct ComponentInfo {
  std::size_t triangles = 0;
  std::size_t vertices = 0;        ///< referenced vertices
  std::size_t edges = 0;           ///< distinct undirected edges
  std::size_t boundary_edges = 0;  ///< edges used by exactly one triangle
  std::size_t boundary_loops = 0;  ///< closed boundary curves (b)
  int euler_characteristic = 0;    ///< V - E + F
  /// Genus g from χ = 2 - 2g - b (for a closed component χ = 2 - 2g);
  /// meaningful for orientable manifold components.
  int genus = 0;
  bool closed = false;  ///< no boundary edges
};
/// Per-component topology, in the order of connected_components(). O(n + m).
[[nodiscard]] std::vector<ComponentInfo> component_info(const Mesh& mesh);

/// V - E + F over referenced vertices and distinct edges. O(n + m).
[[nodiscard]] int euler_characteristic(const Mesh& mesh);

/// Sum of the genera of the components (0 for a sphere, 1 for a torus;
/// two disjoint tori give 2). O(n + m).
[[nodiscard]] int genus(const Mesh& mesh);

/// Merge vertices closer than `tolerance` (exactly equal positions for
/// tolerance 0), drop triangles that collapse (two equal corners) and
/// unreferenced vertices. Normals and uvs of the kept (first) vertex survive.
/// Expected O(n) (grid hashing with cells of size tolerance).
/// @throws Error(InvalidArgument) if tolerance is negative or not finite.
[[nodiscard]] Mesh weld_vertices(const Mesh& mesh, double tolerance = 0.0);

/// Per-vertex unit normals, the sum of the incident triangles' normals
/// weighted by their corner angles (Thürmer-Wüthrich). A vertex without a
/// non-degenerate triangle gets (0, 0, 0). O(n + m).
[[nodiscard]] std::vector<vec3> vertex_normals(const Mesh& mesh);

/// Copy of mesh with normals = vertex_normals(mesh).
[[nodiscard]] Mesh with_normals(Mesh mesh);

/// Reverse the orientation of every triangle and negate the normals. O(m).
[[nodiscard]] Mesh flipped(Mesh mesh);

/// Remove vertices that no triangle references (renumbering the triangles).
[[nodiscard]] Mesh remove_unreferenced_vertices(Mesh mesh);

/// Apply an affine transform to positions (and the inverse transpose to the
/// normals, renormalised); a transform with negative determinant also flips
/// the triangles so that an outward mesh stays outward.
[[nodiscard]] Mesh transformed(Mesh mesh, const mat4& transform);

/// Concatenate meshes (indices of later meshes shifted). Normals/uvs are
/// kept only if every input has them.
[[nodiscard]] Mesh concatenate(const std::vector<Mesh>& meshes);

}  // namespace geom
