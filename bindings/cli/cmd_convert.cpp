// geom convert: read a mesh in one format and write it in another (format
// from the extensions, or --format); the output is written atomically.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <geom/core/error.hpp>
#include <geom/mesh/io.hpp>

#include "cli.hpp"
#include "support.hpp"
#include "support_inputs.hpp"

namespace {

struct ConvertArgs {
  std::string input, output, format;
};

int run(const ConvertArgs& a, const cli::Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  const geom::MeshFormat format =
      a.format.empty() ? geom::mesh_format_from_path(a.output) : geom::mesh_format_from_string(a.format);
  cli::check_output_path(a.output);
  if (cli::is_scene_path(a.input))
    throw geom::Error(geom::ErrorCode::InvalidArgument,
                      fmt::format("'{}' is a scene file, not a mesh: mesh it with geom mesh {} -o {}", a.input, a.input,
                                  a.output));
  const geom::Mesh mesh = geom::load_mesh(a.input);
  geom::SaveOptions so;
  so.format = format;
  geom::save_mesh(mesh, a.output, so);
  const double seconds = cli::seconds_since(start);
  if (ctx.json) {
    nlohmann::json j{{"input", a.input},
                     {"output", a.output},
                     {"format", std::string(geom::to_string(format))},
                     {"vertices", mesh.num_vertices()},
                     {"triangles", mesh.num_triangles()},
                     {"seconds", seconds}};
    std::cout << j.dump(2) << "\n";
  } else if (!ctx.quiet) {
    std::cout << fmt::format("wrote {} ({}): {} vertices, {} triangles, {:.2f} s\n", a.output,
                             geom::to_string(format), mesh.num_vertices(), mesh.num_triangles(), seconds);
  }
  return cli::kOk;
}

}  // namespace

void register_convert(CLI::App& app, cli::Context& ctx) {
  auto args = std::make_shared<ConvertArgs>();
  auto* sub = app.add_subcommand("convert", "Convert a mesh between formats: STL, OBJ, PLY, OFF, 3MF, glTF/GLB");
  cli::add_common_flags(sub, ctx);
  sub->add_option("input", args->input, "Input mesh file")->required();
  sub->add_option("output", args->output, "Output mesh file (format from the extension unless --format)")->required();
  sub->add_option("--format", args->format, "Output format")
      ->check(CLI::IsMember({"stl", "stl_ascii", "obj", "ply", "ply_ascii", "ply_be", "off", "3mf", "gltf", "glb"}));
  sub->callback([args, &ctx] { ctx.action = [args, &ctx] { return run(*args, ctx); }; });
}
