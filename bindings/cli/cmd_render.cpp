// geom render: a preview picture (PNG or binary PPM) of a mesh file, or of
// the objects of a scene file (meshed with their own settings), rasterized
// with Phong shading and antialiasing.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <geom/core/error.hpp>
#include <geom/render/camera.hpp>
#include <geom/render/filter.hpp>
#include <geom/render/image.hpp>
#include <geom/render/render.hpp>

#include "cli.hpp"
#include "support.hpp"
#include "support_inputs.hpp"

namespace {

struct RenderArgs : cli::InputArgs {
  std::string output;
  std::string view = "iso", projection = "perspective", size = "800x600", filter = "lanczos3";
  int samples = 4;
  bool wireframe = false, jitter = false, ground_shadow = false, flat = false, cull = false;
};

// "800x600" -> width, height; an error text for CLI11 ("" if fine).
std::string parse_size(const std::string& text, int& w, int& h) {
  const auto x = text.find_first_of("xX");
  try {
    if (x == std::string::npos) throw std::invalid_argument("no x");
    std::size_t a = 0, b = 0;
    w = std::stoi(text.substr(0, x), &a);
    h = std::stoi(text.substr(x + 1), &b);
    if (a != x || b != text.size() - x - 1) throw std::invalid_argument("junk");
  } catch (const std::exception&) {
    return "expected WIDTHxHEIGHT, e.g. 800x600, got '" + text + "'";
  }
  if (w < 1 || h < 1 || w > 16384 || h > 16384)
    return "width and height must be in [1, 16384], got '" + text + "'";
  return "";
}

int run(const RenderArgs& a, const cli::Context& ctx) {
  const auto start = std::chrono::steady_clock::now();
  const std::string ext = cli::lower_extension(a.output);  // png or ppm: checked by the option
  cli::check_output_paths({{"the picture", a.output}}, {{"the input", a.input}});
  geom::RenderSettings s;
  (void)parse_size(a.size, s.width, s.height);  // validated by the option check
  s.samples = {a.samples, a.jitter ? geom::SampleLayout::Jittered : geom::SampleLayout::Regular, 0};
  s.filter = geom::parse_filter(a.filter);
  s.wireframe = a.wireframe;
  s.ground_shadow = a.ground_shadow;
  s.shading = a.flat ? geom::Shading::Flat : geom::Shading::Phong;
  s.cull_back_faces = a.cull;
  s.threads = a.threads;
  const geom::View view = geom::parse_view(a.view);
  const geom::Projection projection = geom::parse_projection(a.projection);

  cli::InterruptScope interrupt;
  cli::ProgressBar bar(ctx);
  const cli::InputOptions in = a.options(interrupt.token(), &bar);
  const std::vector<cli::NamedMesh> meshes = cli::read_meshes(a.input, in);
  // All objects in one picture.
  geom::Mesh all;
  for (const auto& m : meshes) {
    const auto base = static_cast<geom::index_t>(all.positions.size());
    const bool normals = m.mesh.has_normals() && (all.positions.empty() || all.has_normals());
    if (!normals) all.normals.clear();
    all.positions.insert(all.positions.end(), m.mesh.positions.begin(), m.mesh.positions.end());
    if (normals) all.normals.insert(all.normals.end(), m.mesh.normals.begin(), m.mesh.normals.end());
    for (const auto& t : m.mesh.triangles) all.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  s.progress = bar.callback("render");
  s.cancel = interrupt.token();
  const geom::Image img = geom::render(all, s, view, projection);
  if (ext == "png")
    geom::write_png(img, a.output);
  else
    geom::write_ppm(img, a.output);
  bar.clear();
  const double secs = cli::seconds_since(start);
  if (ctx.json) {
    nlohmann::json j;
    j["file"] = a.input;
    j["output"] = a.output;
    j["width"] = s.width;
    j["height"] = s.height;
    j["samples"] = a.samples;
    j["filter"] = std::string(geom::to_string(s.filter));
    j["view"] = std::string(geom::to_string(view));
    j["triangles"] = all.num_triangles();
    j["seconds"] = secs;
    std::cout << j.dump(2) << "\n";
  } else if (!ctx.quiet) {
    std::cout << fmt::format("wrote {}: {}x{}, {} triangles, {:.2f} s\n", a.output, s.width, s.height,
                             all.num_triangles(), secs);
  }
  return cli::kOk;
}

}  // namespace

void register_render(CLI::App& app, cli::Context& ctx) {
  auto args = std::make_shared<RenderArgs>();
  auto* sub = app.add_subcommand(
      "render",
      "Preview picture (PNG or binary PPM) of a mesh file (STL, OBJ, PLY, OFF, 3MF, glTF) or of the objects of a "
      "scene file (.json, meshed with their own settings): Phong shading, antialiasing");
  cli::add_common_flags(sub, ctx);
  cli::add_input_options(sub, *args);
  sub->add_option("-o,--output", args->output, "Picture to write (.png or .ppm)")
      ->required()
      ->check([](const std::string& path) {
        const std::string ext = cli::lower_extension(path);
        return ext == "png" || ext == "ppm" ? std::string() : "must end in .png or .ppm, got '" + path + "'";
      });
  // (Checked while parsing: a bad name is a usage error, status 2.)
  const auto parses = [](auto parse) {
    return [parse](const std::string& text) -> std::string {
      try {
        (void)parse(text);
        return {};
      } catch (const std::exception& e) {
        return e.what();
      }
    };
  };
  sub->add_option("--view", args->view,
                  "front, back, left, right (side), top, bottom, iso or three-quarter")
      ->capture_default_str()
      ->check(parses([](const std::string& t) { return geom::parse_view(t); }));
  sub->add_option("--projection", args->projection, "perspective or orthographic")
      ->capture_default_str()
      ->check(parses([](const std::string& t) { return geom::parse_projection(t); }));
  sub->add_option("--size", args->size, "Picture size WIDTHxHEIGHT in pixels")
      ->capture_default_str()
      ->check([](const std::string& t) {
        int w, h;
        return parse_size(t, w, h);
      });
  sub->add_option("--samples", args->samples, "k for k x k samples per pixel")
      ->capture_default_str()
      ->check(CLI::Range(1, 16));
  sub->add_option("--filter", args->filter, "Reconstruction filter: box, tent, catmull-rom, mitchell, lanczos3")
      ->capture_default_str()
      ->check(parses([](const std::string& t) { return geom::parse_filter(t); }));
  sub->add_flag("--jitter", args->jitter, "Jittered (stratified random) instead of regular samples");
  sub->add_flag("--wireframe", args->wireframe, "Draw the triangle edges over the shading");
  sub->add_flag("--ground-shadow", args->ground_shadow, "Shadow of the key light on the plane below the object");
  sub->add_flag("--flat", args->flat, "Flat shading (one normal per triangle)");
  sub->add_flag("--cull", args->cull, "Cull back faces (closed meshes only)");
  sub->callback([args, &ctx] { ctx.action = [args, &ctx] { return run(*args, ctx); }; });
}
