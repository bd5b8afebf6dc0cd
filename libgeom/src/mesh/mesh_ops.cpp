#include <geom/mesh/mesh_ops.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <geom/core/error.hpp>

#include "topology_impl.hpp"
#include "core/format_impl.hpp"

namespace geom {

namespace {

void check_indices(const Mesh& mesh, const char* who) {
  const std::size_t n = mesh.positions.size();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    for (std::size_t k = 0; k < 3; ++k)
      if (mesh.triangles[t][k] >= n)
        throw Error(ErrorCode::InvalidArgument,
                    std::string(who) + ": triangle index out of range (triangles[" +
                        std::to_string(t) + "][" + std::to_string(k) + "]=" +
                        std::to_string(mesh.triangles[t][k]) + " >= " + std::to_string(n) +
                        " vertices)");
}

}  // namespace

Box3 bounds(const Mesh& mesh) noexcept {
  Box3 b;
  for (const auto& p : mesh.positions) b.expand(p);
  return b;
}

double surface_area(const Mesh& mesh) noexcept {
  const auto& P = mesh.positions;
  double a = 0.0;
  for (const auto& t : mesh.triangles) {
    if (t[0] >= P.size() || t[1] >= P.size() || t[2] >= P.size()) continue;
    a += glm::length(glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]));
  }
  return 0.5 * a;
}

double signed_volume(const Mesh& mesh) noexcept {
  const auto& P = mesh.positions;
  // Tetrahedra to the bounding-box centre (as mass_properties): to a far
  // origin they are huge and cancel, and the rounding swamps the volume (a
  // unit cube at 1e8 came out as -5e7).
  const Box3 box = bounds(mesh);
  const vec3 o = box.is_empty() ? vec3(0.0) : box.center();
  double v = 0.0;
  for (const auto& t : mesh.triangles) {
    if (t[0] >= P.size() || t[1] >= P.size() || t[2] >= P.size()) continue;
    v += glm::dot(P[t[0]] - o, glm::cross(P[t[1]] - o, P[t[2]] - o));
  }
  return v / 6.0;
}

MassProperties mass_properties(const Mesh& mesh) noexcept {
  const auto& P = mesh.positions;
  MassProperties mp;
  // Shift to the bounding-box centre first: the tetrahedra to a nearby
  // origin cancel less, which keeps far-from-origin meshes accurate.
  const Box3 box = bounds(mesh);
  const vec3 o = box.is_empty() ? vec3(0.0) : box.center();
  double vol = 0.0;
  vec3 first(0.0);
  mat3 second(0.0);  // ∫ r rᵀ dV about o
  for (const auto& t : mesh.triangles) {
    if (t[0] >= P.size() || t[1] >= P.size() || t[2] >= P.size()) continue;
    const vec3 a = P[t[0]] - o, b = P[t[1]] - o, c = P[t[2]] - o;
    const double v = glm::dot(a, glm::cross(b, c)) / 6.0;
    vol += v;
    const vec3 s = a + b + c;
    first += v * s / 4.0;
    // ∫ x_i x_j over the tetrahedron (0, a, b, c) = v/20 (Σ p pᵀ + s sᵀ).
    second += (v / 20.0) * (glm::outerProduct(a, a) + glm::outerProduct(b, b) +
                            glm::outerProduct(c, c) + glm::outerProduct(s, s));
  }
  mp.volume = vol;
  const vec3 cen_rel = vol != 0.0 ? first / vol : vec3(0.0);
  mp.centroid = vol != 0.0 ? cen_rel + o : vec3(0.0);
  const auto inertia_of = [](const mat3& C) {
    const double tr = C[0][0] + C[1][1] + C[2][2];
    return tr * mat3(1.0) - C;
  };
  const mat3 Cc = second - vol * glm::outerProduct(cen_rel, cen_rel);
  mp.inertia = inertia_of(Cc);
  const mat3 C0 = Cc + vol * glm::outerProduct(mp.centroid, mp.centroid);
  mp.inertia_origin = inertia_of(C0);
  return mp;
}

vec3 centroid(const Mesh& mesh) noexcept { return mass_properties(mesh).centroid; }

Components connected_components(const Mesh& mesh) {
  check_indices(mesh, "connected_components");
  const std::size_t n = mesh.positions.size();
  detail::UnionFind uf(n);
  for (const auto& t : mesh.triangles) {
    uf.unite(t[0], t[1]);
    uf.unite(t[1], t[2]);
  }
  Components c;
  c.vertex_component.assign(n, Components::kNone);
  c.triangle_component.resize(mesh.triangles.size());
  std::vector<index_t> label(n, Components::kNone);
  for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
    const index_t r = uf.find(mesh.triangles[ti][0]);
    if (label[r] == Components::kNone) label[r] = static_cast<index_t>(c.count++);
    c.triangle_component[ti] = label[r];
  }
  for (const auto& t : mesh.triangles)
    for (std::size_t k = 0; k < 3; ++k) c.vertex_component[t[k]] = label[uf.find(t[k])];
  return c;
}

std::vector<ComponentInfo> component_info(const Mesh& mesh) {
  const Components comp = connected_components(mesh);
  return detail::component_info(mesh, comp, detail::build_edges(mesh));
}

namespace detail {

std::vector<ComponentInfo> component_info(const Mesh& mesh, const Components& comp,
                                          const EdgeTable& et) {
  std::vector<ComponentInfo> info(comp.count);
  for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti)
    ++info[comp.triangle_component[ti]].triangles;
  for (const index_t c : comp.vertex_component)
    if (c != Components::kNone) ++info[c].vertices;
  UnionFind loops(mesh.positions.size());
  std::vector<char> on_boundary(mesh.positions.size(), 0);
  for (std::size_t e = 0; e < et.size(); ++e) {
    auto& ci = info[comp.vertex_component[et.lo[e]]];
    ++ci.edges;
    if (et.count(e) == 1) {
      ++ci.boundary_edges;
      loops.unite(et.lo[e], et.hi[e]);
      on_boundary[et.lo[e]] = on_boundary[et.hi[e]] = 1;
    }
  }
  for (std::size_t v = 0; v < mesh.positions.size(); ++v)
    if (on_boundary[v] && loops.find(static_cast<index_t>(v)) == v)
      ++info[comp.vertex_component[v]].boundary_loops;
  for (auto& ci : info) {
    ci.euler_characteristic = static_cast<int>(ci.vertices) - static_cast<int>(ci.edges) +
                              static_cast<int>(ci.triangles);
    ci.genus = (2 - ci.euler_characteristic - static_cast<int>(ci.boundary_loops)) / 2;
    ci.closed = ci.boundary_edges == 0;
  }
  return info;
}

}  // namespace detail

int euler_characteristic(const Mesh& mesh) {
  int chi = 0;
  for (const auto& ci : component_info(mesh)) chi += ci.euler_characteristic;
  return chi;
}

int genus(const Mesh& mesh) {
  int g = 0;
  for (const auto& ci : component_info(mesh)) g += ci.genus;
  return g;
}

namespace {

// Open-addressing hash set of vertex indices keyed by exact position (with
// -0 == 0); used by weld_vertices(tolerance 0).
std::uint64_t bits(double d) noexcept {
  if (d == 0.0) d = 0.0;  // -0 → +0
  return std::bit_cast<std::uint64_t>(d);
}
std::uint64_t hash_pos(const vec3& p) noexcept {
  std::uint64_t h = bits(p.x) * 0x9E3779B97F4A7C15ull;
  h ^= bits(p.y) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
  h ^= bits(p.z) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
  h ^= h >> 33;
  h *= 0xFF51AFD7ED558CCDull;
  h ^= h >> 33;
  return h;
}

}  // namespace

Mesh weld_vertices(const Mesh& mesh, double tolerance) {
  if (!(tolerance >= 0.0) || !std::isfinite(tolerance))
    throw Error(ErrorCode::InvalidArgument,
                "weld_vertices: tolerance must be finite and >= 0 (tolerance=" +
                    detail::num(tolerance) + ")");
  check_indices(mesh, "weld_vertices");
  const auto& P = mesh.positions;
  const std::size_t n = P.size();
  std::vector<index_t> remap(n);
  std::vector<index_t> kept;  // old index of each new vertex
  kept.reserve(n);
  constexpr index_t kEmpty = ~index_t{0};
  if (tolerance == 0.0) {
    std::size_t cap = 16;
    while (cap < 2 * n) cap <<= 1;
    std::vector<index_t> table(cap, kEmpty);
    const std::size_t mask = cap - 1;
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t h = hash_pos(P[i]) & mask;
      while (true) {
        const index_t j = table[h];
        if (j == kEmpty) {
          table[h] = static_cast<index_t>(kept.size());
          remap[i] = static_cast<index_t>(kept.size());
          kept.push_back(static_cast<index_t>(i));
          break;
        }
        if (P[kept[j]] == P[i]) {
          remap[i] = j;
          break;
        }
        h = (h + 1) & mask;
      }
    }
  } else {
    // Grid of cells of size tolerance: a vertex joins the first kept vertex
    // within tolerance among the 27 neighbouring cells (deterministic, in
    // index order).
    struct Cell {
      std::int64_t x, y, z;
    };
    const double inv = 1.0 / tolerance;
    const auto cell_of = [&](const vec3& p) {
      return Cell{static_cast<std::int64_t>(std::floor(p.x * inv)),
                  static_cast<std::int64_t>(std::floor(p.y * inv)),
                  static_cast<std::int64_t>(std::floor(p.z * inv))};
    };
    const auto hash_cell = [](const Cell& c) {
      std::uint64_t h = static_cast<std::uint64_t>(c.x) * 0x9E3779B97F4A7C15ull;
      h ^= static_cast<std::uint64_t>(c.y) * 0xC2B2AE3D27D4EB4Full + (h >> 29);
      h ^= static_cast<std::uint64_t>(c.z) * 0x165667B19E3779F9ull + (h >> 31);
      h ^= h >> 33;
      h *= 0xFF51AFD7ED558CCDull;
      return h ^ (h >> 33);
    };
    // Chained buckets: head per slot, next per kept vertex.
    std::size_t cap = 16;
    while (cap < 2 * n) cap <<= 1;
    std::vector<index_t> head(cap, kEmpty), next;
    next.reserve(n);
    std::vector<Cell> kept_cell;
    kept_cell.reserve(n);
    const double tol2 = tolerance * tolerance;
    for (std::size_t i = 0; i < n; ++i) {
      const Cell c = cell_of(P[i]);
      index_t found = kEmpty;
      for (int dx = -1; dx <= 1 && found == kEmpty; ++dx)
        for (int dy = -1; dy <= 1 && found == kEmpty; ++dy)
          for (int dz = -1; dz <= 1 && found == kEmpty; ++dz) {
            const Cell q{c.x + dx, c.y + dy, c.z + dz};
            for (index_t j = head[hash_cell(q) & (cap - 1)]; j != kEmpty; j = next[j]) {
              const Cell& kc = kept_cell[j];
              if (kc.x != q.x || kc.y != q.y || kc.z != q.z) continue;
              const vec3 d = P[kept[j]] - P[i];
              if (glm::dot(d, d) <= tol2 && (found == kEmpty || j < found)) found = j;
            }
          }
      if (found != kEmpty) {
        remap[i] = found;
        continue;
      }
      const index_t id = static_cast<index_t>(kept.size());
      const std::size_t slot = hash_cell(c) & (cap - 1);
      next.push_back(head[slot]);
      head[slot] = id;
      kept_cell.push_back(c);
      kept.push_back(static_cast<index_t>(i));
      remap[i] = id;
    }
  }
  Mesh out;
  out.triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const Mesh::Triangle r{remap[t[0]], remap[t[1]], remap[t[2]]};
    if (r[0] == r[1] || r[1] == r[2] || r[0] == r[2]) continue;
    out.triangles.push_back(r);
  }
  out.positions.resize(kept.size());
  for (std::size_t j = 0; j < kept.size(); ++j) out.positions[j] = P[kept[j]];
  if (mesh.normals.size() == n) {
    out.normals.resize(kept.size());
    for (std::size_t j = 0; j < kept.size(); ++j) out.normals[j] = mesh.normals[kept[j]];
  }
  if (mesh.uvs.size() == n) {
    out.uvs.resize(kept.size());
    for (std::size_t j = 0; j < kept.size(); ++j) out.uvs[j] = mesh.uvs[kept[j]];
  }
  return remove_unreferenced_vertices(std::move(out));
}

std::vector<vec3> vertex_normals(const Mesh& mesh) {
  check_indices(mesh, "vertex_normals");
  const auto& P = mesh.positions;
  std::vector<vec3> N(P.size(), vec3(0.0));
  for (const auto& t : mesh.triangles) {
    const vec3 fn = glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]);
    const double len = glm::length(fn);
    if (!(len > 0.0)) continue;
    const vec3 u = fn / len;
    for (int k = 0; k < 3; ++k) {
      const std::size_t i = static_cast<std::size_t>(k);
      const vec3 e1 = P[t[(i + 1) % 3]] - P[t[i]];
      const vec3 e2 = P[t[(i + 2) % 3]] - P[t[i]];
      const double l1 = glm::length(e1), l2 = glm::length(e2);
      if (!(l1 > 0.0 && l2 > 0.0)) continue;
      // atan2 form is accurate for small and near-pi angles.
      const double angle = std::atan2(glm::length(glm::cross(e1, e2)), glm::dot(e1, e2));
      N[t[i]] += angle * u;
    }
  }
  for (auto& v : N) {
    const double l = glm::length(v);
    v = l > 0.0 ? v / l : vec3(0.0);
  }
  return N;
}

Mesh with_normals(Mesh mesh) {
  mesh.normals = vertex_normals(mesh);
  return mesh;
}

Mesh flipped(Mesh mesh) {
  for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  for (auto& n : mesh.normals) n = -n;
  return mesh;
}

Mesh remove_unreferenced_vertices(Mesh mesh) {
  check_indices(mesh, "remove_unreferenced_vertices");
  const std::size_t n = mesh.positions.size();
  constexpr index_t kNone = ~index_t{0};
  std::vector<index_t> remap(n, kNone);
  for (const auto& t : mesh.triangles)
    for (std::size_t k = 0; k < 3; ++k) remap[t[k]] = 0;
  index_t next = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (remap[i] != kNone) remap[i] = next++;
  if (next == n) return mesh;
  const auto compact = [&](auto& v) {
    if (v.size() != n) return;
    for (std::size_t i = 0; i < n; ++i)
      if (remap[i] != kNone) v[remap[i]] = v[i];
    v.resize(next);
  };
  compact(mesh.positions);
  compact(mesh.normals);
  compact(mesh.uvs);
  for (auto& t : mesh.triangles)
    for (std::size_t k = 0; k < 3; ++k) t[k] = remap[t[k]];
  return mesh;
}

Mesh transformed(Mesh mesh, const mat4& transform) {
  for (auto& p : mesh.positions) p = vec3(transform * vec4(p, 1.0));
  const mat3 lin(transform);
  const mat3 nt = glm::transpose(glm::inverse(lin));
  for (auto& n : mesh.normals) {
    const vec3 v = nt * n;
    const double l = glm::length(v);
    n = l > 0.0 ? v / l : vec3(0.0);
  }
  if (glm::determinant(lin) < 0.0)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  return mesh;
}

Mesh concatenate(const std::vector<Mesh>& meshes) {
  Mesh out;
  bool normals = !meshes.empty(), uvs = !meshes.empty();
  std::size_t nv = 0, nt = 0;
  for (const auto& m : meshes) {
    normals = normals && m.has_normals();
    uvs = uvs && m.has_uvs();
    nv += m.positions.size();
    nt += m.triangles.size();
  }
  if (nv > std::numeric_limits<index_t>::max())
    throw Error(ErrorCode::InvalidArgument,
                "concatenate: too many vertices for 32-bit indices (" + std::to_string(nv) + ")");
  out.positions.reserve(nv);
  out.triangles.reserve(nt);
  for (const auto& m : meshes) {
    const auto base = static_cast<index_t>(out.positions.size());
    out.positions.insert(out.positions.end(), m.positions.begin(), m.positions.end());
    for (const auto& t : m.triangles) out.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    if (normals) out.normals.insert(out.normals.end(), m.normals.begin(), m.normals.end());
    if (uvs) out.uvs.insert(out.uvs.end(), m.uvs.begin(), m.uvs.end());
  }
  return out;
}

}  // namespace geom
