#pragma once
// Meshes and analytic ray targets shared by the render tests.
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <geom/mesh/mesh.hpp>
#include <geom/render/render.hpp>

namespace rtest {

/// Icosphere of radius r at c, subdivided `levels` times, outward CCW
/// triangles, exact sphere normals.
inline geom::Mesh icosphere(double r, const geom::vec3& c, int levels) {
  using geom::vec3;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<vec3> v = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p = glm::normalize(p);
  std::vector<std::array<geom::index_t, 3>> f = {
      {0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},  {4, 9, 5},  {2, 4, 11},  {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<geom::index_t, geom::index_t>, geom::index_t> mid;
    auto midpoint = [&](geom::index_t a, geom::index_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(glm::normalize(v[a] + v[b]));
      const auto i = static_cast<geom::index_t>(v.size() - 1);
      mid.emplace(key, i);
      return i;
    };
    std::vector<std::array<geom::index_t, 3>> g;
    for (const auto& tri : f) {
      const auto a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), d = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, d});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], d, b});
      g.push_back({a, b, d});
    }
    f = std::move(g);
  }
  geom::Mesh m;
  for (const auto& p : v) {
    m.positions.push_back(c + r * p);
    m.normals.push_back(p);
  }
  m.triangles = f;
  return m;
}

/// Axis-aligned quad [x0, x1] × [y0, y1] at height z split into n × n cells
/// of two triangles, facing +z.
inline geom::Mesh grid_quad(double x0, double x1, double y0, double y1, double z, int n) {
  geom::Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.positions.push_back({x0 + (x1 - x0) * i / n, y0 + (y1 - y0) * j / n, z});
  auto at = [&](int i, int j) { return static_cast<geom::index_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return m;
}

/// Hit function factory of the sphere |p - c| = r.
inline geom::HitFunctionFactory sphere_hits(geom::vec3 c, double r) {
  return [c, r](const geom::Box3&) {
    return geom::HitFunction([c, r](const geom::Ray& ray, double t0, double t1, geom::SurfaceHit& h) {
      const geom::vec3 o = ray.origin - c;
      const double b = glm::dot(o, ray.direction);
      const double q = glm::dot(o, o) - r * r;
      const double disc = b * b - q;
      if (disc < 0.0) return false;
      const double s = std::sqrt(disc);
      for (double t : {-b - s, -b + s})
        if (t >= t0 && t <= t1) {
          h.t = t;
          h.normal = glm::normalize(ray.at(t) - c);
          return true;
        }
      return false;
    });
  };
}

/// Union of several spheres as a hit function.
inline geom::HitFunctionFactory spheres_hits(std::vector<std::pair<geom::vec3, double>> spheres) {
  return [spheres](const geom::Box3&) {
    return geom::HitFunction([spheres](const geom::Ray& ray, double t0, double t1, geom::SurfaceHit& h) {
      bool any = false;
      for (const auto& [c, r] : spheres) {
        geom::SurfaceHit one;
        if (sphere_hits(c, r)(geom::Box3())(ray, t0, t1, one) && (!any || one.t < h.t)) {
          h = one;
          any = true;
        }
      }
      return any;
    });
  };
}

/// Sum of a channel over the image.
inline double channel_sum(const geom::Image& img, int c) {
  double s = 0.0;
  const auto d = img.data();
  for (std::size_t i = static_cast<std::size_t>(c); i < d.size(); i += static_cast<std::size_t>(img.channels()))
    s += d[i];
  return s;
}

}  // namespace rtest
