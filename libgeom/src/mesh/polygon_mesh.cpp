#include <geom/mesh/polygon_mesh.hpp>

#include <cmath>
#include <string>

#include <geom/core/error.hpp>

namespace geom {

std::vector<std::size_t> PolygonMesh::offsets() const {
  std::vector<std::size_t> o(face_sizes.size() + 1, 0);
  for (std::size_t f = 0; f < face_sizes.size(); ++f) o[f + 1] = o[f] + face_sizes[f];
  return o;
}

void PolygonMesh::validate() const {
  const std::size_t n = positions.size();
  for (std::size_t i = 0; i < n; ++i) {
    const vec3& p = positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error(ErrorCode::InvalidArgument,
                  "PolygonMesh: positions must be finite (positions[" + std::to_string(i) + "] is not)");
  }
  std::size_t total = 0;
  for (std::size_t f = 0; f < face_sizes.size(); ++f) {
    if (face_sizes[f] < 3)
      throw Error(ErrorCode::InvalidArgument, "PolygonMesh: faces need at least 3 corners (face_sizes[" +
                                                  std::to_string(f) + "]=" +
                                                  std::to_string(face_sizes[f]) + ")");
    total += face_sizes[f];
  }
  if (total != face_indices.size())
    throw Error(ErrorCode::InvalidArgument,
                "PolygonMesh: face_sizes must add up to face_indices.size() (sum=" +
                    std::to_string(total) + ", face_indices.size()=" +
                    std::to_string(face_indices.size()) + ")");
  for (std::size_t i = 0; i < face_indices.size(); ++i)
    if (face_indices[i] >= n)
      throw Error(ErrorCode::InvalidArgument, "PolygonMesh: index out of range (face_indices[" +
                                                  std::to_string(i) + "]=" +
                                                  std::to_string(face_indices[i]) + " >= " +
                                                  std::to_string(n) + " vertices)");
  if (!normals.empty() && normals.size() != n)
    throw Error(ErrorCode::InvalidArgument, "PolygonMesh: normals must have one entry per vertex (" +
                                                std::to_string(normals.size()) + " normals, " +
                                                std::to_string(n) + " vertices)");
  if (!uvs.empty() && uvs.size() != n)
    throw Error(ErrorCode::InvalidArgument, "PolygonMesh: uvs must have one entry per vertex (" +
                                                std::to_string(uvs.size()) + " uvs, " +
                                                std::to_string(n) + " vertices)");
}

}  // namespace geom
