#include <geom/mesh/check.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>

#include <geom/core/error.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include "topology_impl.hpp"

namespace geom {

std::string MeshReport::summary() const {
  std::ostringstream s;
  s.precision(10);
  const auto flag = [&](bool ok, const char* yes, const char* no) { s << (ok ? yes : no) << ", "; };
  flag(closed, "closed", "open");
  flag(edge_manifold && vertex_manifold, "manifold", "non-manifold");
  flag(oriented, "oriented", "not oriented");
  if (closed && oriented) flag(outward, "outward", "inward");
  if (has_degenerate) s << degenerate_triangles.size() << " degenerate, ";
  if (has_duplicates) s << duplicate_triangles.size() << " duplicate, ";
  if (self_intersections_checked)
    flag(!self_intersecting, "no self-intersections",
         (std::to_string(num_intersecting_pairs) + " intersecting pairs").c_str());
  s << num_triangles << " triangles, volume " << volume << ", genus " << genus << ", "
    << components << (components == 1 ? " component" : " components");
  return s.str();
}

MeshReport check_mesh(const Mesh& mesh, const CheckOptions& options) {
  mesh.validate();
  if (!(options.area_tolerance >= 0.0))
    throw Error(ErrorCode::InvalidArgument,
                "check_mesh: area_tolerance must be >= 0 (area_tolerance=" +
                    std::to_string(options.area_tolerance) + ")");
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

  // Edges: boundary, non-manifold, orientation, duplicates.
  const detail::EdgeTable et = detail::build_edges(mesh);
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
  r.area = surface_area(mesh);
  r.volume = signed_volume(mesh);
  const Components comp = connected_components(mesh);
  r.components = comp.count;
  const auto info = detail::component_info(mesh, comp, et);
  for (const auto& ci : info) {
    r.euler_characteristic += ci.euler_characteristic;
    r.genus += ci.genus;
  }
  std::vector<double> comp_volume(comp.count, 0.0);
  for (std::size_t t = 0; t < m; ++t) {
    const auto& f = T[t];
    comp_volume[comp.triangle_component[t]] += glm::dot(P[f[0]], glm::cross(P[f[1]], P[f[2]]));
  }
  for (std::size_t c = 0; c < comp.count; ++c)
    if (comp_volume[c] < 0.0) r.inward_components.push_back(static_cast<index_t>(c));
  r.outward = r.closed && r.oriented && r.edge_manifold && r.inward_components.empty() &&
              std::all_of(comp_volume.begin(), comp_volume.end(), [](double v) { return v > 0.0; });

  if (options.self_intersections) {
    r.self_intersections_checked = true;
    r.num_intersecting_pairs = detail::self_intersections(mesh, degenerate, cap, r.intersecting_pairs);
    r.self_intersecting = r.num_intersecting_pairs > 0;
  }
  return r;
}

}  // namespace geom
