// The one place that reads the dependencies' version macros, so that the
// version query works whatever modules are built.
#include <string>

#include <CGAL/version_macros.h>
#include <OpenMesh/Core/System/config.h>
#include <opensubdiv/version.h>
#include <oneapi/tbb/version.h>

#include "version_impl.hpp"

namespace geom::detail {

std::string dependency_versions() {
  std::string s;
  s += "OpenMesh " + std::to_string(OM_GET_VER) + "." + std::to_string(OM_GET_MAJ) +
       "." + std::to_string(OM_GET_MIN) + "\n";
  s += "OpenSubdiv " + std::to_string(OPENSUBDIV_VERSION_MAJOR) + "." +
       std::to_string(OPENSUBDIV_VERSION_MINOR) + "." +
       std::to_string(OPENSUBDIV_VERSION_PATCH) + "\n";
  s += std::string("CGAL ") + CGAL_VERSION_STR + "\n";
  s += std::string("TBB ") + TBB_VERSION_STRING + "\n";
  return s;
}

}  // namespace geom::detail
