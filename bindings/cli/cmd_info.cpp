// geom info: counts, bounds, area, volume, components, genus and closed /
// manifold state of a mesh file, or of every object of a scene file (meshed
// with its own settings unless --cell / --resolution are given).
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <geom/mesh/check.hpp>

#include "cli.hpp"
#include "support.hpp"
#include "support_inputs.hpp"

namespace {

struct InfoArgs : cli::InputArgs {};

int run(const InfoArgs& a, const cli::Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  cli::InterruptScope interrupt;
  cli::ProgressBar bar(ctx);
  const cli::InputOptions in = a.options(interrupt.token(), &bar);
  const std::vector<cli::NamedMesh> meshes = cli::read_meshes(a.input, in);
  geom::CheckOptions co;
  co.self_intersections = false;
  nlohmann::json j;
  j["file"] = a.input;
  j["type"] = cli::is_scene_path(a.input) ? "scene" : "mesh";
  j["objects"] = nlohmann::json::array();
  std::string text;
  for (const auto& m : meshes) {
    const geom::MeshReport r = geom::check_mesh(m.mesh, co);
    nlohmann::json o = cli::mesh_json(m.mesh, r);
    o["name"] = m.name;
    o["kind"] = m.kind;
    j["objects"].push_back(o);
    geom::Box3 b;
    for (const auto& p : m.mesh.positions) b.expand(p);
    const geom::vec3 s = b.size();
    text += fmt::format("{}{}: {} vertices, {} triangles, {} edges\n", m.name,
                        m.kind == "mesh" ? "" : fmt::format(" ({})", m.kind), r.num_vertices, r.num_triangles,
                        r.num_edges);
    if (!b.is_empty())
      text += fmt::format("  bounds  [{:.6g}, {:.6g}, {:.6g}] .. [{:.6g}, {:.6g}, {:.6g}]  size {:.6g} x {:.6g} x {:.6g}\n",
                          b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z, s.x, s.y, s.z);
    text += fmt::format("  area {:.6g}, volume {:.6g}\n", r.area, r.volume);
    text += fmt::format("  {} component{}, genus {}, {}{}{}\n", r.components, r.components == 1 ? "" : "s", r.genus,
                        cli::shape_words(r), r.oriented ? ", oriented" : "", r.outward ? ", outward" : "");
  }
  bar.clear();
  j["seconds"] = cli::seconds_since(start);
  if (ctx.json)
    std::cout << j.dump(2) << "\n";
  else
    std::cout << text;
  return cli::kOk;
}

}  // namespace

void register_info(CLI::App& app, cli::Context& ctx) {
  auto args = std::make_shared<InfoArgs>();
  auto* sub = app.add_subcommand(
      "info",
      "Counts, bounds, area, volume, components, genus, closed/manifold of a mesh file (STL, OBJ, PLY, OFF, 3MF, glTF) "
      "or of the objects of a scene file (.json, meshed with their own settings)");
  cli::add_common_flags(sub, ctx);
  cli::add_input_options(sub, *args);
  sub->callback([args, &ctx] { ctx.action = [args, &ctx] { return run(*args, ctx); }; });
}
