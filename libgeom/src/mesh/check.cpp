#include <geom/mesh/check.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <geom/core/error.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include "topology_impl.hpp"
#include "core/format_impl.hpp"

namespace geom {

std::string MeshReport::summary() const {
  std::ostringstream s;
  s.precision(10);
  const auto flag = [&](bool ok, const char* yes, const char* no) { s << (ok ? yes : no) << ", "; };
  flag(closed, "closed", "open");
  flag(edge_manifold && vertex_manifold, "manifold", "non-manifold");
  flag(oriented, "oriented", "not oriented");
  // (Only a closed, oriented, edge-manifold mesh has an inside: "inward" for
  // a non-manifold one would contradict its positive volume.)
  if (closed && oriented && edge_manifold) flag(outward, "outward", "inward");
  if (has_degenerate) s << degenerate_triangles.size() << " degenerate, ";
  if (has_duplicates) s << duplicate_triangles.size() << " duplicate, ";
  if (self_intersections_checked)
    flag(!self_intersecting, "no self-intersections",
         (std::to_string(num_intersecting_pairs) + " intersecting pairs").c_str());
  s << num_triangles << " triangles, volume " << volume << ", genus " << genus << ", "
    << components << (components == 1 ? " component" : " components");
  return s.str();
}

std::vector<std::array<index_t, 2>> intersecting_triangles(const Mesh& mesh, const std::vector<char>* seed,
                                                           double grid_cell) {
  mesh.validate();
  if (!(grid_cell >= 0.0) || !std::isfinite(grid_cell))
    throw Error(ErrorCode::InvalidArgument,
                "intersecting_triangles: grid_cell must be a finite number >= 0, got " + detail::num(grid_cell));
  const auto& P = mesh.positions;
  const auto& T = mesh.triangles;
  if (seed && seed->size() != T.size())
    throw Error(ErrorCode::InvalidArgument, "intersecting_triangles: seed has " + std::to_string(seed->size()) +
                                                " flags for " + std::to_string(T.size()) + " triangles");
  std::vector<char> degenerate(T.size(), 0);
  for (std::size_t t = 0; t < T.size(); ++t) {
    const auto& f = T[t];
    degenerate[t] = f[0] == f[1] || f[1] == f[2] || f[0] == f[2] ||
                    !(glm::length(glm::cross(P[f[1]] - P[f[0]], P[f[2]] - P[f[0]])) > 0.0);
  }
  std::vector<std::array<index_t, 2>> pairs;
  (void)detail::self_intersections(mesh, degenerate, static_cast<std::size_t>(-1), pairs, seed, grid_cell);
  return pairs;
}

MeshReport check_mesh(const Mesh& mesh, const CheckOptions& options) {
  mesh.validate();
  if (!(options.area_tolerance >= 0.0))
    throw Error(ErrorCode::InvalidArgument,
                "check_mesh: area_tolerance must be >= 0 (area_tolerance=" +
                    detail::num(options.area_tolerance) + ")");
  const std::size_t cap = options.max_reported;
  const auto& P = mesh.positions;
  const auto& T = mesh.triangles;
  const std::size_t n = P.size(), m = T.size();
  MeshReport r;
  r.num_vertices = n;
  r.num_triangles = m;

  // Degenerate triangles.
  std::vector<char> degenerate(m, 0);
  for (std::size_t t = 0; t < m; ++t) {
    const auto& f = T[t];
    const bool repeated = f[0] == f[1] || f[1] == f[2] || f[0] == f[2];
    const double area = 0.5 * glm::length(glm::cross(P[f[1]] - P[f[0]], P[f[2]] - P[f[0]]));
    if (repeated || area <= options.area_tolerance) {
      degenerate[t] = 1;
      r.has_degenerate = true;
      if (r.degenerate_triangles.size() < cap) r.degenerate_triangles.push_back(static_cast<index_t>(t));
    }
  }

  // (Cancellation between the phases, each linear and at most seconds long
  // on tens of millions of triangles, and inside the self-intersection test.)
  const auto check_cancel = [&] { options.cancel.throw_if_cancelled("check_mesh"); };
  check_cancel();
  // Edges: boundary, non-manifold, orientation, duplicates.
  const detail::EdgeTable et = detail::build_edges(mesh);
  check_cancel();
  r.num_edges = et.size();
  std::vector<char> dup(m, 0);
  const auto sorted_tri = [&](index_t t) {
    auto s = T[t];
    std::sort(s.begin(), s.end());
    return s;
  };
  for (std::size_t e = 0; e < et.size(); ++e) {
    const std::size_t c = et.count(e);
    const MeshReport::Edge edge{et.lo[e], et.hi[e]};
    if (c == 1) {
      ++r.num_boundary_edges;
      if (r.boundary_edges.size() < cap) r.boundary_edges.push_back(edge);
    } else if (c >= 3) {
      ++r.num_non_manifold_edges;
      if (r.non_manifold_edges.size() < cap) r.non_manifold_edges.push_back(edge);
    } else {
      const auto& h0 = et.half[et.first[e]];
      const auto& h1 = et.half[et.first[e] + 1];
      if (h0.forward == h1.forward) {
        ++r.num_misoriented_edges;
        if (r.misoriented_edges.size() < cap) r.misoriented_edges.push_back(edge);
      }
    }
    // Duplicate triangles share all their edges; look for them only at the
    // edge of their two smallest vertices so each pair is seen once.
    if (c >= 2) {
      for (std::size_t i = et.first[e]; i < et.first[e + 1]; ++i) {
        const index_t ti = et.half[i].triangle;
        const auto si = sorted_tri(ti);
        if (si[0] != edge[0] || si[1] != edge[1] || dup[ti]) continue;
        for (std::size_t j = i + 1; j < et.first[e + 1]; ++j) {
          const index_t tj = et.half[j].triangle;
          if (tj != ti && !dup[tj] && sorted_tri(tj) == si) dup[std::max(ti, tj)] = 1;
        }
      }
    }
  }
  for (std::size_t t = 0; t < m; ++t)
    if (dup[t]) {
      r.has_duplicates = true;
      if (r.duplicate_triangles.size() < cap) r.duplicate_triangles.push_back(static_cast<index_t>(t));
    }
  r.closed = m > 0 && r.num_boundary_edges == 0;
  r.edge_manifold = r.num_non_manifold_edges == 0;
  r.oriented = r.num_misoriented_edges == 0;

  // Vertex manifoldness: the triangles around a vertex must form one fan,
  // connected through the edges at that vertex.
  {
    const detail::VertexTriangles vt = detail::build_vertex_triangles(mesh);
    std::vector<std::pair<index_t, index_t>> spokes;  // (other vertex, local triangle)
    std::vector<index_t> parent;
    bool ok = true;
    for (std::size_t v = 0; v < n; ++v) {
      const std::size_t b = vt.start[v], e = vt.start[v + 1];
      if (e - b <= 1) continue;
      spokes.clear();
      parent.resize(e - b);
      for (std::size_t i = b; i < e; ++i) {
        parent[i - b] = static_cast<index_t>(i - b);
        for (const index_t w : T[vt.tri[i]])
          if (w != v) spokes.emplace_back(w, static_cast<index_t>(i - b));
      }
      std::sort(spokes.begin(), spokes.end());
      const auto find = [&](index_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
      };
      std::size_t groups = e - b;
      for (std::size_t i = 1; i < spokes.size(); ++i)
        if (spokes[i].first == spokes[i - 1].first) {
          const index_t a = find(spokes[i].second), c = find(spokes[i - 1].second);
          if (a != c) {
            parent[std::max(a, c)] = std::min(a, c);
            --groups;
          }
        }
      if (groups > 1) {
        ok = false;
        if (r.non_manifold_vertices.size() < cap)
          r.non_manifold_vertices.push_back(static_cast<index_t>(v));
      }
    }
    r.vertex_manifold = ok;
  }

  // Measures and topology per component.
  check_cancel();
  r.area = surface_area(mesh);
  r.volume = signed_volume(mesh);
  const Components comp = connected_components(mesh);
  check_cancel();
  r.components = comp.count;
  const auto info = detail::component_info(mesh, comp, et);
  for (const auto& ci : info) {
    r.euler_characteristic += ci.euler_characteristic;
    r.genus += ci.genus;
  }
  // (Signed volumes about each component's first vertex: about the origin,
  // the tetrahedra of a part far from it cancel and rounding decides the sign.)
  std::vector<double> comp_volume(comp.count, 0.0);
  std::vector<vec3> comp_origin(comp.count, vec3(std::numeric_limits<double>::quiet_NaN()));
  for (std::size_t t = 0; t < m; ++t) {
    const auto& f = T[t];
    vec3& o = comp_origin[comp.triangle_component[t]];
    if (std::isnan(o.x)) o = P[f[0]];
    comp_volume[comp.triangle_component[t]] += glm::dot(P[f[0]] - o, glm::cross(P[f[1]] - o, P[f[2]] - o));
  }
  // Orientation against nesting: a component inside an odd number of other
  // components bounds a cavity and must face inward (negative volume); the
  // others must face outward. Nesting depth by ray parity, computed only when
  // some component has negative volume.
  std::vector<int> depth(comp.count, 0);
  std::vector<std::uint32_t> negative;
  for (std::size_t c = 0; c < comp.count; ++c)
    if (comp_volume[c] < 0.0) negative.push_back(static_cast<std::uint32_t>(c));
  // Probing costs O(triangles × negative components): bounded (beyond the
  // bound negative components are reported as inward, conservatively).
  if (!negative.empty() && static_cast<double>(negative.size()) * static_cast<double>(m) <= 4e8 &&
      comp.count > 1 && r.closed) {
    std::vector<vec3> probe(comp.count);
    std::vector<char> have(comp.count, 0);
    for (std::size_t t = 0; t < m; ++t) {
      const auto c = comp.triangle_component[t];
      if (have[c]) continue;
      have[c] = 1;
      probe[c] = (P[T[t][0]] + P[T[t][1]] + P[T[t][2]]) / 3.0;
    }
    // A generic direction, so that the rays miss vertices and edges.
    const vec3 d = glm::normalize(vec3(0.8027837257372732, 0.5348224838248488, 0.2670612419124244));
    std::vector<std::pair<std::uint32_t, std::uint32_t>> hits;  // (probe component, owner)
    for (std::size_t t = 0; t < m; ++t) {
      const auto owner = comp.triangle_component[t];
      const vec3 &a = P[T[t][0]], &b = P[T[t][1]], &cc = P[T[t][2]];
      const vec3 e1 = b - a, e2 = cc - a, pv = glm::cross(d, e2);
      const double det = glm::dot(e1, pv);
      if (std::fabs(det) < 1e-300) continue;
      const double inv = 1.0 / det;
      for (const std::uint32_t c : negative) {
        if (c == owner) continue;
        const vec3 sv = probe[c] - a;
        const double u = glm::dot(sv, pv) * inv;
        if (u < 0.0 || u > 1.0) continue;
        const vec3 q = glm::cross(sv, e1);
        const double v = glm::dot(d, q) * inv;
        if (v < 0.0 || u + v > 1.0) continue;
        if (glm::dot(e2, q) * inv > 0.0) hits.emplace_back(c, static_cast<std::uint32_t>(owner));
      }
    }
    std::sort(hits.begin(), hits.end());
    for (std::size_t i = 0; i < hits.size();) {
      std::size_t j = i;
      while (j < hits.size() && hits[j] == hits[i]) ++j;
      if ((j - i) % 2 == 1) ++depth[hits[i].first];  // inside that owner
      i = j;
    }
  }
  for (std::size_t c = 0; c < comp.count; ++c) {
    const bool cavity = depth[c] % 2 == 1;
    if (!(cavity ? comp_volume[c] < 0.0 : comp_volume[c] > 0.0))
      r.inward_components.push_back(static_cast<index_t>(c));
  }
  r.outward = r.closed && r.oriented && r.edge_manifold && r.inward_components.empty();
  check_cancel();

  if (options.self_intersections) {
    r.self_intersections_checked = true;
    r.num_intersecting_pairs =
        detail::self_intersections(mesh, degenerate, cap, r.intersecting_pairs, nullptr, 0.0, &options.cancel);
    r.self_intersecting = r.num_intersecting_pairs > 0;
  }
  return r;
}

}  // namespace geom
