// Output helpers of the geom tool: progress bar, Ctrl-C, output checks,
// memory, mesh reports.
#include <atomic>
#include <cctype>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <geom/core/error.hpp>

#include "support.hpp"

namespace cli {

namespace fs = std::filesystem;

// --- progress bar ------------------------------------------------------------

ProgressBar::ProgressBar(const Context& ctx)
    : enabled_(!ctx.quiet && ::isatty(STDERR_FILENO) == 1), start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() { clear(); }

geom::ProgressFn ProgressBar::callback(const std::string& label) {
  if (!enabled_) return {};
  return [this, label](const geom::ProgressInfo& info) {
    draw(label.empty() ? std::string(info.phase) : label + ": " + std::string(info.phase), info.fraction);
    return true;
  };
}

void ProgressBar::draw(const std::string& phase, double fraction) {
  if (!enabled_) return;
  constexpr int kWidth = 24;
  fraction = std::clamp(fraction, 0.0, 1.0);
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(kWidth - filled), '-');
  std::string line = fmt::format("\r[{}] {:3.0f}%  {:<28} {:6.1f} s", bar, 100.0 * fraction, phase, seconds_since(start_));
  std::fputs(line.c_str(), stderr);
  std::fputs("\x1b[K", stderr);  // erase the rest of a longer previous line
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::clear() {
  if (!enabled_ || !drawn_) return;
  std::fputs("\r\x1b[K", stderr);
  std::fflush(stderr);
  drawn_ = false;
}

// --- Ctrl-C ------------------------------------------------------------------

namespace {
std::atomic<bool>* g_interrupt_flag = nullptr;
const geom::CancelToken* g_token = nullptr;
struct sigaction g_previous;

extern "C" void on_sigint(int) {
  if (g_token) g_token->cancel();  // a relaxed store to a lock-free atomic
  // A second Ctrl-C kills the process the usual way.
  std::signal(SIGINT, SIG_DFL);
}
}  // namespace

InterruptScope::InterruptScope() {
  g_token = &token_;
  (void)g_interrupt_flag;
  struct sigaction sa{};
  sa.sa_handler = on_sigint;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, &g_previous);
}

InterruptScope::~InterruptScope() {
  sigaction(SIGINT, &g_previous, nullptr);
  g_token = nullptr;
}

// --- output checks ---------------------------------------------------------------

void check_output_path(const std::string& path) {
  if (path.empty()) throw geom::Error(geom::ErrorCode::Io, "output path is empty");
  const fs::path p(path);
  fs::path dir = p.parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!fs::exists(dir, ec))
    throw geom::Error(geom::ErrorCode::Io,
                      fmt::format("cannot write '{}': the folder '{}' does not exist", path, dir.string()));
  if (!fs::is_directory(dir, ec))
    throw geom::Error(geom::ErrorCode::Io,
                      fmt::format("cannot write '{}': '{}' is not a folder", path, dir.string()));
  if (fs::is_directory(p, ec))
    throw geom::Error(geom::ErrorCode::Io, fmt::format("cannot write '{}': it is a folder", path));
  // Probe with a real file: permission bits do not tell the whole story
  // (read-only file systems, root, ACLs).
  std::random_device rd;
  const fs::path probe = dir / fmt::format(".geom-write-probe-{:08x}", rd());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0)
    throw geom::Error(geom::ErrorCode::Io, fmt::format("cannot write '{}': the folder '{}' is not writable ({})", path,
                                                       dir.string(), std::strerror(errno)));
  ::close(fd);
  fs::remove(probe, ec);
  if (fs::exists(p, ec) && ::access(p.c_str(), W_OK) != 0)
    throw geom::Error(geom::ErrorCode::Io,
                      fmt::format("cannot write '{}': the file is not writable ({})", path, std::strerror(errno)));
}

namespace {
// The same file under two names (both existing: by device and inode; else by
// their normalized absolute paths).
bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (fs::equivalent(a, b, ec) && !ec) return true;
  const fs::path ca = fs::weakly_canonical(fs::absolute(a, ec), ec);
  if (ec) return false;
  const fs::path cb = fs::weakly_canonical(fs::absolute(b, ec), ec);
  return !ec && ca == cb;
}
}  // namespace

void check_output_paths(const std::vector<NamedPath>& outputs, const std::vector<NamedPath>& inputs) {
  for (const auto& o : outputs) check_output_path(o.path);
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    for (const auto& in : inputs)
      if (!in.path.empty() && same_file(outputs[i].path, in.path))
        throw geom::Error(geom::ErrorCode::InvalidArgument,
                          fmt::format("{} '{}' is {} ('{}'): writing it would replace the input; nothing was written",
                                      outputs[i].role, outputs[i].path, in.role, in.path));
    for (std::size_t k = 0; k < i; ++k)
      if (same_file(outputs[i].path, outputs[k].path))
        throw geom::Error(geom::ErrorCode::InvalidArgument,
                          fmt::format("{} '{}' is the same file as {} '{}': one would replace the other; nothing "
                                      "was written",
                                      outputs[i].role, outputs[i].path, outputs[k].role, outputs[k].path));
  }
}

std::uint64_t physical_memory() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long size = ::sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || size <= 0) return 0;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(size);
}

std::string human_bytes(double bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024.0 && u < 6) {
    bytes /= 1024.0;
    ++u;
  }
  return u == 0 ? fmt::format("{:.0f} B", bytes) : fmt::format("{:.1f} {}", bytes, units[u]);
}

std::string lower_extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  if (!e.empty()) e = e.substr(1);
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

std::string output_with_name(const std::string& path, const std::string& name) {
  const fs::path p(path);
  const std::string stem = p.stem().string(), ext = p.extension().string();
  return (p.parent_path() / (stem + "-" + name + ext)).string();
}

void add_common_flags(CLI::App* sub, Context& ctx) {
  sub->add_flag("-q,--quiet", ctx.quiet, "No progress bar and no summary line");
  sub->add_flag("--json", ctx.json, "Print a machine-readable JSON report on stdout");
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string parse_bounds(const std::string& text, geom::Box3& out) {
  std::vector<double> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      std::size_t used = 0;
      const double d = std::stod(item, &used);
      while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
      if (used != item.size() || !std::isfinite(d)) return "--bounds: '" + item + "' is not a number";
      v.push_back(d);
    } catch (const std::exception&) {
      return "--bounds: '" + item + "' is not a number";
    }
  }
  if (v.size() != 6) return fmt::format("--bounds: expected 6 numbers x0,y0,z0,x1,y1,z1, got {}", v.size());
  for (int k = 0; k < 3; ++k)
    if (!(v[static_cast<std::size_t>(k)] < v[static_cast<std::size_t>(k) + 3]))
      return fmt::format("--bounds: min must be below max on axis {} (got {} >= {})", "xyz"[k],
                         v[static_cast<std::size_t>(k)], v[static_cast<std::size_t>(k) + 3]);
  out = geom::Box3({v[0], v[1], v[2]}, {v[3], v[4], v[5]});
  return "";
}

// --- reports ----------------------------------------------------------------------

nlohmann::json mesh_json(const geom::Mesh& mesh, const geom::MeshReport& r) {
  geom::Box3 b;
  for (const auto& p : mesh.positions) b.expand(p);
  nlohmann::json j;
  j["vertices"] = r.num_vertices;
  j["triangles"] = r.num_triangles;
  j["edges"] = r.num_edges;
  j["bounds"] = b.is_empty() ? nlohmann::json(nullptr)
                             : nlohmann::json::array({b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z});
  j["area"] = r.area;
  j["volume"] = r.volume;
  j["components"] = r.components;
  j["genus"] = r.genus;
  j["euler_characteristic"] = r.euler_characteristic;
  j["closed"] = r.closed;
  j["manifold"] = r.edge_manifold && r.vertex_manifold;
  j["oriented"] = r.oriented;
  j["outward"] = r.outward;
  j["boundary_edges"] = r.num_boundary_edges;
  j["non_manifold_edges"] = r.num_non_manifold_edges;
  j["non_manifold_vertices"] = r.non_manifold_vertices.size();
  j["misoriented_edges"] = r.num_misoriented_edges;
  j["degenerate_triangles"] = r.degenerate_triangles.size();
  j["duplicate_triangles"] = r.duplicate_triangles.size();
  if (r.self_intersections_checked) j["intersecting_pairs"] = r.num_intersecting_pairs;
  return j;
}

std::string shape_words(const geom::MeshReport& r) {
  std::string s = r.closed ? "closed" : fmt::format("open ({} boundary edges)", r.num_boundary_edges);
  s += r.edge_manifold && r.vertex_manifold ? ", manifold" : ", non-manifold";
  if (!r.oriented) s += ", not oriented";
  return s;
}

}  // namespace cli
