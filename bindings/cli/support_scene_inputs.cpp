// geom info / check on scene files: every object meshed with its own
// settings or the given overrides (built with the scene module).
#include <geom/scene/scene.hpp>

#include "support_inputs.hpp"

namespace cli {

std::vector<NamedMesh> read_scene_meshes(const std::string& path, const InputOptions& options) {
  const geom::Scene scene = geom::Scene::load(path);
  geom::SceneMeshOptions mo;
  mo.cell = options.cell;
  mo.resolution = options.resolution;
  mo.threads = options.threads;
  mo.cancel = options.cancel;
  std::vector<NamedMesh> out;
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
}

}  // namespace cli
