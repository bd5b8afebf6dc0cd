#pragma once
#include <string>

#ifndef LIBGEOM_VERSION_STRING
#error "LIBGEOM_VERSION_STRING is set by CMake"
#endif

namespace geom::detail {
/// Lines "name version\n" for the dependencies other than GLM; defined in
/// src/core/dependency_versions.cpp, which alone includes their version headers.
std::string dependency_versions();
}  // namespace geom::detail
