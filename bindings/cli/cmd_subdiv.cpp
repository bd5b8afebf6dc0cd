// geom subdiv: refine a control cage (OBJ/OFF/PLY) by Catmull-Clark, Loop or
// bilinear subdivision and write the result; --limit projects the refined
// vertices onto the limit surface, --tessellate samples the limit surface.
#include "cli.hpp"
#include "support.hpp"

#ifdef LIBGEOM_HAS_subdiv

#include <chrono>
#include <iostream>
#include <map>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <geom/core/error.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/io.hpp>
#include <geom/subdiv/cage_io.hpp>
#include <geom/subdiv/subdivision_surface.hpp>

namespace {

struct SubdivArgs {
  std::string input, output, scheme = "catmark", boundary = "edge_and_corner", crease_method = "uniform";
  int levels = 2;
  int tessellate = 0;
  bool limit = false;
};

std::string lower_extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  std::string e = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (auto& ch : e) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return e;
}

int run(const SubdivArgs& a, const cli::Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  static const std::map<std::string, geom::SubdivScheme> kSchemes = {
      {"catmark", geom::SubdivScheme::CatmullClark},
      {"loop", geom::SubdivScheme::Loop},
      {"bilinear", geom::SubdivScheme::Bilinear}};
  static const std::map<std::string, geom::BoundaryInterpolation> kBoundary = {
      {"none", geom::BoundaryInterpolation::None},
      {"edge_only", geom::BoundaryInterpolation::EdgeOnly},
      {"edge_and_corner", geom::BoundaryInterpolation::EdgeAndCorner}};
  geom::SubdivOptions options;
  options.scheme = kSchemes.at(a.scheme);
  options.boundary = kBoundary.at(a.boundary);
  options.crease_method = a.crease_method == "chaikin" ? geom::CreaseMethod::Chaikin : geom::CreaseMethod::Uniform;
  cli::check_output_paths({{"the output", a.output}}, {{"the cage", a.input}});
  const geom::SubdivisionSurface surface(geom::load_cage(a.input), options);

  geom::Mesh triangles;
  std::size_t faces = 0;
  const bool obj = lower_extension(a.output) == "obj";
  if (a.tessellate > 0) {
    triangles = surface.tessellate(a.tessellate);
    faces = triangles.num_triangles();
    geom::save_mesh(triangles, a.output);
  } else {
    // Guard rail: refuse a refinement whose estimated memory exceeds the machine's.
    const double need = static_cast<double>(surface.refined_face_count(a.levels)) * cli::kBytesPerSubdivFace;
    if (const double have = static_cast<double>(cli::physical_memory()); have > 0.0 && need > have)
      throw geom::Error(geom::ErrorCode::InvalidArgument,
                        fmt::format("{} levels make {} faces and need an estimated {} of memory, more than the {} of "
                                    "this machine; use fewer --levels",
                                    a.levels, surface.refined_face_count(a.levels), cli::human_bytes(need),
                                    cli::human_bytes(have)));
    // OBJ keeps the quads (or Loop triangles); other formats get triangles.
    geom::PolygonMesh poly = surface.refine_polygons(a.levels, {.limit = a.limit, .uvs = true});
    faces = poly.num_faces();
    if (obj) geom::save_polygons(poly, a.output);
    std::size_t off = 0;
    for (const geom::index_t n : poly.face_sizes) {
      for (geom::index_t k = 1; k + 1 < n; ++k)
        triangles.triangles.push_back(
            {poly.face_indices[off], poly.face_indices[off + k], poly.face_indices[off + k + 1]});
      off += n;
    }
    triangles.positions = std::move(poly.positions);
    triangles.normals = std::move(poly.normals);
    triangles.uvs = std::move(poly.uvs);
    if (!obj) geom::save_mesh(triangles, a.output);
  }
  geom::CheckOptions check;
  check.self_intersections = false;
  const geom::MeshReport report = geom::check_mesh(triangles, check);
  const bool manifold = report.edge_manifold && report.vertex_manifold;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string how = a.tessellate > 0 ? fmt::format("{}, limit tessellation {} per face", a.scheme, a.tessellate)
                                           : fmt::format("{}, {} level{}{}", a.scheme, a.levels,
                                                         a.levels == 1 ? "" : "s", a.limit ? ", limit" : "");
  if (ctx.json) {
    nlohmann::json j;
    j["input"] = a.input;
    j["output"] = a.output;
    j["scheme"] = a.scheme;
    j["boundary"] = a.boundary;
    j["levels"] = a.tessellate > 0 ? 0 : a.levels;
    j["tessellate"] = a.tessellate;
    j["limit"] = a.limit || a.tessellate > 0;
    j["cage"] = {{"vertices", surface.num_vertices()},
                 {"faces", surface.num_faces()},
                 {"edges", surface.num_edges()},
                 {"creases", surface.cage().creases.size()},
                 {"corners", surface.cage().corners.size()}};
    j["result"] = {{"vertices", triangles.num_vertices()}, {"faces", faces},
                   {"triangles", triangles.num_triangles()}, {"closed", report.closed},
                   {"manifold", manifold},  {"oriented", report.oriented},
                   {"genus", report.genus}};
    j["seconds"] = seconds;
    std::cout << j.dump(2) << "\n";
  } else if (!ctx.quiet) {
    std::cout << fmt::format("wrote {}: {} vertices, {} {} ({}), {}, {}, {:.2f} s\n", a.output,
                             triangles.num_vertices(), obj && a.tessellate == 0 ? faces : triangles.num_triangles(),
                             obj && a.tessellate == 0 ? "faces" : "triangles", how,
                             report.closed ? "closed" : "open", manifold ? "manifold" : "non-manifold", seconds);
  }
  return cli::kOk;
}

}  // namespace

void register_subdiv(CLI::App& app, cli::Context& ctx) {
  auto args = std::make_shared<SubdivArgs>();
  auto* sub = app.add_subcommand(
      "subdiv",
      "Subdivide a polygon control cage (OBJ with OpenSubdiv crease/corner/hole tags, OFF, PLY) and write the "
      "refined mesh (OBJ keeps quads; STL/PLY/OFF/3MF/glTF get triangles)");
  sub->add_option("cage", args->input, "Control cage file")->required();
  sub->add_option("-o,--output", args->output, "Output mesh file (format from the extension)")->required();
  sub->add_option("--levels", args->levels, "Uniform refinement levels")
      ->capture_default_str()
      ->check(CLI::Range(0, 10));
  sub->add_option("--scheme", args->scheme, "Subdivision scheme")
      ->capture_default_str()
      ->check(CLI::IsMember({"catmark", "loop", "bilinear"}));
  sub->add_option("--boundary", args->boundary, "Boundary interpolation")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "edge_only", "edge_and_corner"}));
  sub->add_option("--crease-method", args->crease_method, "How semi-sharp creases decay")
      ->capture_default_str()
      ->check(CLI::IsMember({"uniform", "chaikin"}));
  sub->add_flag("--limit", args->limit, "Move the refined vertices onto the limit surface (limit normals)");
  sub->add_option("--tessellate", args->tessellate,
                  "Instead of refining, write the limit surface sampled with N segments per cage edge "
                  "(crack-free; N even for cages with non-native faces)")
      ->check(CLI::Range(1, 1024));
  sub->callback([args, &ctx] { ctx.action = [args, &ctx] { return run(*args, ctx); }; });
}

#else

void register_subdiv(CLI::App&, cli::Context&) {}  // subdiv module not built

#endif
