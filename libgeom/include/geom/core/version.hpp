#pragma once
/// @file
/// Library version and the versions of the libraries it was built with.

#include <string>

namespace geom {

/// libgeom's version, "major.minor.patch".
[[nodiscard]] const char* version() noexcept;

/// Versions of the dependencies compiled in: one line per library,
/// "name version" (libgeom, GLM, OpenMesh, OpenSubdiv, CGAL, TBB, ...).
[[nodiscard]] std::string build_info();

}  // namespace geom
