// geom mesh: mesh the objects of a scene file and write them. Every object is
// meshed before anything is written, and every file is written atomically,
// so a failing or interrupted run leaves the previous outputs untouched.
#include "cli.hpp"

#ifdef LIBGEOM_HAS_scene

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <geom/core/error.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/decimate.hpp>
#include <geom/mesh/io.hpp>
#include <geom/scene/scene.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "support.hpp"

namespace {

struct MeshArgs {
  std::string scene, output, object, format, bounds_text, preview;
  double cell = 0.0;
  int resolution = 0;
  bool check = false;
  double decimate = -1.0;
  int threads = 0;
  double max_memory_gib = 0.0;
  bool features = false;
  double feature_angle_deg = 30.0;
  bool split = false;
  double max_error = 0.0;
  double max_cell = 0.0;
  bool keep_fragments = false;
};

// Peak memory per output triangle of a run (tessellation, mesh buffers,
// check): 280-320 bytes measured (peak RSS) on samples/scenes/gyroid_part.json
// at cells 0.1 and 0.06 (5.6 and 15.7 million triangles).
constexpr double kBytesPerTriangle = 320.0;

// Expected triangle count at `cell` from a coarse tessellation over the
// same bounds: the tessellator makes 2.76 triangles per h² of surface (same
// measurement).
double estimate_triangles(const geom::SceneObject& o, const geom::SceneLattice& lattice,
                          const geom::SceneMeshOptions& base) {
  geom::SceneMeshOptions coarse;
  coarse.bounds = lattice.bounds;
  coarse.resolution = 48;
  coarse.threads = base.threads;
  coarse.cancel = base.cancel;
  const geom::Mesh m = geom::mesh_object(o, coarse);
  double area = 0.0;
  for (const auto& t : m.triangles) {
    const geom::vec3 a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
    area += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return 2.8 * area / (lattice.cell * lattice.cell);
}

struct Result {
  std::string name, path;
  geom::Mesh mesh;
  geom::MeshReport report;
  geom::SceneMeshStats stats;
  double seconds = 0.0;
  double memory_estimate = 0.0;
};

int run(const MeshArgs& a, const cli::Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  geom::MeshFormat format = geom::MeshFormat::Auto;
  if (!a.format.empty())
    format = geom::mesh_format_from_string(a.format);
  else
    (void)geom::mesh_format_from_path(a.output);  // unknown extension: fail before any work
  geom::Box3 bounds;
  if (!a.bounds_text.empty()) (void)cli::parse_bounds(a.bounds_text, bounds);

  const geom::Scene scene = geom::Scene::load(a.scene);
  std::vector<const geom::SceneObject*> objects;
  if (!a.object.empty())
    objects.push_back(&scene.object(a.object));
  else
    for (const auto& o : scene.objects()) objects.push_back(&o);

  // Output paths, checked before any work. Several objects go into one file
  // as its parts when the format has parts (unless --split), else to one
  // file per object named OUT-<object>.<ext>.
  const geom::MeshFormat resolved = format == geom::MeshFormat::Auto ? geom::mesh_format_from_path(a.output) : format;
  const bool one_file = objects.size() > 1 && geom::format_has_parts(resolved) && !a.split;
  std::vector<std::string> paths;
  for (const auto* o : objects)
    paths.push_back(objects.size() == 1 || one_file ? a.output : cli::output_with_name(a.output, o->name));
  {
    std::vector<cli::NamedPath> outputs;
    for (const auto& p : one_file ? std::vector<std::string>{a.output} : paths) outputs.push_back({"the output", p});
    if (!a.preview.empty()) outputs.push_back({"the --preview picture", a.preview});
    cli::check_output_paths(outputs, {{"the scene file", a.scene}});
  }

  cli::InterruptScope interrupt;
  cli::ProgressBar bar(ctx);
  geom::SceneMeshOptions options;
  options.cell = a.cell;
  options.resolution = a.resolution;
  options.bounds = bounds;
  options.threads = a.threads;
  options.features = a.features;
  options.feature_angle = a.feature_angle_deg * 3.141592653589793 / 180.0;
  options.max_error = a.max_error;
  options.max_cell = a.max_cell;
  options.remove_fragments = !a.keep_fragments;
  options.cancel = interrupt.token();

  // Guard rail: refuse jobs whose estimated memory exceeds the machine's.
  const double limit = a.max_memory_gib > 0.0 ? a.max_memory_gib * 1024.0 * 1024.0 * 1024.0
                                              : static_cast<double>(cli::physical_memory());
  std::vector<double> estimates(objects.size(), 0.0);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const auto& o = *objects[i];
    if (o.kind == geom::SceneObjectKind::Subdivision && o.subdivision) {
      estimates[i] = static_cast<double>(o.subdivision->refined_face_count(o.subdivision_levels)) *
                     cli::kBytesPerSubdivFace;
      if (limit > 0.0 && estimates[i] > limit)
        throw geom::Error(geom::ErrorCode::InvalidArgument,
                          fmt::format("object \"{}\": {} levels of subdivision make {} faces and need an estimated {} "
                                      "of memory, more than the {} {}; use fewer levels, or pass --max-memory GIB",
                                      o.name, o.subdivision_levels, o.subdivision->refined_face_count(o.subdivision_levels),
                                      cli::human_bytes(estimates[i]), cli::human_bytes(limit),
                                      a.max_memory_gib > 0.0 ? "given by --max-memory" : "of this machine"));
      continue;
    }
    if (o.kind != geom::SceneObjectKind::Solid) continue;
    const geom::SceneLattice l = geom::solid_lattice(o, options);
    const double cells = static_cast<double>(l.nx) * l.ny * l.nz;
    if (cells < 3e7) continue;  // at most a few GiB whatever the surface
    if (bar.enabled()) bar.draw(o.name + ": memory estimate", 0.0);
    estimates[i] = estimate_triangles(o, l, options) * kBytesPerTriangle;
    if (limit > 0.0 && estimates[i] > limit)
      throw geom::Error(
          geom::ErrorCode::InvalidArgument,
          fmt::format("object \"{}\": a lattice of {}x{}x{} cells (cell {:.4g}) needs an estimated {} of memory, more "
                      "than the {} {}; use a coarser --cell/--resolution, or pass --max-memory GIB to try anyway",
                      o.name, l.nx, l.ny, l.nz, l.cell, cli::human_bytes(estimates[i]), cli::human_bytes(limit),
                      a.max_memory_gib > 0.0 ? "given by --max-memory" : "of this machine"));
  }

  // Ctrl-C ends in Error(Cancelled), reported by main() with status 130.
  std::vector<Result> results;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const auto& o = *objects[i];
    const auto t0 = std::chrono::steady_clock::now();
    Result r;
    r.name = o.name;
    r.path = paths[i];
    r.memory_estimate = estimates[i];
    geom::SceneMeshOptions oo = options;
    oo.progress = bar.callback(objects.size() > 1 ? o.name : std::string());
    r.mesh = geom::mesh_object(o, oo, &r.stats);
    if (a.decimate >= 0.0) {
      if (bar.enabled()) bar.draw(o.name + ": decimate", 1.0);
      geom::DecimateOptions d;
      d.max_error = a.decimate;
      d.cancel = interrupt.token();
      r.mesh = geom::decimate(r.mesh, d);
    }
    interrupt.token().throw_if_cancelled("geom mesh");
    // (Nothing is written then: an empty file is never what was asked for.)
    if (r.mesh.triangles.empty())
      throw geom::Error(geom::ErrorCode::InvalidArgument,
                        "object \"" + o.name +
                            "\": the mesh is empty (no surface inside the bounds at this cell: check the bounds, "
                            "the cell and the solid's sizes)");
    if (bar.enabled()) bar.draw(o.name + ": check", 1.0);
    geom::CheckOptions co;
    co.self_intersections = a.check;
    co.cancel = interrupt.token();
    r.report = geom::check_mesh(r.mesh, co);
    r.seconds = cli::seconds_since(t0);
    results.push_back(std::move(r));
  }
  interrupt.token().throw_if_cancelled("geom mesh");

#ifdef LIBGEOM_HAS_render
  // The preview is rendered before anything is written, and written last.
  std::optional<geom::Image> picture;
  if (!a.preview.empty()) {
    if (bar.enabled()) bar.draw("preview", 1.0);
    geom::Mesh all;
    for (const auto& r : results) {
      const auto base = static_cast<geom::index_t>(all.positions.size());
      all.positions.insert(all.positions.end(), r.mesh.positions.begin(), r.mesh.positions.end());
      for (auto t : r.mesh.triangles) all.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    }
    picture = cli::render_preview(all, a.threads, interrupt.token());
  }
#endif

  // Every mesh is ready: write them (each atomically).
  if (bar.enabled()) bar.draw("write", 1.0);
  if (one_file) {
    std::vector<geom::MeshPart> parts;
    for (const auto& r : results) parts.push_back({r.name, &r.mesh});
    geom::SaveOptions so;
    so.format = format;
    so.units = scene.units();  // (3MF: written in millimetres)
    geom::save_mesh_parts(parts, a.output, so);
  } else {
    for (const auto& r : results) {
      geom::SaveOptions so;
      so.format = format;
      so.name = r.name;
      so.units = scene.units();
      geom::save_mesh(r.mesh, r.path, so);
    }
  }
#ifdef LIBGEOM_HAS_render
  if (picture) geom::write_png(*picture, a.preview);
#endif
  bar.clear();

  bool defects = false;
  for (const auto& r : results) {
    const bool ok = r.report.closed && r.report.edge_manifold && r.report.vertex_manifold && r.report.oriented &&
                    !r.report.has_degenerate && !r.report.has_duplicates &&
                    !(r.report.self_intersections_checked && r.report.self_intersecting);
    defects = defects || (a.check && !ok);
  }
  const double seconds = cli::seconds_since(start);
  if (ctx.json) {
    nlohmann::json j;
    j["scene"] = a.scene;
    j["objects"] = nlohmann::json::array();
    for (const auto& r : results) {
      nlohmann::json o = cli::mesh_json(r.mesh, r.report);
      o["name"] = r.name;
      o["output"] = r.path;
      const auto& obj = scene.object(r.name);
      o["kind"] = std::string(geom::to_string(obj.kind));
      if (obj.kind == geom::SceneObjectKind::Solid) {
        o["cell"] = r.stats.cell;
        o["lattice"] = {r.stats.nx, r.stats.ny, r.stats.nz};
        o["clipped"] = r.stats.clipped;
      }
      if (r.memory_estimate > 0.0) o["memory_estimate_bytes"] = r.memory_estimate;
      o["seconds"] = r.seconds;
      j["objects"].push_back(std::move(o));
    }
    if (!a.preview.empty()) j["preview"] = a.preview;
    j["defects"] = defects;
    j["seconds"] = seconds;
    std::cout << j.dump(2) << "\n";
  } else if (!ctx.quiet) {
    for (const auto& r : results) {
      std::string extra;
      if (r.stats.nx > 0) extra = fmt::format(", cell {:.4g}", r.stats.cell);
      const std::string where = one_file ? fmt::format("{} (part {})", r.path, r.name) : r.path;
      std::cout << fmt::format("wrote {}: {} vertices, {} triangles, {}, volume {:.6g}{}, {:.2f} s\n", where,
                               r.mesh.num_vertices(), r.mesh.num_triangles(), cli::shape_words(r.report),
                               r.report.volume, extra, r.seconds);
      if (a.check) std::cout << "  check: " << r.report.summary() << "\n";
    }
  }
  return defects ? cli::kDefects : cli::kOk;
}

}  // namespace

void register_mesh(CLI::App& app, cli::Context& ctx) {
  auto args = std::make_shared<MeshArgs>();
  auto* sub = app.add_subcommand(
      "mesh",
      "Mesh the objects of a scene file (JSON, see docs/scene-format.md) and write them; several objects go "
      "into one file as its parts when the format has parts (obj, stl_ascii, 3mf, gltf, glb), else (or with "
      "--split) to several files named OUT-<object>.<ext>");
  cli::add_common_flags(sub, ctx);
  sub->add_option("scene", args->scene, "Scene file (.json)")->required();
  sub->add_option("-o,--output", args->output, "Output mesh file (format from the extension unless --format)")
      ->required();
  sub->add_option("--object", args->object, "Mesh only the object of this name");
  auto* cell = sub->add_option("--cell,--min-cell", args->cell,
                               "Lattice cell edge for solids, in scene units (overrides the scene); with --max-error "
                               "the finest cell (hence --min-cell, the same option)")
                   ->check(cli::kPositive);
  auto* res = sub->add_option("--resolution", args->resolution,
                              "Cells along the longest axis of the bounds for solids (overrides the scene)")
                  ->check(CLI::Range(1, 1000000));
  cell->excludes(res);
  sub->add_option("--bounds", args->bounds_text, "Region to mesh for solids: x0,y0,z0,x1,y1,z1")
      ->check([](const std::string& s) {
        geom::Box3 b;
        return cli::parse_bounds(s, b);
      });
  sub->add_option("--format", args->format, "Output format (default: from the extension)")
      ->check(CLI::IsMember({"stl", "stl_ascii", "obj", "ply", "ply_ascii", "off", "3mf", "gltf", "glb"}));
  sub->add_flag("--check", args->check,
                "Run the full mesh check (with self-intersections); exit status 3 when it finds defects");
  sub->add_option("--decimate", args->decimate, "Simplify the result with this maximum geometric error (scene units)")
      ->check(cli::kNonNegative);
  sub->add_flag("--features", args->features,
                "Feature-preserving tessellation of solids: exact box corners and edges (see docs/tessellation.md)");
  sub->add_option("--feature-angle", args->feature_angle_deg,
                  "Normal spread in degrees above which a cell holds a sharp feature")
      ->capture_default_str()
      ->check(cli::kFinite)->check(CLI::Range(1.0, 179.0));
  sub->add_option("--max-error", args->max_error,
                  "Adaptive resolution of solids: coarsen flat regions, every triangle within this distance of the "
                  "true surface (scene units); sharp edges kept with --features")
      ->check(cli::kPositive);
  sub->add_option("--max-cell", args->max_cell, "With --max-error: the longest triangle edge allowed (scene units)")
      ->check(cli::kPositive);
  sub->add_flag("--keep-fragments", args->keep_fragments,
                "Keep the small pieces into which marching cubes cuts parts of a solid thinner than a cell "
                "(by default they are removed when the solid joins them to another piece)");
  sub->add_flag("--split", args->split, "One file per object (OUT-<object>.<ext>) even when the format has parts");
  sub->add_option("--threads", args->threads, "Worker threads (0 = all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  sub->add_option("--max-memory", args->max_memory_gib,
                  "Memory limit in GiB for the estimate check (default: the machine's physical memory)")
      ->check(cli::kPositive);
#ifdef LIBGEOM_HAS_render
  sub->add_option("--preview", args->preview, "Also render the result to this PNG file");
#endif
  sub->callback([args, &ctx] { ctx.action = [args, &ctx] { return run(*args, ctx); }; });
}

#else

void register_mesh(CLI::App&, cli::Context&) {}  // scene module not built

#endif
