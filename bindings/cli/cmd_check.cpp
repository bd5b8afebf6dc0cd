// geom check: the full mesh check (topology, orientation, degenerate and
// duplicate triangles, self-intersections) of a mesh file or of the meshed
// objects of a scene file, listing the offending elements; exit status 3
// when defects are found.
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

struct CheckArgs : cli::InputArgs {
  bool no_self_intersections = false;
  std::size_t max_listed = 10;
};

template <class T>
nlohmann::json first(const std::vector<T>& v, std::size_t n) {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < v.size() && i < n; ++i) out.push_back(v[i]);
  return out;
}

std::string edge_text(const geom::MeshReport::Edge& e) { return fmt::format("[{}, {}]", e[0], e[1]); }
std::string index_text(geom::index_t i) { return fmt::format("{}", i); }

template <class T, class F>
std::string listing(const char* what, std::size_t total, const std::vector<T>& v, std::size_t n, F format) {
  if (total == 0) return "";
  std::string s = fmt::format("  {} ({}):", what, total);
  for (std::size_t i = 0; i < v.size() && i < n; ++i) s += " " + format(v[i]);
  if (total > std::min(n, v.size())) s += " ...";
  return s + "\n";
}

int run(const CheckArgs& a, const cli::Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  cli::InterruptScope interrupt;
  cli::ProgressBar bar(ctx);
  const cli::InputOptions in = a.options(interrupt.token(), &bar);
  const std::vector<cli::NamedMesh> meshes = cli::read_meshes(a.input, in);
  geom::CheckOptions co;
  co.self_intersections = !a.no_self_intersections;
  co.cancel = interrupt.token();
  nlohmann::json j;
  j["file"] = a.input;
  j["objects"] = nlohmann::json::array();
  std::string text;
  bool defects = false;
  for (const auto& m : meshes) {
    if (bar.enabled()) bar.draw(m.name + ": check", 1.0);
    const geom::MeshReport r = geom::check_mesh(m.mesh, co);
    const bool ok = r.is_valid_solid() && m.collapsed_facets.empty();
    defects = defects || !ok;
    nlohmann::json o = cli::mesh_json(m.mesh, r);
    o["name"] = m.name;
    o["valid"] = ok;
    const std::size_t n = a.max_listed;
    o["offending"] = {{"boundary_edges", first(r.boundary_edges, n)},
                      {"non_manifold_edges", first(r.non_manifold_edges, n)},
                      {"non_manifold_vertices", first(r.non_manifold_vertices, n)},
                      {"misoriented_edges", first(r.misoriented_edges, n)},
                      {"degenerate_triangles", first(r.degenerate_triangles, n)},
                      {"duplicate_triangles", first(r.duplicate_triangles, n)},
                      {"inward_components", first(r.inward_components, n)},
                      {"intersecting_pairs", first(r.intersecting_pairs, n)},
                      {"collapsed_facets", first(m.collapsed_facets, n)}};
    o["collapsed_facets"] = m.collapsed_facets.size();
    j["objects"].push_back(o);
    text += fmt::format("{}: {}: {}\n", m.name, ok ? "ok" : "DEFECTS", r.summary());
    text += listing("collapsed facets of the file (two equal corners; dropped when welding)",
                    m.collapsed_facets.size(), m.collapsed_facets, n,
                    [](std::size_t f) { return fmt::format("{}", f); });
    text += listing("boundary edges", r.num_boundary_edges, r.boundary_edges, n, edge_text);
    text += listing("non-manifold edges", r.num_non_manifold_edges, r.non_manifold_edges, n, edge_text);
    text += listing("non-manifold vertices", r.non_manifold_vertices.size(), r.non_manifold_vertices, n, index_text);
    text += listing("misoriented edges", r.num_misoriented_edges, r.misoriented_edges, n, edge_text);
    text += listing("degenerate triangles", r.degenerate_triangles.size(), r.degenerate_triangles, n, index_text);
    text += listing("duplicate triangles", r.duplicate_triangles.size(), r.duplicate_triangles, n, index_text);
    text += listing("inward components", r.inward_components.size(), r.inward_components, n, index_text);
    text += listing("self-intersecting triangle pairs", r.num_intersecting_pairs, r.intersecting_pairs, n, edge_text);
  }
  bar.clear();
  j["defects"] = defects;
  j["seconds"] = cli::seconds_since(start);
  if (ctx.json)
    std::cout << j.dump(2) << "\n";
  else if (!ctx.quiet || defects)
    std::cout << text;
  return defects ? cli::kDefects : cli::kOk;
}

}  // namespace

void register_check(CLI::App& app, cli::Context& ctx) {
  auto args = std::make_shared<CheckArgs>();
  auto* sub = app.add_subcommand(
      "check",
      "Full check of a mesh file or of the meshed objects of a scene: closed, manifold, oriented, outward, degenerate "
      "and duplicate triangles, self-intersections; lists the offending elements; exit status 3 on defects");
  cli::add_common_flags(sub, ctx);
  cli::add_input_options(sub, *args);
  sub->add_flag("--no-self-intersections", args->no_self_intersections, "Skip the (slower) self-intersection test");
  sub->add_option("--max-listed", args->max_listed, "Offending elements listed per kind")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  sub->callback([args, &ctx] { ctx.action = [args, &ctx] { return run(*args, ctx); }; });
}
