// geom terrain: fractal terrain by midpoint displacement or fBm, written as a
// mesh, optionally closed into a watertight printable slab.
#include "cli.hpp"

#ifdef LIBGEOM_HAS_procedural

#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <geom/core/error.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/io.hpp>
#include <geom/procedural/terrain.hpp>

#include "support.hpp"

namespace {

struct TerrainArgs {
  std::string output, method = "midpoint", shape = "square", displacement = "gaussian", noise = "gradient";
  std::string format, preview;
  std::optional<int> levels, resolution;
  double size = 1.0, roughness = 0.5, amplitude = 0.1;
  double frequency = 4.0, lacunarity = 2.0, gain = 0.5;
  int octaves = 6;
  std::uint64_t seed = 0;
  bool slab = false;
  std::optional<double> base;
  bool fbm_option_given = false, midpoint_option_given = false;
};

int usage(const std::string& what) {
  std::cerr << "geom terrain: " << what << "\nRun with --help for more information.\n";
  return cli::kUsage;
}

int run(const TerrainArgs& a, const cli::Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  const bool midpoint = a.method == "midpoint";
  if (midpoint && a.resolution) return usage("--resolution applies to --method fbm (use --levels for midpoint)");
  if (!midpoint && a.levels) return usage("--levels applies to --method midpoint (use --resolution for fbm)");
  if (midpoint && a.fbm_option_given)
    return usage("--frequency, --octaves, --lacunarity, --gain and --noise apply to --method fbm");
  if (!midpoint && a.midpoint_option_given)
    return usage("--roughness, --shape and --displacement apply to --method midpoint");
  if (a.base && !a.slab) return usage("--base needs --slab");
  std::vector<cli::NamedPath> outputs{{"the output", a.output}};
  if (!a.preview.empty()) outputs.push_back({"the --preview picture", a.preview});
  cli::check_output_paths(outputs, {});
  geom::MeshFormat format = a.format.empty() ? geom::mesh_format_from_path(a.output)
                                             : geom::mesh_format_from_string(a.format);

  geom::Mesh mesh;
  nlohmann::json params;
  if (midpoint) {
    geom::MidpointTerrainOptions o;
    o.shape = a.shape == "triangle" ? geom::TerrainShape::Triangle : geom::TerrainShape::Square;
    o.displacement = a.displacement == "uniform" ? geom::Displacement::Uniform : geom::Displacement::Gaussian;
    o.size = a.size;
    o.levels = a.levels.value_or(7);
    o.roughness = a.roughness;
    o.amplitude = a.amplitude;
    o.seed = a.seed;
    mesh = geom::midpoint_terrain(o);
    params = {{"shape", a.shape},         {"levels", o.levels},       {"roughness", o.roughness},
              {"amplitude", o.amplitude}, {"displacement", a.displacement}};
  } else {
    geom::FbmTerrainOptions o;
    o.size = a.size;
    o.resolution = a.resolution.value_or(128);
    o.amplitude = a.amplitude;
    o.frequency = a.frequency;
    o.octaves = a.octaves;
    o.lacunarity = a.lacunarity;
    o.gain = a.gain;
    o.kind = a.noise == "value" ? geom::NoiseKind::Value : geom::NoiseKind::Gradient;
    if (a.seed > std::numeric_limits<std::uint32_t>::max())
      throw geom::Error(geom::ErrorCode::InvalidArgument,
                        fmt::format("fbm_terrain: seed must be < 2^32 (seed = {})", a.seed));
    o.seed = static_cast<std::uint32_t>(a.seed);
    mesh = geom::fbm_terrain(o);
    params = {{"resolution", o.resolution}, {"amplitude", o.amplitude}, {"frequency", o.frequency},
              {"octaves", o.octaves},       {"lacunarity", o.lacunarity}, {"gain", o.gain},
              {"noise", a.noise}};
  }
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (const auto& p : mesh.positions) {
    zmin = std::min(zmin, p.z);
    zmax = std::max(zmax, p.z);
  }
  double base = 0.0;
  if (a.slab) {
    base = a.base.value_or(zmin - 0.1 * a.size);
    mesh = geom::terrain_slab(mesh, base);
  }
  geom::CheckOptions co;
  co.self_intersections = false;  // a height field over a planar triangulation cannot cross itself
  const geom::MeshReport report = geom::check_mesh(mesh, co);
  geom::SaveOptions so;
  so.format = format;
  so.name = "terrain";
#ifdef LIBGEOM_HAS_render
  std::optional<geom::Image> picture;
  if (!a.preview.empty()) picture = cli::render_preview(mesh, 0);
#endif
  geom::save_mesh(mesh, a.output, so);
#ifdef LIBGEOM_HAS_render
  if (picture) geom::write_png(*picture, a.preview);
#endif
  const bool defects = a.slab && !(report.closed && report.edge_manifold && report.vertex_manifold &&
                                   report.oriented && report.outward);
  const double seconds = cli::seconds_since(start);
  if (ctx.json) {
    nlohmann::json j = cli::mesh_json(mesh, report);
    j["output"] = a.output;
    j["method"] = a.method;
    j["size"] = a.size;
    j["seed"] = a.seed;
    j["parameters"] = params;
    j["height_range"] = {zmin, zmax};
    j["slab"] = a.slab;
    if (a.slab) j["base"] = base;
    if (!a.preview.empty()) j["preview"] = a.preview;
    j["defects"] = defects;
    j["seconds"] = seconds;
    std::cout << j.dump(2) << "\n";
  } else if (!ctx.quiet) {
    std::cout << fmt::format("wrote {}: {} vertices, {} triangles, {} terrain, heights {:.4g} .. {:.4g}{}, {:.2f} s\n",
                             a.output, mesh.num_vertices(), mesh.num_triangles(), a.method, zmin, zmax,
                             a.slab ? fmt::format(", slab on z = {:.4g}: {}, volume {:.6g}", base,
                                                  cli::shape_words(report), report.volume)
                                    : std::string(),
                             seconds);
  }
  return defects ? cli::kDefects : cli::kOk;
}

}  // namespace

void register_terrain(CLI::App& app, cli::Context& ctx) {
  auto args = std::make_shared<TerrainArgs>();
  auto* sub = app.add_subcommand(
      "terrain",
      "Make a fractal terrain (midpoint displacement of triangles, or fBm noise on a grid) over a square of side "
      "--size centred at the origin, and write it as a mesh; --slab closes it into a watertight printable solid");
  cli::add_common_flags(sub, ctx);
  sub->add_option("-o,--output", args->output, "Output mesh file (.stl, .obj, .ply, .off, .3mf, .gltf, .glb)")
      ->required();
  sub->add_option("--method", args->method, "midpoint: recursive midpoint displacement; fbm: fBm noise on a grid")
      ->capture_default_str()
      ->check(CLI::IsMember({"midpoint", "fbm"}));
  sub->add_option("--levels", args->levels, "Midpoint subdivision levels (default 7: 2*4^7 = 32768 triangles)");
  sub->add_option("--resolution", args->resolution, "fBm grid cells per side (default 128: 2*128^2 triangles)");
  sub->add_option("--size", args->size, "Side of the footprint (model units)")->capture_default_str();
  sub->add_option("--amplitude", args->amplitude,
                  "Height scale: first-level displacement (midpoint) or fBm multiplier (model units)")
      ->capture_default_str();
  sub->add_option("--seed", args->seed, "Random seed (fbm: < 2^32)")->capture_default_str()->check(cli::kSeed);
  auto mark_mid = [args](const auto&) { args->midpoint_option_given = true; };
  auto mark_fbm = [args](const auto&) { args->fbm_option_given = true; };
  sub->add_option_function<double>("--roughness", [args, mark_mid](double v) { args->roughness = v; mark_mid(v); },
                                   "Midpoint: factor in (0, 1] by which displacements shrink per level (default 0.5)");
  sub->add_option_function<std::string>("--shape", [args, mark_mid](const std::string& v) { args->shape = v; mark_mid(v); },
                                        "Midpoint footprint: square or triangle (default square)")
      ->check(CLI::IsMember({"square", "triangle"}));
  sub->add_option_function<std::string>("--displacement",
                                        [args, mark_mid](const std::string& v) { args->displacement = v; mark_mid(v); },
                                        "Midpoint displacement distribution: gaussian or uniform (default gaussian)")
      ->check(CLI::IsMember({"gaussian", "uniform"}));
  sub->add_option_function<double>("--frequency", [args, mark_fbm](double v) { args->frequency = v; mark_fbm(v); },
                                   "fBm: noise lattice units per model unit (default 4)");
  sub->add_option_function<int>("--octaves", [args, mark_fbm](int v) { args->octaves = v; mark_fbm(v); },
                                "fBm: octaves, 1..30 (default 6)");
  sub->add_option_function<double>("--lacunarity", [args, mark_fbm](double v) { args->lacunarity = v; mark_fbm(v); },
                                   "fBm: frequency factor per octave, >= 1 (default 2)");
  sub->add_option_function<double>("--gain", [args, mark_fbm](double v) { args->gain = v; mark_fbm(v); },
                                   "fBm: amplitude factor per octave, in (0, 1) (default 0.5)");
  sub->add_option_function<std::string>("--noise", [args, mark_fbm](const std::string& v) { args->noise = v; mark_fbm(v); },
                                        "fBm: gradient (Perlin) or value noise (default gradient)")
      ->check(CLI::IsMember({"gradient", "value"}));
  sub->add_flag("--slab", args->slab, "Close the terrain into a watertight slab (flat base, side walls)");
  sub->add_option("--base", args->base, "Height of the slab's base, below the lowest point (default: lowest - size/10)");
  sub->add_option("--format", args->format, "Output format (default: from the extension)")
      ->check(CLI::IsMember({"stl", "stl_ascii", "obj", "ply", "ply_ascii", "off", "3mf", "gltf", "glb"}));
#ifdef LIBGEOM_HAS_render
  sub->add_option("--preview", args->preview, "Also render a preview picture (PNG)");
#endif
  sub->callback([args, &ctx] { ctx.action = [args, &ctx] { return run(*args, ctx); }; });
}

#else

void register_terrain(CLI::App&, cli::Context&) {}  // procedural module not built

#endif
