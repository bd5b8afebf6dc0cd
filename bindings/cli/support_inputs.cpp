// Reading the inputs of info / check: a mesh file, or a scene file whose
// objects are meshed with their own settings (or the given overrides).
#include <fmt/format.h>

#include <geom/core/error.hpp>
#include <geom/mesh/io.hpp>

#include "support_inputs.hpp"

namespace cli {

bool is_scene_path(const std::string& path) { return lower_extension(path) == "json"; }

std::vector<NamedMesh> read_meshes(const std::string& path, const InputOptions& options) {
  std::vector<NamedMesh> out;
  if (!is_scene_path(path)) {
    NamedMesh m;
    m.name = path;
    m.kind = "mesh";
    m.mesh = geom::load_mesh(path);
    out.push_back(std::move(m));
    return out;
  }
#ifdef LIBGEOM_HAS_scene
  return read_scene_meshes(path, options);
#else
  (void)options;
  throw geom::Error(geom::ErrorCode::Unsupported,
                    fmt::format("'{}' is a scene file, but this geom was built without the scene module", path));
#endif
}

}  // namespace cli
