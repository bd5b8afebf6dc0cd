// The mesh rasterizer: project, clip against the near plane, bin triangles
// into tiles, z-buffer at sample resolution, shade once per pixel and
// visible triangle, overdraw edges, reconstruct.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <geom/core/error.hpp>
#include <geom/render/render.hpp>

#include "render/render_impl.hpp"

namespace geom {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr int kTile = 16;  // pixels

// A projected triangle in sample-grid units (x right, y down) with its
// depth key per vertex (smaller is nearer, affine in screen space).
struct ScreenTri {
  std::array<double, 3> x, y, z;
  std::uint32_t id;         // triangle of the mesh
  std::uint8_t edge_mask;   // bit i: edge (i, i+1) is an edge of the mesh triangle
};

// Edge function evaluated with the endpoints in a canonical (lexicographic)
// order, so that the two triangles sharing an edge compute bit-identical
// values of opposite sign: a sample on the edge belongs to exactly one.
struct Edge {
  double ax, ay, dx, dy;  // canonical start and direction
  double sign;            // +1 or -1: makes the interior positive
  [[nodiscard]] double raw(double px, double py) const noexcept {
    return dx * (py - ay) - dy * (px - ax);
  }
};

struct Setup {
  std::array<Edge, 3> e;  // e[i] is the edge opposite vertex i
  double inv_area;
  std::array<double, 3> z;
  int x0, y0, x1, y1;     // sample bounding box (inclusive)
};

// Returns false for a degenerate triangle.
bool setup(const ScreenTri& t, Setup& s, long long sw, long long sh) {
  const double area = (t.x[1] - t.x[0]) * (t.y[2] - t.y[0]) - (t.y[1] - t.y[0]) * (t.x[2] - t.x[0]);
  if (!(std::fabs(area) > 0.0) || !std::isfinite(area)) return false;
  const double orient = area > 0.0 ? 1.0 : -1.0;
  for (int i = 0; i < 3; ++i) {
    int a = (i + 1) % 3, b = (i + 2) % 3;  // edge opposite vertex i, traversed a -> b
    double flip = 1.0;
    if (t.x[b] < t.x[a] || (t.x[b] == t.x[a] && t.y[b] < t.y[a])) {
      std::swap(a, b);
      flip = -1.0;
    }
    Edge& e = s.e[static_cast<std::size_t>(i)];
    e.ax = t.x[a];
    e.ay = t.y[a];
    e.dx = t.x[b] - t.x[a];
    e.dy = t.y[b] - t.y[a];
    // raw() is the cross product (b - a) × (p - a): positive to the left of
    // a -> b, which is the interior when the triangle is counter-clockwise.
    e.sign = orient * flip;
  }
  s.inv_area = 1.0 / std::fabs(area);
  s.z = t.z;
  const double minx = std::min({t.x[0], t.x[1], t.x[2]}), maxx = std::max({t.x[0], t.x[1], t.x[2]});
  const double miny = std::min({t.y[0], t.y[1], t.y[2]}), maxy = std::max({t.y[0], t.y[1], t.y[2]});
  // Sample sx lies in [sx, sx + 1): it can be inside when sx in [minx - 1, maxx].
  const double lx = std::max(std::floor(minx) - 1.0, 0.0), hx = std::min(std::floor(maxx), static_cast<double>(sw - 1));
  const double ly = std::max(std::floor(miny) - 1.0, 0.0), hy = std::min(std::floor(maxy), static_cast<double>(sh - 1));
  if (lx > hx || ly > hy) return false;
  s.x0 = static_cast<int>(lx);
  s.x1 = static_cast<int>(hx);
  s.y0 = static_cast<int>(ly);
  s.y1 = static_cast<int>(hy);
  return true;
}

struct Projected {
  std::vector<double> x, y, z;     // sample-grid units and depth key
  std::vector<double> depth;       // along the view direction
};

class Rasterizer {
 public:
  Rasterizer(const Mesh& mesh, const Camera& camera, const RenderSettings& s)
      : mesh_(mesh), cam_(camera), s_(s), k_(s.samples.k),
        sw_(static_cast<long long>(s.width) * s.samples.k),
        sh_(static_cast<long long>(s.height) * s.samples.k),
        persp_(camera.projection() == Projection::Perspective),
        ctx_(detail::make_shade_context(s, camera, detail::bounds_of(mesh))),
        grid_(s.width, s.height, kTile) {}

  Image run() {
    ProgressReporter progress(s_.progress, s_.cancel);
    progress.phase("project", 0.0, 0.1);
    project();
    vertex_normals();
    progress.check();
    progress.phase("bin", 0.1, 0.2);
    clip_and_bin();
    if (ctx_.ground) {
      progress.phase("ground shadow", 0.2, 0.3);
      build_shadow_mask();
    }
    progress.phase("rasterize", 0.3, 0.95);
    samples_.assign(static_cast<std::size_t>(sw_ * sh_ * 4), 0.0f);
    detail::parallel_tiles(grid_, progress, [&](int t) { tile(t); });
    progress.phase("filter", 0.95, 1.0);
    Image img = reconstruct(samples_, s_.width, s_.height, s_.samples, s_.filter,
                            s_.transparent_background ? 4 : 3);
    progress.finish();
    return img;
  }

 private:
  // ---- projection -------------------------------------------------------
  void project() {
    const std::size_t n = mesh_.positions.size();
    p_.x.resize(n);
    p_.y.resize(n);
    p_.z.resize(n);
    p_.depth.resize(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const vec3 q = cam_.project(mesh_.positions[i], s_.width, s_.height);
        p_.x[i] = q.x * k_;
        p_.y[i] = q.y * k_;
        p_.depth[i] = q.z;
        p_.z[i] = key(q.z);
      }
    });
  }

  [[nodiscard]] double key(double depth) const noexcept { return persp_ ? -1.0 / depth : depth; }

  void vertex_normals() {
    if (s_.shading == Shading::Flat) return;
    if (mesh_.has_normals()) {
      normals_ = mesh_.normals;
      return;
    }
    // Area-weighted vertex normals, accumulated in triangle order (serial:
    // deterministic, and a few milliseconds per million triangles).
    normals_.assign(mesh_.positions.size(), vec3(0.0));
    for (const auto& t : mesh_.triangles) {
      const vec3& a = mesh_.positions[t[0]];
      const vec3 n = glm::cross(mesh_.positions[t[1]] - a, mesh_.positions[t[2]] - a);
      for (index_t v : t) normals_[v] += n;
    }
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, normals_.size(), 4096), [&](const auto& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        const double l = glm::length(normals_[i]);
        normals_[i] = l > 0.0 ? normals_[i] / l : vec3(0, 0, 1);
      }
    });
  }

  // ---- clipping and binning ----------------------------------------------
  [[nodiscard]] ScreenTri screen_tri(std::size_t t) const {
    const auto& tri = mesh_.triangles[t];
    ScreenTri s{};
    for (int i = 0; i < 3; ++i) {
      const index_t v = tri[static_cast<std::size_t>(i)];
      s.x[static_cast<std::size_t>(i)] = p_.x[v];
      s.y[static_cast<std::size_t>(i)] = p_.y[v];
      s.z[static_cast<std::size_t>(i)] = p_.z[v];
    }
    s.id = static_cast<std::uint32_t>(t);
    s.edge_mask = 7;
    return s;
  }

  [[nodiscard]] bool front_facing(const ScreenTri& s) const noexcept {
    // Counter-clockwise in the world (seen from the camera, y up) is
    // clockwise in y-down screen space: negative signed area.
    const double area = (s.x[1] - s.x[0]) * (s.y[2] - s.y[0]) - (s.y[1] - s.y[0]) * (s.x[2] - s.x[0]);
    return area < 0.0;
  }

  // Cuts triangle t by the near plane and appends the visible part (one or
  // two screen triangles) to clipped_.
  void clip(std::size_t t) {
    const auto& tri = mesh_.triangles[t];
    const double near = cam_.near();
    struct V {
      vec3 p;
      bool original;  // a vertex of the mesh triangle (not a cut point)
    };
    std::array<V, 4> poly{};
    std::array<bool, 4> from_edge{};  // polygon edge (j, j+1) lies on a mesh edge
    int n = 0;
    for (int i = 0; i < 3; ++i) {
      const index_t a = tri[static_cast<std::size_t>(i)], b = tri[static_cast<std::size_t>((i + 1) % 3)];
      const bool in_a = p_.depth[a] >= near, in_b = p_.depth[b] >= near;
      if (in_a) {
        poly[static_cast<std::size_t>(n)] = {mesh_.positions[a], true};
        // a -> b, or a -> the cut point on edge ab: along the mesh edge.
        from_edge[static_cast<std::size_t>(n)] = true;
        ++n;
      }
      if (in_a != in_b) {
        // Cut point computed from the endpoints in index order so that the
        // neighbour sharing this edge gets the very same point.
        const index_t lo = std::min(a, b), hi = std::max(a, b);
        const double u = (near - p_.depth[lo]) / (p_.depth[hi] - p_.depth[lo]);
        const vec3 q = mesh_.positions[lo] + u * (mesh_.positions[hi] - mesh_.positions[lo]);
        poly[static_cast<std::size_t>(n)] = {q, false};
        // Leaving the visible side, the next polygon edge runs along the near plane.
        from_edge[static_cast<std::size_t>(n)] = !in_a;
        ++n;
      }
    }
    if (n < 3) return;
    std::array<double, 4> x{}, y{}, z{};
    for (int i = 0; i < n; ++i) {
      const vec3 q = cam_.project(poly[static_cast<std::size_t>(i)].p, s_.width, s_.height);
      x[static_cast<std::size_t>(i)] = q.x * k_;
      y[static_cast<std::size_t>(i)] = q.y * k_;
      z[static_cast<std::size_t>(i)] = key(std::max(q.z, near));
    }
    for (int f = 1; f + 1 < n; ++f) {
      ScreenTri s{};
      const std::array<int, 3> idx{0, f, f + 1};
      for (int i = 0; i < 3; ++i) {
        s.x[static_cast<std::size_t>(i)] = x[static_cast<std::size_t>(idx[static_cast<std::size_t>(i)])];
        s.y[static_cast<std::size_t>(i)] = y[static_cast<std::size_t>(idx[static_cast<std::size_t>(i)])];
        s.z[static_cast<std::size_t>(i)] = z[static_cast<std::size_t>(idx[static_cast<std::size_t>(i)])];
      }
      s.id = static_cast<std::uint32_t>(t);
      // Fan edges: (0, f) is a polygon edge only for f = 1, (f, f+1) always,
      // (f+1, 0) only for the last triangle.
      std::uint8_t mask = 0;
      if (f == 1 && from_edge[0]) mask |= 1;
      if (from_edge[static_cast<std::size_t>(f)]) mask |= 2;
      if (f + 2 == n && from_edge[static_cast<std::size_t>(n - 1)]) mask |= 4;
      s.edge_mask = mask;
      if (s_.cull_back_faces && !front_facing(s)) continue;
      clipped_.push_back(s);
    }
  }

  // Screen triangle `i` of the bins: mesh triangle i, or clipped_[i - m].
  [[nodiscard]] ScreenTri get(std::uint32_t i) const {
    const std::size_t m = mesh_.triangles.size();
    return i < m ? screen_tri(i) : clipped_[i - m];
  }

  void clip_and_bin() {
    const std::size_t m = mesh_.triangles.size();
    const double near = cam_.near();
    // Serial: triangles crossing the near plane are rare, and their order
    // in clipped_ must not depend on threads.
    std::vector<std::uint8_t> skip(m, 0);
    for (std::size_t t = 0; t < m; ++t) {
      const auto& tri = mesh_.triangles[t];
      const int behind = (p_.depth[tri[0]] < near) + (p_.depth[tri[1]] < near) + (p_.depth[tri[2]] < near);
      if (behind > 0) {
        skip[t] = 1;
        if (behind < 3) clip(t);
      }
    }
    const std::size_t total = m + clipped_.size();
    // Tile rectangle of each screen triangle (empty: x0 > x1).
    struct Rect {
      std::int32_t x0, y0, x1, y1;
    };
    std::vector<Rect> rect(total);
    const long long tile_samples = static_cast<long long>(kTile) * k_;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, total, 8192), [&](const auto& r) {
      for (std::size_t i = r.begin(); i < r.end(); ++i) {
        rect[i] = {1, 1, 0, 0};
        if (i < m && skip[i]) continue;
        const ScreenTri st = get(static_cast<std::uint32_t>(i));
        if (i < m && s_.cull_back_faces && !front_facing(st)) continue;
        Setup su;
        if (!setup(st, su, sw_, sh_)) continue;
        rect[i] = {static_cast<std::int32_t>(su.x0 / tile_samples), static_cast<std::int32_t>(su.y0 / tile_samples),
                   static_cast<std::int32_t>(su.x1 / tile_samples), static_cast<std::int32_t>(su.y1 / tile_samples)};
      }
    });
    // Counting sort into per-tile lists, in triangle order within a tile.
    const int tiles = grid_.count();
    const std::size_t chunks = std::max<std::size_t>(1, std::min<std::size_t>(64, total / 4096 + 1));
    const std::size_t per = (total + chunks - 1) / chunks;
    std::vector<std::uint32_t> counts(chunks * static_cast<std::size_t>(tiles), 0);
    auto for_tiles = [&](const Rect& r, auto&& fn) {
      for (int ty = r.y0; ty <= r.y1; ++ty)
        for (int tx = r.x0; tx <= r.x1; ++tx) fn(ty * grid_.nx + tx);
    };
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      std::uint32_t* cnt = counts.data() + c * static_cast<std::size_t>(tiles);
      for (std::size_t i = c * per; i < std::min(total, (c + 1) * per); ++i)
        for_tiles(rect[i], [&](int t) { ++cnt[t]; });
    });
    bin_start_.assign(static_cast<std::size_t>(tiles) + 1, 0);
    std::vector<std::size_t> offset(chunks * static_cast<std::size_t>(tiles));
    std::size_t run = 0;
    for (int t = 0; t < tiles; ++t) {
      bin_start_[static_cast<std::size_t>(t)] = run;
      for (std::size_t c = 0; c < chunks; ++c) {
        offset[c * static_cast<std::size_t>(tiles) + static_cast<std::size_t>(t)] = run;
        run += counts[c * static_cast<std::size_t>(tiles) + static_cast<std::size_t>(t)];
      }
    }
    bin_start_[static_cast<std::size_t>(tiles)] = run;
    bins_.resize(run);
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      std::size_t* off = offset.data() + c * static_cast<std::size_t>(tiles);
      for (std::size_t i = c * per; i < std::min(total, (c + 1) * per); ++i)
        for_tiles(rect[i], [&](int t) { bins_[off[t]++] = static_cast<std::uint32_t>(i); });
    });
  }

  // ---- ground shadow ------------------------------------------------------
  // Planar projected shadow: every triangle is projected from the first
  // light onto the ground plane and rasterized into a coverage grid there.
  void build_shadow_mask() {
    const detail::ResolvedLight& light = ctx_.lights.front();
    const double zg = ctx_.ground_z;
    const Box3 b = detail::bounds_of(mesh_);
    const std::size_t n = mesh_.positions.size();
    std::vector<vec2> q(n);
    std::vector<std::uint8_t> ok(n, 1);
    Box3 extent;
    for (std::size_t i = 0; i < n; ++i) {
      const vec3& p = mesh_.positions[i];
      if (light.directional) {
        if (light.v.z < 1e-3) {
          ok[i] = 0;
          continue;
        }
        const vec3 g = p - ((p.z - zg) / light.v.z) * light.v;
        q[i] = {g.x, g.y};
      } else {
        if (light.v.z <= p.z + 1e-12) {
          ok[i] = 0;
          continue;
        }
        const vec3 g = light.v + (p - light.v) * ((light.v.z - zg) / (light.v.z - p.z));
        q[i] = {g.x, g.y};
      }
    }
    // The grid covers the object's footprint grown by its size (further
    // shadows are long slivers that a preview does not need).
    const double r = std::max(b.diagonal(), 1e-12);
    mask_lo_ = {b.min.x - r, b.min.y - r};
    mask_hi_ = {b.max.x + r, b.max.y + r};
    mask_n_ = std::clamp(2 * std::max(s_.width, s_.height), 256, 4096);
    mask_.assign(static_cast<std::size_t>(mask_n_) * static_cast<std::size_t>(mask_n_), 0);
    const double sx = mask_n_ / (mask_hi_.x - mask_lo_.x), sy = mask_n_ / (mask_hi_.y - mask_lo_.y);
    // Rows in parallel: each task owns a band of rows and walks all
    // triangles (with a bounding-box reject), so writes never race.
    const int bands = 16;
    const int rows_per = (mask_n_ + bands - 1) / bands;
    std::vector<std::array<double, 4>> boxes;  // per triangle: x0, x1, y0, y1 in cells
    std::vector<std::uint32_t> tris;
    for (std::size_t t = 0; t < mesh_.triangles.size(); ++t) {
      const auto& tri = mesh_.triangles[t];
      if (!ok[tri[0]] || !ok[tri[1]] || !ok[tri[2]]) continue;
      tris.push_back(static_cast<std::uint32_t>(t));
    }
    tbb::parallel_for(0, bands, [&](int band) {
      const int r0 = band * rows_per, r1 = std::min(mask_n_, r0 + rows_per);
      for (std::uint32_t t : tris) {
        const auto& tri = mesh_.triangles[t];
        std::array<double, 3> x{}, y{};
        for (int i = 0; i < 3; ++i) {
          x[static_cast<std::size_t>(i)] = (q[tri[static_cast<std::size_t>(i)]].x - mask_lo_.x) * sx;
          y[static_cast<std::size_t>(i)] = (q[tri[static_cast<std::size_t>(i)]].y - mask_lo_.y) * sy;
        }
        const double miny = std::min({y[0], y[1], y[2]}), maxy = std::max({y[0], y[1], y[2]});
        const int cy0 = std::max(r0, static_cast<int>(std::floor(miny))), cy1 = std::min(r1 - 1, static_cast<int>(std::floor(maxy)));
        if (cy0 > cy1) continue;
        const double minx = std::min({x[0], x[1], x[2]}), maxx = std::max({x[0], x[1], x[2]});
        const int cx0 = std::max(0, static_cast<int>(std::floor(minx))), cx1 = std::min(mask_n_ - 1, static_cast<int>(std::floor(maxx)));
        if (cx0 > cx1) continue;
        const double area = (x[1] - x[0]) * (y[2] - y[0]) - (y[1] - y[0]) * (x[2] - x[0]);
        if (area == 0.0) continue;
        const double o = area > 0 ? 1.0 : -1.0;
        for (int cy = cy0; cy <= cy1; ++cy)
          for (int cx = cx0; cx <= cx1; ++cx) {
            const double px = cx + 0.5, py = cy + 0.5;
            bool in = true;
            for (int i = 0; i < 3 && in; ++i) {
              const std::size_t a = static_cast<std::size_t>(i), bb = static_cast<std::size_t>((i + 1) % 3);
              in = o * ((x[bb] - x[a]) * (py - y[a]) - (y[bb] - y[a]) * (px - x[a])) >= 0.0;
            }
            if (in) mask_[static_cast<std::size_t>(cy) * static_cast<std::size_t>(mask_n_) + static_cast<std::size_t>(cx)] = 1;
          }
      }
    });
  }

  // Bilinear coverage of the shadow grid at a ground point.
  [[nodiscard]] double shadow_at(const vec3& g) const {
    if (mask_.empty()) return 0.0;
    const double u = (g.x - mask_lo_.x) / (mask_hi_.x - mask_lo_.x) * mask_n_ - 0.5;
    const double v = (g.y - mask_lo_.y) / (mask_hi_.y - mask_lo_.y) * mask_n_ - 0.5;
    const double fu = std::floor(u), fv = std::floor(v);
    const int i = static_cast<int>(fu), j = static_cast<int>(fv);
    auto cell = [&](int a, int b) -> double {
      if (a < 0 || b < 0 || a >= mask_n_ || b >= mask_n_) return 0.0;
      return mask_[static_cast<std::size_t>(b) * static_cast<std::size_t>(mask_n_) + static_cast<std::size_t>(a)];
    };
    const double du = u - fu, dv = v - fv;
    return (1 - du) * (1 - dv) * cell(i, j) + du * (1 - dv) * cell(i + 1, j) +
           (1 - du) * dv * cell(i, j + 1) + du * dv * cell(i + 1, j + 1);
  }

  // ---- one tile --------------------------------------------------------
  void tile(int t) {
    const int tx = t % grid_.nx, ty = t / grid_.nx;
    const int px0 = tx * kTile, py0 = ty * kTile;
    const int px1 = std::min(s_.width, px0 + kTile), py1 = std::min(s_.height, py0 + kTile);
    const int sx0 = px0 * k_, sy0 = py0 * k_, sx1 = px1 * k_, sy1 = py1 * k_;  // [sx0, sx1)
    const int tw = sx1 - sx0, th = sy1 - sy0;
    std::vector<float> depth(static_cast<std::size_t>(tw * th), std::numeric_limits<float>::infinity());
    std::vector<std::uint32_t> id(static_cast<std::size_t>(tw * th), kNone);
    std::vector<double> sxp(static_cast<std::size_t>(tw * th)), syp(static_cast<std::size_t>(tw * th));
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x) {
        const vec2 p = s_.samples.position(sx0 + x, sy0 + y) * static_cast<double>(k_);
        sxp[static_cast<std::size_t>(y * tw + x)] = p.x;
        syp[static_cast<std::size_t>(y * tw + x)] = p.y;
      }
    const std::size_t b0 = bin_start_[static_cast<std::size_t>(t)], b1 = bin_start_[static_cast<std::size_t>(t) + 1];
    for (std::size_t b = b0; b < b1; ++b) {
      const std::uint32_t si = bins_[b];
      Setup su;
      if (!setup(get(si), su, sw_, sh_)) continue;
      const int x0 = std::max(su.x0, sx0), x1 = std::min(su.x1, sx1 - 1);
      const int y0 = std::max(su.y0, sy0), y1 = std::min(su.y1, sy1 - 1);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const std::size_t li = static_cast<std::size_t>((y - sy0) * tw + (x - sx0));
          const double px = sxp[li], py = syp[li];
          double w[3];
          bool in = true;
          for (int i = 0; i < 3 && in; ++i) {
            const Edge& e = su.e[static_cast<std::size_t>(i)];
            const double raw = e.raw(px, py);
            w[i] = e.sign * raw;
            in = w[i] > 0.0 || (w[i] == 0.0 && e.sign > 0.0);
          }
          if (!in) continue;
          const double z = (w[0] * su.z[0] + w[1] * su.z[1] + w[2] * su.z[2]) * su.inv_area;
          const float zf = static_cast<float>(z);
          if (zf < depth[li] || (zf == depth[li] && si < id[li])) {
            depth[li] = zf;
            id[li] = si;
          }
        }
    }
    shade_tile(px0, py0, px1, py1, sx0, sy0, tw, id, sxp, syp);
  }

  // Surface point and normals of mesh triangle `tri` along `ray`.
  void surface(std::uint32_t tri, const Ray& ray, vec3& p, vec3& n) const {
    const auto& t = mesh_.triangles[tri];
    const vec3& a = mesh_.positions[t[0]];
    const vec3 e1 = mesh_.positions[t[1]] - a, e2 = mesh_.positions[t[2]] - a;
    const vec3 ng = glm::cross(e1, e2);
    const double ngl = glm::length(ng);
    const vec3 gn = ngl > 0.0 ? ng / ngl : -ray.direction;
    const double den = glm::dot(ng, ray.direction);
    double tt = std::fabs(den) > 0.0 ? glm::dot(ng, a - ray.origin) / den : 0.0;
    if (!std::isfinite(tt)) tt = 0.0;
    p = ray.at(tt);
    if (s_.shading == Shading::Flat || ngl == 0.0) {
      n = gn;
      return;
    }
    // Barycentrics of p (clamped: the representative point of a pixel may
    // lie a hair outside the triangle).
    const vec3 d = p - a;
    const double d11 = glm::dot(e1, e1), d12 = glm::dot(e1, e2), d22 = glm::dot(e2, e2);
    const double d1 = glm::dot(d, e1), d2 = glm::dot(d, e2);
    const double det = d11 * d22 - d12 * d12;
    double v = (d22 * d1 - d12 * d2) / det, w = (d11 * d2 - d12 * d1) / det;
    v = std::clamp(v, 0.0, 1.0);
    w = std::clamp(w, 0.0, 1.0 - v);
    const double u = 1.0 - v - w;
    vec3 sn = u * normals_[t[0]] + v * normals_[t[1]] + w * normals_[t[2]];
    const double l = glm::length(sn);
    sn = l > 0.0 ? sn / l : gn;
    // Keep the interpolated normal on the viewer's side of the face when
    // the geometric normal is, so that shading never turns black at grazing
    // angles.
    const double side = glm::dot(gn, -ray.direction);
    if (side * glm::dot(sn, -ray.direction) < 0.0) sn = gn;
    n = side < 0.0 ? -sn : sn;
  }

  [[nodiscard]] double edge_distance(std::uint32_t si, double px, double py) const {
    const ScreenTri st = get(si);
    double best = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      if (!(st.edge_mask & (1 << i))) continue;
      const std::size_t a = static_cast<std::size_t>(i), b = static_cast<std::size_t>((i + 1) % 3);
      const double dx = st.x[b] - st.x[a], dy = st.y[b] - st.y[a];
      const double len2 = dx * dx + dy * dy;
      if (len2 == 0.0) continue;
      const double c = dx * (py - st.y[a]) - dy * (px - st.x[a]);
      best = std::min(best, c * c / len2);  // squared distance
    }
    return std::sqrt(best);
  }

  void shade_tile(int px0, int py0, int px1, int py1, int sx0, int sy0, int tw,
                  const std::vector<std::uint32_t>& id, const std::vector<double>& sxp,
                  const std::vector<double>& syp) {
    const std::size_t m = mesh_.triangles.size();
    const double wire_half = 0.5 * s_.wire_width * k_;
    const vec3 wire_lin(srgb_decode(s_.wire_color.x), srgb_decode(s_.wire_color.y), srgb_decode(s_.wire_color.z));
    auto no_shadow = [](std::size_t, const vec3&, const vec3&, const vec3&, double) { return false; };
    auto ground = [&](const vec3& g) { return shadow_at(g); };
    const int kk = k_ * k_;
    const vec4 plain_background = ctx_.transparent ? vec4(0.0) : vec4(ctx_.background, 1.0);
    std::vector<std::uint32_t> groups;  // distinct mesh triangles of a pixel
    std::vector<vec4> group_color;
    for (int py = py0; py < py1; ++py)
      for (int px = px0; px < px1; ++px) {
        groups.clear();
        group_color.clear();
        // Pass 1: one shading point per visible mesh triangle, at the mean of
        // its samples in this pixel.
        for (;;) {
          std::uint32_t tri = kNone;
          double mx = 0.0, my = 0.0;
          int cnt = 0;
          for (int j = 0; j < kk; ++j) {
            const int lx = (px * k_ + j % k_) - sx0, ly = (py * k_ + j / k_) - sy0;
            const std::size_t li = static_cast<std::size_t>(ly * tw + lx);
            if (id[li] == kNone) continue;
            const std::uint32_t mt = id[li] < m ? id[li] : clipped_[id[li] - m].id;
            if (std::find(groups.begin(), groups.end(), mt) != groups.end()) continue;
            if (tri == kNone) tri = mt;
            if (mt != tri) continue;
            mx += sxp[li];
            my += syp[li];
            ++cnt;
          }
          if (tri == kNone) break;
          groups.push_back(tri);
          const Ray ray = cam_.ray(mx / cnt / k_, my / cnt / k_, s_.width, s_.height);
          vec3 p, n;
          surface(tri, ray, p, n);
          const vec3 c = detail::shade(ctx_, p, n, -ray.direction, no_shadow);
          group_color.emplace_back(c, 1.0);
        }
        // Pass 2: write the samples.
        for (int j = 0; j < kk; ++j) {
          const int gx = px * k_ + j % k_, gy = py * k_ + j / k_;
          const std::size_t li = static_cast<std::size_t>((gy - sy0) * tw + (gx - sx0));
          const std::size_t gi = static_cast<std::size_t>(gy) * static_cast<std::size_t>(sw_) + static_cast<std::size_t>(gx);
          const std::uint32_t si = id[li];
          if (si == kNone) {
            if (!ctx_.ground) {  // the background does not depend on the ray
              detail::put_sample(samples_, gi, plain_background);
              continue;
            }
            const Ray ray = cam_.ray(sxp[li] / k_, syp[li] / k_, s_.width, s_.height);
            detail::put_sample(samples_, gi, detail::background(ctx_, ray, ground));
            continue;
          }
          if (s_.wireframe && edge_distance(si, sxp[li], syp[li]) < wire_half) {
            detail::put_sample(samples_, gi, vec4(wire_lin, 1.0));
            continue;
          }
          const std::uint32_t mt = si < m ? si : clipped_[si - m].id;
          const auto it = std::find(groups.begin(), groups.end(), mt);
          detail::put_sample(samples_, gi, group_color[static_cast<std::size_t>(it - groups.begin())]);
        }
      }
  }

  const Mesh& mesh_;
  const Camera& cam_;
  const RenderSettings& s_;
  const int k_;
  const long long sw_, sh_;
  const bool persp_;
  detail::ShadeContext ctx_;
  detail::TileGrid grid_;
  Projected p_;
  std::vector<vec3> normals_;
  std::vector<ScreenTri> clipped_;
  std::vector<std::size_t> bin_start_;
  std::vector<std::uint32_t> bins_;
  std::vector<float> samples_;
  // Ground shadow grid over [mask_lo_, mask_hi_] in x, y.
  std::vector<std::uint8_t> mask_;
  vec2 mask_lo_{0.0}, mask_hi_{1.0};
  int mask_n_ = 0;
};

}  // namespace

Image render(const Mesh& mesh, const Camera& camera, const RenderSettings& settings) {
  settings.validate();
  mesh.validate();
  if (mesh.triangles.size() >= (1u << 31))
    throw Error(ErrorCode::InvalidArgument, "render: the mesh must have fewer than 2^31 triangles (got " +
                                                std::to_string(mesh.triangles.size()) + ")");
  return detail::in_arena(settings.threads, [&] {
    Rasterizer r(mesh, camera, settings);
    return r.run();
  });
}

Image render(const Mesh& mesh, const RenderSettings& settings, View view, Projection projection) {
  settings.validate();
  mesh.validate();
  Box3 b = detail::bounds_of(mesh);
  if (b.is_empty()) b = Box3(vec3(-1.0), vec3(1.0));
  const Camera cam = Camera::framing(b, view, projection,
                                     static_cast<double>(settings.width) / settings.height);
  return render(mesh, cam, settings);
}

}  // namespace geom
