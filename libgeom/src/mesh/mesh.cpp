#include <geom/mesh/mesh.hpp>

#include <cmath>
#include <string>

#include <geom/core/error.hpp>

namespace geom {

void Mesh::validate() const {
  const auto n = positions.size();
  for (std::size_t i = 0; i < n; ++i) {
    const vec3& p = positions[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw Error(ErrorCode::InvalidArgument,
                  "Mesh: positions must be finite (positions[" + std::to_string(i) +
                      "] is not)");
  }
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (triangles[t][static_cast<std::size_t>(k)] >= n)
        throw Error(ErrorCode::InvalidArgument,
                    "Mesh: triangle index out of range (triangles[" + std::to_string(t) +
                        "][" + std::to_string(k) + "]=" +
                        std::to_string(triangles[t][static_cast<std::size_t>(k)]) +
                        " >= " + std::to_string(n) + " vertices)");
  if (!normals.empty() && normals.size() != n)
    throw Error(ErrorCode::InvalidArgument,
                "Mesh: normals must have one entry per vertex (" +
                    std::to_string(normals.size()) + " normals, " + std::to_string(n) +
                    " vertices)");
  if (!uvs.empty() && uvs.size() != n)
    throw Error(ErrorCode::InvalidArgument,
                "Mesh: uvs must have one entry per vertex (" + std::to_string(uvs.size()) +
                    " uvs, " + std::to_string(n) + " vertices)");
  // (The writers would put them in files that no reader takes back.)
  for (std::size_t i = 0; i < normals.size(); ++i)
    if (!std::isfinite(normals[i].x) || !std::isfinite(normals[i].y) || !std::isfinite(normals[i].z))
      throw Error(ErrorCode::InvalidArgument,
                  "Mesh: normals must be finite (normals[" + std::to_string(i) + "] is not)");
  for (std::size_t i = 0; i < uvs.size(); ++i)
    if (!std::isfinite(uvs[i].x) || !std::isfinite(uvs[i].y))
      throw Error(ErrorCode::InvalidArgument, "Mesh: uvs must be finite (uvs[" + std::to_string(i) + "] is not)");
}

}  // namespace geom
