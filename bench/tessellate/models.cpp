// Tessellation benchmark driver: meshes one model at one resolution with a
// given number of threads and prints one JSON line (time, triangles, peak
// memory). Run by bench_tessellate.py, one process per measurement so that
// the peak resident memory is that of this job alone.
//   bench_tessellate_models MODEL RESOLUTION THREADS
// MODEL: sphere | part | gyroid | spheres50
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <string>
#include <vector>

#include <geom/implicit/implicit.hpp>
#include <geom/mesh/mesh_ops.hpp>
#include <geom/tessellate/tessellate.hpp>

using namespace geom;

static Solid model(const std::string& name, Box3& bounds) {
  if (name == "sphere") {
    bounds = Box3(vec3(-1.5), vec3(1.5));
    return sphere(1.0);
  }
  if (name == "part") {
    bounds = Box3(vec3(-1.5), vec3(1.5));
    return (box(vec3(2.0)) - sphere(1.3)) | cylinder(0.4, 3.0);
  }
  if (name == "gyroid") {
    bounds = Box3(vec3(-3.1), vec3(3.1));
    return gyroid(2.0, 0.3) & sphere(3.0);
  }
  if (name == "spheres50") {
    bounds = Box3(vec3(-1.5), vec3(1.5));
    // A 64-bit LCG, reproduced in bench_tessellate.py.
    std::uint64_t state = 50;
    const auto u = [&] {
      state = state * 6364136223846793005ull + 1442695040888963407ull;
      return static_cast<double>(state >> 11) / 9007199254740992.0;
    };
    std::vector<Solid> s;
    for (int i = 0; i < 50; ++i) {
      const double cx = u() * 2 - 1, cy = u() * 2 - 1, cz = u() * 2 - 1;
      s.push_back(sphere(0.1 + 0.3 * u(), vec3(cx, cy, cz)));
    }
    return unite(s);
  }
  std::fprintf(stderr, "unknown model %s\n", name.c_str());
  std::exit(2);
}

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s MODEL RESOLUTION THREADS\n", argv[0]);
    return 2;
  }
  Box3 bounds;
  const Solid s = model(argv[1], bounds);
  TessellateSettings set;
  set.bounds = bounds;
  set.resolution = std::atoi(argv[2]);
  set.threads = std::atoi(argv[3]);
  TessellateStats st;
  const auto t0 = std::chrono::steady_clock::now();
  const Mesh m = tessellate(s, set, &st);
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Peak RSS of this process: VmHWM (per address space, so it starts anew
  // at exec). ru_maxrss is kept across exec on Linux: run from a Python
  // process that had grown (the dense-grid comparisons), every driver run
  // reported the parent's peak.
  double peak_kb = -1.0;
  if (std::FILE* f = std::fopen("/proc/self/status", "r")) {
    char line[256];
    while (std::fgets(line, sizeof line, f))
      if (std::sscanf(line, "VmHWM: %lf kB", &peak_kb) == 1) break;
    std::fclose(f);
  }
  if (peak_kb < 0.0) {
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    peak_kb = static_cast<double>(ru.ru_maxrss);
  }
  std::printf(
      "{\"model\": \"%s\", \"resolution\": %d, \"threads\": %d, \"seconds\": %.4f, "
      "\"triangles\": %zu, \"vertices\": %zu, \"volume\": %.9g, \"peak_rss_mb\": %.1f, "
      "\"bricks\": %zu, \"surface_cells\": %zu, \"corner_evaluations\": %zu, "
      "\"time_octree\": %.4f, \"time_cells\": %.4f, \"time_merge\": %.4f}\n",
      argv[1], set.resolution, set.threads, t, m.num_triangles(), m.num_vertices(),
      signed_volume(m), peak_kb / 1024.0, st.bricks, st.surface_cells, st.corner_evaluations,
      st.time_octree, st.time_cells, st.time_merge);
  return 0;
}
