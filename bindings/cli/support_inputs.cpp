// Reading the inputs of info / check: a mesh file, or a scene file whose
// objects are meshed with their own settings (or the given overrides).
#include <fmt/format.h>

#include <geom/core/error.hpp>
#include <geom/mesh/io.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include "support_inputs.hpp"

namespace cli {

bool is_scene_path(const std::string& path) { return lower_extension(path) == "json"; }

InputOptions InputArgs::options(const geom::CancelToken& cancel, ProgressBar* bar) const {
  InputOptions in;
  in.object = object;
  in.cell = cell;
  in.resolution = resolution;
  in.threads = threads;
  in.cancel = cancel;
  in.bar = bar;
  return in;
}

void add_input_options(CLI::App* sub, InputArgs& a) {
  sub->add_option("file", a.input, "Mesh or scene file")->required();
  sub->add_option("--object", a.object, "Scene files: only this object");
  auto* cell = sub->add_option("--cell", a.cell, "Scene files: lattice cell for solids")->check(cli::kPositive);
  auto* res = sub->add_option("--resolution", a.resolution, "Scene files: cells along the longest axis for solids")
                  ->check(CLI::Range(1, 100000));
  cell->excludes(res);
  sub->add_option("--threads", a.threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
  // The scene options on a mesh file are a usage error (status 2), not
  // silently ignored.
  sub->parse_complete_callback([sub, &a] {
    if (is_scene_path(a.input)) return;
    for (const char* name : {"--object", "--cell", "--resolution"})
      if (sub->count(name) > 0)
        throw CLI::ValidationError(name, "applies to scene files (.json) only; " + a.input + " is a mesh file");
  });
}

std::vector<NamedMesh> read_meshes(const std::string& path, const InputOptions& options) {
  std::vector<NamedMesh> out;
  if (!is_scene_path(path)) {
    NamedMesh m;
    m.name = path;
    m.kind = "mesh";
    if (lower_extension(path) == "stl") {
      // Welded here rather than by the reader, to see the facets it drops.
      geom::Mesh raw = geom::load_mesh(path, {.weld_stl = false});
      const auto& P = raw.positions;
      for (std::size_t f = 0; f < raw.triangles.size(); ++f) {
        const auto& t = raw.triangles[f];
        if (P[t[0]] == P[t[1]] || P[t[1]] == P[t[2]] || P[t[2]] == P[t[0]]) m.collapsed_facets.push_back(f);
      }
      m.mesh = geom::weld_vertices(raw);
    } else {
      m.mesh = geom::load_mesh(path);
    }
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
