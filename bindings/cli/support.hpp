#pragma once
// Helpers shared by the geom subcommands (implemented in support_*.cpp):
// progress bar, Ctrl-C cancellation, output checks, memory guard rail and
// the mesh report printed by mesh / info / check.
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <geom/core/box.hpp>
#include <geom/core/progress.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/mesh.hpp>

#include "cli.hpp"

#ifdef LIBGEOM_HAS_render
#include <geom/render/image.hpp>
#endif

namespace cli {

/// A progress bar on stderr, drawn only when stderr is a terminal and the
/// run is not --quiet: "[#####-----]  52%  part: marching cubes   1.4 s".
class ProgressBar {
 public:
  explicit ProgressBar(const Context& ctx);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;
  [[nodiscard]] bool enabled() const noexcept { return enabled_; }
  /// A callback for library calls; `label` prefixes the phase name.
  [[nodiscard]] geom::ProgressFn callback(const std::string& label);
  /// Draw one state (fraction in [0, 1]).
  void draw(const std::string& phase, double fraction);
  /// Erase the bar (before printing other text).
  void clear();

 private:
  bool enabled_ = false;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
};

/// While alive, SIGINT (Ctrl-C) cancels `token()` instead of killing the
/// process; a second Ctrl-C kills as usual.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
  [[nodiscard]] const geom::CancelToken& token() const noexcept { return token_; }
  [[nodiscard]] bool interrupted() const noexcept { return token_.cancelled(); }

 private:
  geom::CancelToken token_;
};

/// Check that `path` can be written before any work: its folder exists, is
/// a folder and accepts a new file, and `path` itself is not a folder.
/// @throws geom::Error(Io) naming the path and the problem.
void check_output_path(const std::string& path);

/// A path with the role it plays in a command, for messages.
struct NamedPath {
  std::string role;  ///< e.g. "the scene file", "the --preview picture"
  std::string path;
};
/// check_output_path for each output, and that no output is one of the
/// inputs or another output (the same file by any name: links, "./", ...):
/// `geom mesh part.json -o part.json` must not replace the scene.
/// @throws geom::Error(InvalidArgument) naming both roles.
void check_output_paths(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs);

/// Peak bytes per refined face of a subdivision job (OpenSubdiv's levels,
/// the polygons, their triangles and the check; measured: a cube cage at
/// level 9, 1.6 M faces, peaked at ~0.6 GB).
inline constexpr double kBytesPerSubdivFace = 400.0;

/// Bytes of physical memory of the machine (0 if unknown).
[[nodiscard]] std::uint64_t physical_memory();

/// "1.5 GiB".
[[nodiscard]] std::string human_bytes(double bytes);

/// `path` with "-name" inserted before the extension: out.stl -> out-bracket.stl.
[[nodiscard]] std::string output_with_name(const std::string& path, const std::string& name);

/// Lower-case extension without the dot ("" if none).
[[nodiscard]] std::string lower_extension(const std::string& path);

/// JSON summary of a mesh and its check.
[[nodiscard]] nlohmann::json mesh_json(const geom::Mesh& mesh, const geom::MeshReport& report);

/// "closed, manifold" / "open (12 boundary edges), non-manifold" ...
[[nodiscard]] std::string shape_words(const geom::MeshReport& report);

/// Add --json and -q/--quiet to a subcommand too, so that they may follow it.
void add_common_flags(CLI::App* sub, Context& ctx);

#ifdef LIBGEOM_HAS_render
/// The --preview picture of `mesh` (640×480, three-quarter view;
/// support_preview.cpp). Rendered before the outputs are written, so that a
/// failure leaves them untouched, and written (geom::write_png) after them.
/// @throws geom::Error(Cancelled) when `cancel` is.
[[nodiscard]] geom::Image render_preview(const geom::Mesh& mesh, int threads, const geom::CancelToken& cancel = {});
#endif

/// Seconds since `start`.
[[nodiscard]] double seconds_since(std::chrono::steady_clock::time_point start);

/// Parse "x0,y0,z0,x1,y1,z1"; returns an error text for CLI11 ("" if fine).
[[nodiscard]] std::string parse_bounds(const std::string& text, geom::Box3& out);

}  // namespace cli
