// Render benchmark: 800x600 previews with 4x4 supersampling (Lanczos-3) of
// a 1M-triangle mesh (rasterizer) and of a compiled CSG part (ray caster).
// Prints one table row per case: median of the runs, and the phase times of
// the last run. Usage: bench_render_bench_render [runs] [--phases]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include <geom/implicit/solid.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/render/render.hpp>
#include <geom/render/render_solid.hpp>

namespace {

// Bumpy torus, nu x nv quads = 2 nu nv triangles.
geom::Mesh torus(int nu, int nv) {
  geom::Mesh m;
  const double R = 1.0, r = 0.35, pi = std::numbers::pi;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * pi * i / nu, v = 2 * pi * j / nv;
      const double rr = r * (1 + 0.08 * std::sin(7 * u) * std::sin(5 * v));
      m.positions.push_back({(R + rr * std::cos(v)) * std::cos(u), (R + rr * std::cos(v)) * std::sin(u), rr * std::sin(v)});
    }
  auto at = [&](int i, int j) { return static_cast<geom::index_t>((i % nu) * nv + (j % nv)); };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

// The part of the Python example in STYLE.md with four more holes and a
// torus: sharp (union) or blended (smooth union, radius 0.05).
geom::Solid csg_part(bool blend) {
  using namespace geom;
  Solid part = (box(vec3(2, 2, 1)) | sphere(0.8, vec3(0, 0, 0.5))) - cylinder(0.3, 3);
  for (int i = 0; i < 4; ++i) {
    const double a = i * std::numbers::pi / 2 + std::numbers::pi / 4;
    part = part - cylinder(0.15, 3).translate(vec3(0.7 * std::cos(a), 0.7 * std::sin(a), 0));
  }
  const Solid ring = geom::torus(0.9, 0.08).translate(vec3(0, 0, 0.5));
  return blend ? smooth_union(part, ring, 0.05) : (part | ring);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class F>
void run(const char* name, const char* size, int runs, bool phases, F&& render) {
  std::vector<double> times;
  std::string phase_log;
  for (int r = 0; r < runs; ++r) {
    std::string log;
    std::string last;
    double last_t = 0.0;
    geom::ProgressFn progress = [&](const geom::ProgressInfo& info) {
      if (std::string(info.phase) != last) {
        if (!last.empty()) log += "  " + last + " " + std::to_string(info.elapsed - last_t).substr(0, 5);
        last = std::string(info.phase);
        last_t = info.elapsed;
      }
      return true;
    };
    const auto t0 = std::chrono::steady_clock::now();
    render(progress);
    times.push_back(seconds_since(t0));
    if (!last.empty()) log += "  " + last + " " + std::to_string(seconds_since(t0) - last_t).substr(0, 5);
    phase_log = log;
  }
  std::sort(times.begin(), times.end());
  std::printf("| %-34s | %-22s | %8.3f |\n", name, size, times[times.size() / 2]);
  if (phases) std::printf("    phases (s):%s\n", phase_log.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  const bool phases = argc > 2 && std::strcmp(argv[2], "--phases") == 0;
  geom::RenderSettings s;  // 800 x 600, 4 x 4 samples, Lanczos-3
  const geom::Mesh mesh = torus(1000, 500);
  std::printf("| case                               | input                  | median s |\n");
  std::printf("|------------------------------------|------------------------|----------|\n");
  run("rasterize mesh, 800x600, 4x4, lanczos3", "1,000,000 triangles", runs, phases, [&](const geom::ProgressFn& p) {
    geom::RenderSettings t = s;
    t.progress = p;
    (void)geom::render(mesh, t);
  });
  run("  + wireframe + ground shadow", "1,000,000 triangles", runs, phases, [&](const geom::ProgressFn& p) {
    geom::RenderSettings t = s;
    t.progress = p;
    t.wireframe = true;
    t.ground_shadow = true;
    (void)geom::render(mesh, t);
  });
  for (bool blend : {false, true}) {
    const geom::Solid part = csg_part(blend);
    const char* input = blend ? "8 primitives, smooth union" : "8 primitives, sharp CSG";
    run("ray cast CSG part, adaptive", input, runs, phases, [&](const geom::ProgressFn& p) {
      geom::RenderSettings t = s;
      t.progress = p;
      (void)geom::render(part, t);
    });
    run("ray cast CSG part, all 16 rays/pixel", input, std::max(1, runs / 3), phases,
        [&](const geom::ProgressFn& p) {
          geom::RenderSettings t = s;
          t.progress = p;
          t.adaptive = false;
          (void)geom::render(part, t);
        });
  }
  return 0;
}
