// Triangulation of polygon-mesh faces (ear clipping in the face's Newell
// plane); the CGAL polygon-with-holes triangulation is in triangulate_cgal.cpp.
#include <geom/mesh/triangulate.hpp>

#include <cmath>

#include <geom/core/error.hpp>

#include "io_impl.hpp"

namespace geom {

namespace detail {

vec3 newell_normal(const vec3* const* pts, std::size_t k) {
  vec3 n(0.0);
  for (std::size_t i = 0; i < k; ++i) {
    const vec3& a = *pts[i];
    const vec3& b = *pts[(i + 1) % k];
    n.x += (a.y - b.y) * (a.z + b.z);
    n.y += (a.z - b.z) * (a.x + b.x);
    n.z += (a.x - b.x) * (a.y + b.y);
  }
  return n;
}

namespace {

double cross2(const vec2& o, const vec2& a, const vec2& b) {
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

}  // namespace

// Ear clipping of a simple polygon given in 2D (counter-clockwise after the
// projection chosen by the caller). Appends local corner triples to out.
void ear_clip(const std::vector<vec2>& p, std::vector<std::array<std::size_t, 3>>& out) {
  const std::size_t k = p.size();
  std::vector<std::size_t> idx(k);
  for (std::size_t i = 0; i < k; ++i) idx[i] = i;
  double area = 0.0;
  for (std::size_t i = 0; i < k; ++i) area += cross2(vec2(0.0), p[i], p[(i + 1) % k]);
  if (area < 0.0) {
    // Clockwise in the projection: clip the reversed polygon and flip back.
    std::vector<vec2> r(p.rbegin(), p.rend());
    std::vector<std::array<std::size_t, 3>> tmp;
    ear_clip(r, tmp);
    for (auto t : tmp) out.push_back({k - 1 - t[0], k - 1 - t[2], k - 1 - t[1]});
    return;
  }
  std::size_t guard = 0;
  while (idx.size() > 3 && guard < 2 * k * k) {
    bool clipped = false;
    const std::size_t m = idx.size();
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t a = idx[(i + m - 1) % m], b = idx[i], c = idx[(i + 1) % m];
      if (cross2(p[a], p[b], p[c]) <= 0.0) continue;  // reflex or flat
      bool inside = false;
      for (std::size_t j = 0; j < m && !inside; ++j) {
        const std::size_t q = idx[j];
        if (q == a || q == b || q == c) continue;
        inside = cross2(p[a], p[b], p[q]) >= 0.0 && cross2(p[b], p[c], p[q]) >= 0.0 &&
                 cross2(p[c], p[a], p[q]) >= 0.0;
      }
      if (inside) continue;
      out.push_back({a, b, c});
      idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(i));
      clipped = true;
      break;
    }
    ++guard;
    if (!clipped) break;
  }
  // Degenerate leftovers (collinear runs): close with a fan.
  for (std::size_t i = 1; i + 1 < idx.size(); ++i) out.push_back({idx[0], idx[i], idx[i + 1]});
}

}  // namespace detail

Mesh triangulate(const PolygonMesh& mesh) {
  mesh.validate();
  return detail::triangulate_valid(PolygonMesh(mesh));
}

namespace detail {

// The readers' path: the polygon mesh is valid by construction and its
// buffers move into the result.
Mesh triangulate_valid(PolygonMesh&& mesh) {
  Mesh out;
  out.positions = std::move(mesh.positions);
  out.normals = std::move(mesh.normals);
  out.uvs = std::move(mesh.uvs);
  out.triangles.reserve(mesh.face_indices.size() - 2 * mesh.face_sizes.size());
  std::size_t o = 0;
  std::vector<const vec3*> pts;
  std::vector<vec2> proj;
  std::vector<std::array<std::size_t, 3>> local;
  const auto& P = out.positions;
  for (const index_t k : mesh.face_sizes) {
    const index_t* f = mesh.face_indices.data() + o;
    o += k;
    if (k == 3) {
      out.triangles.push_back({f[0], f[1], f[2]});
      continue;
    }
    pts.resize(k);
    for (std::size_t i = 0; i < k; ++i) pts[i] = &P[f[i]];
    const vec3 n = detail::newell_normal(pts.data(), k);
    if (k == 4) {
      // Convex quad: split along the shorter diagonal.
      const vec3 &a = P[f[0]], &b = P[f[1]], &c = P[f[2]], &d = P[f[3]];
      const bool convex = glm::dot(glm::cross(b - a, c - b), n) > 0 &&
                          glm::dot(glm::cross(c - b, d - c), n) > 0 &&
                          glm::dot(glm::cross(d - c, a - d), n) > 0 &&
                          glm::dot(glm::cross(a - d, b - a), n) > 0;
      if (convex) {
        if (glm::length(c - a) <= glm::length(d - b)) {
          out.triangles.push_back({f[0], f[1], f[2]});
          out.triangles.push_back({f[0], f[2], f[3]});
        } else {
          out.triangles.push_back({f[0], f[1], f[3]});
          out.triangles.push_back({f[1], f[2], f[3]});
        }
        continue;
      }
    }
    // Project along the dominant axis of the normal, keeping orientation.
    const vec3 an = glm::abs(n);
    const int axis = an.x >= an.y ? (an.x >= an.z ? 0 : 2) : (an.y >= an.z ? 1 : 2);
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const double sign = n[axis] >= 0.0 ? 1.0 : -1.0;
    proj.resize(k);
    for (std::size_t i = 0; i < k; ++i) proj[i] = vec2((*pts[i])[u], sign * (*pts[i])[v]);
    local.clear();
    detail::ear_clip(proj, local);
    for (const auto& t : local) out.triangles.push_back({f[t[0]], f[t[1]], f[t[2]]});
  }
  return out;
}

}  // namespace detail

PolygonMesh to_polygon_mesh(const Mesh& mesh) {
  PolygonMesh p;
  p.positions = mesh.positions;
  p.normals = mesh.normals;
  p.uvs = mesh.uvs;
  p.face_sizes.assign(mesh.triangles.size(), 3);
  p.face_indices.reserve(3 * mesh.triangles.size());
  for (const auto& t : mesh.triangles) p.face_indices.insert(p.face_indices.end(), t.begin(), t.end());
  return p;
}

}  // namespace geom
