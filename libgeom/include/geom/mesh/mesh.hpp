#pragma once
/// @file
/// geom::Mesh: the indexed triangle mesh every tessellator produces and every
/// front end writes.

#include <array>
#include <cstddef>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/types.hpp>

namespace geom {

/// Indexed triangle mesh: flat buffers, cheap to move, zero-copy to numpy.
///
/// - `positions` n×3 doubles (vertex i is positions[i]);
/// - `triangles` m×3 indices into positions, counter-clockwise seen from
///   outside for a closed, outward-oriented mesh;
/// - `normals` empty or n×3 unit per-vertex normals;
/// - `uvs` empty or n×2 per-vertex texture coordinates.
///
/// A plain aggregate: the buffers are public so producers can fill them in
/// place; `validate()` checks the invariants.
struct Mesh {
  using Triangle = std::array<index_t, 3>;

  std::vector<vec3> positions;
  std::vector<Triangle> triangles;
  std::vector<vec3> normals;
  std::vector<vec2> uvs;

  [[nodiscard]] std::size_t num_vertices() const noexcept { return positions.size(); }
  [[nodiscard]] std::size_t num_triangles() const noexcept { return triangles.size(); }
  [[nodiscard]] bool empty() const noexcept { return triangles.empty(); }
  [[nodiscard]] bool has_normals() const noexcept { return !normals.empty(); }
  [[nodiscard]] bool has_uvs() const noexcept { return !uvs.empty(); }

  /// @throws Error(InvalidArgument) if an index is out of range, a coordinate
  /// is not finite, or normals/uvs do not have one entry per vertex.
  void validate() const;
};

}  // namespace geom
