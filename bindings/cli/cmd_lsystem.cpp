// geom lsystem: derive an L-system, interpret it with the 3-D turtle and
// write the plant as swept tubes or as the tessellated blobby solid; --word
// prints the derived word.
#include "cli.hpp"

#include <chrono>
#include <fstream>
#include <iostream>
#include <algorithm>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <geom/core/error.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/io.hpp>
#include <geom/procedural/lsystem.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "support.hpp"

namespace {

struct LSystemArgs {
  std::string axiom, output, rules_file, ignore, preview;
  std::vector<std::string> rules, defines;
  int steps = 3;
  double angle = 90.0, step = 1.0, width = 0.1, width_factor = 0.7, elasticity = 0.0;
  std::vector<double> tropism;
  std::uint64_t seed = 0;
  std::size_t max_length = 10'000'000;
  bool solid = false, word = false, no_taper = false;
  double cell = 0.0, min_radius = -1.0, leaves = 0.0;
  int sides = 8;
  double max_joint_angle = 75.0;
  int threads = 0;
};

std::vector<geom::LRule> read_rules(const LSystemArgs& a) {
  std::vector<geom::LRule> rules(a.rules.begin(), a.rules.end());
  if (!a.rules_file.empty()) {
    std::ifstream in(a.rules_file);
    if (!in) throw geom::Error(geom::ErrorCode::Io, "geom lsystem: cannot read the rules file " + a.rules_file);
    std::string line;
    while (std::getline(in, line)) {
      const auto b = line.find_first_not_of(" \t\r");
      if (b == std::string::npos || line[b] == '#') continue;
      rules.emplace_back(line);
    }
  }
  return rules;
}

int run(const LSystemArgs& a, const cli::Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  if (a.output.empty() && !a.word) {
    std::cerr << "geom lsystem: nothing to do: give -o OUT.{stl,obj,ply,3mf,glb} and/or --word\n";
    return cli::kUsage;
  }
  if (!a.output.empty()) (void)geom::mesh_format_from_path(a.output);  // unknown extension: fail before any work
  {
    std::vector<cli::NamedPath> outputs;
    if (!a.output.empty()) outputs.push_back({"the output", a.output});
    if (!a.preview.empty()) outputs.push_back({"the --preview picture", a.preview});
    cli::check_output_paths(outputs, {{"the rules file", a.rules_file}});
  }

  geom::LSystemOptions options;
  options.seed = a.seed;
  options.ignore = a.ignore;
  options.max_length = a.max_length;
  for (const auto& d : a.defines) {
    const auto eq = d.find('=');
    double v = 0.0;
    std::size_t used = 0;
    bool ok = eq != std::string::npos && eq > 0;
    if (ok) {
      try {
        v = std::stod(d.substr(eq + 1), &used);
      } catch (const std::exception&) {
        ok = false;
      }
      ok = ok && used == d.size() - eq - 1;
    }
    if (!ok)
      throw geom::Error(geom::ErrorCode::InvalidArgument,
                        "geom lsystem: --define expects NAME=NUMBER, got \"" + d + "\"");
    options.constants[d.substr(0, eq)] = v;
  }
  const geom::LSystem system = geom::LSystem(a.axiom, read_rules(a), options).derive(a.steps);
  const geom::LWord& word = system.word();
  if (a.word && !ctx.json) std::cout << word.str() << "\n";

  nlohmann::json j;
  j["axiom"] = a.axiom;
  j["rules"] = a.rules;
  j["steps"] = a.steps;
  j["seed"] = a.seed;
  j["length"] = word.size();
  if (a.word) j["word"] = word.str();
  if (a.output.empty()) {
    if (ctx.json) {
      j["seconds"] = cli::seconds_since(start);
      std::cout << j.dump(2) << "\n";
    }
    return cli::kOk;
  }

  geom::TurtleSettings t;
  t.angle = a.angle;
  t.step = a.step;
  t.width = a.width;
  t.width_factor = a.width_factor;
  t.taper = !a.no_taper;
  if (!a.tropism.empty()) t.tropism = geom::vec3(a.tropism[0], a.tropism[1], a.tropism[2]);
  t.elasticity = a.elasticity;
  geom::TurtleResult turtle = geom::interpret_all(word, t);
  const std::vector<geom::TurtleSegment>& segments = turtle.segments;
  int max_depth = 0;
  for (const auto& s : segments) max_depth = std::max(max_depth, s.depth);

  geom::Mesh mesh;
  geom::TessellateStats stats;
  double min_radius = 0.0;
  if (a.solid) {
    geom::Box3 box;
    for (const auto& s : segments) box.expand(s.a).expand(s.b);
    // Default lattice: 200 cells along the diagonal of the plant; twigs
    // thinner than one cell are thickened so that they stay connected.
    const double extent = box.is_empty() ? 0.0 : glm::length(box.size());
    const double cell = a.cell > 0.0 ? a.cell : std::max(extent, a.width) / 200.0;
    min_radius = a.min_radius >= 0.0 ? a.min_radius : cell;
    const geom::Solid solid = geom::branch_solid(segments, {.min_radius = min_radius});
    cli::InterruptScope interrupt;
    cli::ProgressBar bar(ctx);
    geom::TessellateSettings ts;
    ts.cell = cell;
    ts.threads = a.threads;
    ts.progress = bar.callback("lsystem");
    ts.cancel = interrupt.token();
    mesh = geom::tessellate(solid, ts, &stats);  // Ctrl-C: Error(Cancelled), status 130 from main()
    bar.clear();
  } else {
    mesh = geom::tubes(segments, {.sides = a.sides, .max_joint_angle = a.max_joint_angle});
  }
  std::size_t leaf_count = 0;
  if (a.leaves > 0.0) {
    // The leaves are further closed components of the same mesh.
    const geom::Mesh l = geom::leaves(turtle.polygons, a.leaves);
    leaf_count = turtle.polygons.size();
    const auto base = static_cast<geom::index_t>(mesh.positions.size());
    mesh.positions.insert(mesh.positions.end(), l.positions.begin(), l.positions.end());
    for (const auto& tri : l.triangles) mesh.triangles.push_back({tri[0] + base, tri[1] + base, tri[2] + base});
    mesh.normals.clear();
  }
  // A word that draws nothing (no F, or an empty axiom) writes nothing: an
  // empty file is never what was asked for.
  if (mesh.triangles.empty())
    throw geom::Error(geom::ErrorCode::InvalidArgument,
                      fmt::format("geom lsystem: the word of {} symbols draws nothing (no segment{}); nothing was "
                                  "written to {}",
                                  word.size(), a.leaves > 0.0 ? " and no leaf" : "", a.output));
  geom::CheckOptions co;
  co.self_intersections = false;
  const geom::MeshReport report = geom::check_mesh(mesh, co);
#ifdef LIBGEOM_HAS_render
  std::optional<geom::Image> picture;
  if (!a.preview.empty()) picture = cli::render_preview(mesh, a.threads);
#endif
  geom::save_mesh(mesh, a.output);
#ifdef LIBGEOM_HAS_render
  if (picture) geom::write_png(*picture, a.preview);
#endif
  const double seconds = cli::seconds_since(start);
  if (ctx.json) {
    j["output"] = a.output;
    j["geometry"] = a.solid ? "solid" : "tubes";
    j["segments"] = segments.size();
    j["max_depth"] = max_depth;
    j["polygons"] = turtle.polygons.size();
    if (a.leaves > 0.0) j["leaves"] = leaf_count;
    j["mesh"] = cli::mesh_json(mesh, report);
    if (a.solid) {
      j["cell"] = stats.cell;
      j["lattice"] = {stats.nx, stats.ny, stats.nz};
      j["min_radius"] = min_radius;
    }
    if (!a.preview.empty()) j["preview"] = a.preview;
    j["seconds"] = seconds;
    std::cout << j.dump(2) << "\n";
  } else if (!ctx.quiet) {
    std::cout << fmt::format("wrote {}: {} vertices, {} triangles, {}, {} segments, {} {}, {:.2f} s\n", a.output,
                             mesh.num_vertices(), mesh.num_triangles(), cli::shape_words(report), segments.size(),
                             report.components, report.components == 1 ? "component" : "components", seconds);
  }
  return cli::kOk;
}

}  // namespace

void register_lsystem(CLI::App& app, cli::Context& ctx) {
  auto args = std::make_shared<LSystemArgs>();
  auto* sub = app.add_subcommand(
      "lsystem",
      "Derive an L-system and write the plant drawn by the 3-D turtle as tubes or as a blobby solid (rule syntax: "
      "docs/procedural-lsystem.md)");
  cli::add_common_flags(sub, ctx);
  sub->add_option("--axiom", args->axiom, "Start word, e.g. F or A(1)B")->required();
  sub->add_option("--rule", args->rules, "A production, e.g. \"F -> F[+F]F[-F]F\" (repeatable)");
  sub->add_option("--rules-file", args->rules_file, "File with one production per line ('#' starts a comment)")
      ->check(CLI::ExistingFile);
  sub->add_option("-n,--steps", args->steps, "Derivation steps")->capture_default_str()->check(CLI::Range(0, 1000));
  sub->add_option("--seed", args->seed, "Seed of the stochastic productions")->capture_default_str()->check(cli::kSeed);
  sub->add_option("--ignore", args->ignore, "Symbols skipped when matching contexts, e.g. +-F");
  sub->add_option("--define", args->defines, "A constant usable in the rules, NAME=NUMBER (repeatable)");
  sub->add_option("--max-length", args->max_length, "Longest word allowed (modules)")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 40));
  sub->add_option("--angle", args->angle, "Turtle turn angle (degrees)")->capture_default_str();
  sub->add_option("--step", args->step, "Turtle step length")->capture_default_str();
  sub->add_option("--width", args->width, "Initial branch width (diameter)")
      ->capture_default_str()
      ->check(cli::kNonNegative);
  sub->add_option("--width-factor", args->width_factor, "Width multiplier of '!'")
      ->capture_default_str()
      ->check(cli::kPositive);
  sub->add_option("--tropism", args->tropism, "Direction the branches bend towards, e.g. 0 0 -1 (gravity)")
      ->expected(3);
  sub->add_option("--elasticity", args->elasticity, "Bending per segment towards --tropism (radians per |H x T|)")
      ->capture_default_str();
  sub->add_flag("--no-taper", args->no_taper, "Keep each segment's width constant (no taper towards the next)");
  sub->add_option("-o,--output", args->output, "Output mesh (.stl, .obj, .ply, .off, .3mf, .gltf, .glb)");
  sub->add_flag("--word", args->word, "Print the derived word on stdout (in the JSON report with --json)");
  sub->add_flag("--solid", args->solid,
                "Write the tessellated blobby solid (one closed manifold) instead of the swept tubes");
  sub->add_option("--cell", args->cell, "Lattice cell of --solid (default: 1/200 of the plant's diagonal)")
      ->check(cli::kPositive);
  sub->add_option("--min-radius", args->min_radius, "Thinnest branch radius of --solid (default: one cell)")
      ->check(cli::kNonNegative);
  sub->add_option("--leaves", args->leaves,
                  "Add the polygons drawn with { . } as closed leaves of this thickness")
      ->check(cli::kPositive);
  sub->add_option("--sides", args->sides, "Vertices per tube ring")->capture_default_str()->check(CLI::Range(3, 1024));
  sub->add_option("--max-joint-angle", args->max_joint_angle,
                  "Largest turn (degrees) swept through as one tube; sharper turns start a new tube")
      ->capture_default_str()
      ->check(cli::kFinite)->check(CLI::Range(0.0, 179.0));
  sub->add_option("--threads", args->threads, "Worker threads of --solid (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
#ifdef LIBGEOM_HAS_render
  sub->add_option("--preview", args->preview, "Also render the mesh to this PNG file");
#endif
  sub->callback([args, &ctx] { ctx.action = [args, &ctx] { return run(*args, ctx); }; });
}
