#pragma once
/// @file
/// geom::PolygonMesh: a mesh with polygon faces (subdivision control cages,
/// OBJ/OFF/PLY polygon files before triangulation).

#include <cstddef>
#include <vector>

#include <geom/core/types.hpp>

namespace geom {

/// Polygon mesh in flat buffers: face f has face_sizes[f] corners, stored
/// consecutively in face_indices (offsets are the prefix sums of face_sizes).
struct PolygonMesh {
  std::vector<vec3> positions;         ///< n vertices
  std::vector<index_t> face_sizes;     ///< f entries, each >= 3
  std::vector<index_t> face_indices;   ///< sum(face_sizes) indices into positions
  std::vector<vec3> normals;           ///< empty or n per-vertex normals
  std::vector<vec2> uvs;               ///< empty or n per-vertex uvs

  [[nodiscard]] std::size_t num_vertices() const noexcept { return positions.size(); }
  [[nodiscard]] std::size_t num_faces() const noexcept { return face_sizes.size(); }
  /// offsets()[f] is the start of face f in face_indices; f + 1 entries.
  [[nodiscard]] std::vector<std::size_t> offsets() const;

  /// @throws Error(InvalidArgument) if a face has fewer than 3 corners, the
  /// sizes do not add up to face_indices.size(), an index is out of range, a
  /// coordinate is not finite, or normals/uvs have the wrong length.
  void validate() const;
};

}  // namespace geom
