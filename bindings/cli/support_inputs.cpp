// Reading the inputs of info / check: a mesh file, or a scene file whose
// objects are meshed with their own settings (or the given overrides).
#include <fmt/format.h>

#include <geom/core/error.hpp>
#include <geom/mesh/io.hpp>
#ifdef LIBGEOM_HAS_scene
#include <geom/scene/scene.hpp>
#endif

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
  const geom::Scene scene = geom::Scene::load(path);
  geom::SceneMeshOptions mo;
  mo.cell = options.cell;
  mo.resolution = options.resolution;
  mo.threads = options.threads;
  mo.cancel = options.cancel;
  for (const auto& o : scene.objects()) {
    if (!options.object.empty() && o.name != options.object) continue;
    NamedMesh m;
    m.name = o.name;
    m.kind = std::string(geom::to_string(o.kind));
    if (options.bar) mo.progress = options.bar->callback(o.name);
    m.mesh = geom::mesh_object(o, mo);
    out.push_back(std::move(m));
  }
  if (out.empty()) (void)scene.object(options.object);  // throws naming the known objects
  return out;
#else
  throw geom::Error(geom::ErrorCode::Unsupported,
                    fmt::format("'{}' is a scene file, but this geom was built without the scene module", path));
#endif
}

}  // namespace cli
