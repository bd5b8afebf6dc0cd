#pragma once
/// @file
/// Vocabulary types of every public header: GLM vectors and matrices in
/// double precision.

#include <cstdint>

#include <glm/glm.hpp>

namespace geom {

using vec2 = glm::dvec2;
using vec3 = glm::dvec3;
using vec4 = glm::dvec4;
using mat3 = glm::dmat3;
using mat4 = glm::dmat4;
using ivec3 = glm::ivec3;

/// Index type of mesh elements (vertices, triangles).
using index_t = std::uint32_t;

}  // namespace geom
