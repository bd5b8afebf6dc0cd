#include <geom/core/version.hpp>

#include <string>

#include <glm/glm.hpp>

#include "version_impl.hpp"

namespace geom {

const char* version() noexcept { return LIBGEOM_VERSION_STRING; }

std::string build_info() {
  std::string s = std::string("libgeom ") + LIBGEOM_VERSION_STRING + "\n";
  s += "GLM " + std::to_string(GLM_VERSION_MAJOR) + "." +
       std::to_string(GLM_VERSION_MINOR) + "." + std::to_string(GLM_VERSION_PATCH) +
       "." + std::to_string(GLM_VERSION_REVISION) + "\n";
  s += detail::dependency_versions();
  return s;
}

}  // namespace geom
