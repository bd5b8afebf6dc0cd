// Flat bricks (see flatten_impl.hpp).
//
// Why this is crack-free and keeps the mesh closed: a brick's fine triangles
// meet its faces only in the marching-cubes segments of the face, which the
// brick across produces too. A vertex is dropped only when every triangle
// using it belongs to a flat brick and it is not on a brick edge, so the loop
// of a flat brick passes from one face to the next through kept vertices (on
// the brick edges), and between two kept vertices it runs along one face
// shared with one other brick: that brick is flat too (otherwise the vertices
// in between would be kept) and replaces the same run by the same chord.
// Every chord is therefore used by exactly the two bricks of its face, with
// opposite directions, and no vertex lies inside another's edge.
//
// Why no self-intersections are created: a brick's new triangles lie in its
// closed box (their corners are on its boundary and the box is convex); they
// are a triangulation of a simple polygon in the brick's mean plane, hence a
// height field over it; no new triangle lies in a face plane and no diagonal
// runs inside a face, so on a face they touch only along the shared chords.
#include "flatten_impl.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <tuple>
#include <utility>

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <geom/core/error.hpp>
#include <geom/mesh/triangulate.hpp>

namespace geom::detail {

namespace {

double dist2_point_triangle(const vec3& p, const vec3& a, const vec3& b, const vec3& c) {
  const auto len2 = [](const vec3& v) { return glm::dot(v, v); };
  const vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return len2(ap);
  const vec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return len2(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return len2(p - (a + (d1 / (d1 - d3)) * ab));
  const vec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return len2(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return len2(p - (a + (d2 / (d2 - d6)) * ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0)
    return len2(p - (b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b)));
  const double denom = 1.0 / (va + vb + vc);
  return len2(p - (a + ab * (vb * denom) + ac * (vc * denom)));
}


// A node of the flattening: a cube of `size` cells at lattice cell `lo`,
// with the triangles whose centroid it holds.
struct Node {
  std::array<std::int64_t, 3> lo{};
  std::int64_t size = 0;
  std::int64_t brick = 0;  // linear index of the brick holding it
  std::vector<index_t> tris;
  enum State : unsigned char { Fine, Flat, Split } state = Fine;  // Split: replaced by its children
  bool candidate = false;
  vec3 normal{0.0};
  std::vector<index_t> loop;   // boundary loop, in the triangles' orientation
  std::vector<index_t> verts;  // every vertex of its triangles
  std::vector<index_t> kept;   // the loop's kept vertices when last triangulated
  std::vector<Mesh::Triangle> out;
};

struct Scratch {
  std::unique_ptr<GradientEvaluator> ge;
  std::vector<std::uint32_t> stamp;  // per vertex: the last analysis that saw it
  std::uint32_t mark = 0;
  std::vector<std::pair<index_t, index_t>> boundary;
  std::vector<vec2> pts2;
  std::vector<vec3> samples, grads;
  std::vector<double> values;
};

}  // namespace

Mesh flatten_bricks(const Mesh& mesh, const std::vector<std::uint64_t>& keys, const Lattice& lat,
                    const FlattenOptions& o, const std::function<const Tape*(std::int64_t)>& tape_of,
                    ProgressReporter& progress, FlattenStats* stats) {
  FlattenStats st;
  const std::size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  if (nt == 0 || keys.size() != nv || !(o.max_error > 0.0)) {
    if (stats) *stats = st;
    return mesh;
  }
  const std::int64_t B = o.brick;
  constexpr std::int64_t kMinNode = 2;
  const auto& nb = o.bricks;
  std::vector<KeyEdge> where(nv);
  tbb::parallel_for(std::size_t(0), nv, [&](std::size_t v) { where[v] = decode_key(keys[v]); });
  // Number of face planes of node n through vertex v (0: inside or not on
  // its boundary, 1: on a face, 2: on an edge).
  const auto planes = [&](index_t v, const Node& n) {
    const KeyEdge& w = where[v];
    int k = 0;
    for (unsigned d = 0; d < 3; ++d)
      if (d != w.axis && (w.c[d] == n.lo[d] || w.c[d] == n.lo[d] + n.size)) ++k;
    return k;
  };
  // Number of face planes of node n holding both a and b.
  const auto common_planes = [&](index_t a, index_t b, const Node& n) {
    const KeyEdge &wa = where[a], &wb = where[b];
    int k = 0;
    for (unsigned d = 0; d < 3; ++d)
      if (d != wa.axis && d != wb.axis && wa.c[d] == wb.c[d] && (wa.c[d] == n.lo[d] || wa.c[d] == n.lo[d] + n.size))
        ++k;
    return k;
  };

  // Triangle centroids in lattice units (a marching-cubes triangle lies in
  // one cell and never in one of its faces, so its centroid names the cell).
  std::vector<vec3> cen(nt);
  tbb::parallel_for(std::size_t(0), nt, [&](std::size_t t) {
    const auto& tr = mesh.triangles[t];
    const vec3 c = (mesh.positions[tr[0]] + mesh.positions[tr[1]] + mesh.positions[tr[2]]) / 3.0;
    cen[t] = (c - lat.origin) / lat.h;
  });
  std::vector<std::pair<std::int64_t, index_t>> by_brick(nt);
  tbb::parallel_for(std::size_t(0), nt, [&](std::size_t t) {
    std::int64_t b[3];
    for (int d = 0; d < 3; ++d)
      b[d] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(cen[t][d] / static_cast<double>(B))), 0,
                                      nb[static_cast<std::size_t>(d)] - 1);
    by_brick[t] = {(b[2] * nb[1] + b[1]) * nb[0] + b[0], static_cast<index_t>(t)};
  });
  // Nearly sorted already (bricks are merged in this order).
  if (!std::is_sorted(by_brick.begin(), by_brick.end())) tbb::parallel_sort(by_brick.begin(), by_brick.end());
  std::vector<Node> nodes;
  for (std::size_t t = 0; t < nt;) {
    std::size_t e = t;
    while (e < nt && by_brick[e].first == by_brick[t].first) ++e;
    Node n;
    n.brick = by_brick[t].first;
    std::int64_t id = n.brick;
    n.lo[0] = (id % nb[0]) * B;
    id /= nb[0];
    n.lo[1] = (id % nb[1]) * B;
    n.lo[2] = (id / nb[1]) * B;
    n.size = B;
    for (std::size_t q = t; q < e; ++q) n.tris.push_back(by_brick[q].second);
    nodes.push_back(std::move(n));
    t = e;
  }
  progress.check();

  tbb::enumerable_thread_specific<Scratch> scratch;
  // Candidate: the node's triangles form one disc bounded by one loop on the
  // node's boundary, with every normal inside a cone.
  const auto analyze = [&](Node& n) {
    n.candidate = false;
    Scratch& s = scratch.local();
    if (s.stamp.size() != nv) s.stamp.assign(nv, 0);
    const std::uint32_t mark = ++s.mark;
    auto& boundary = s.boundary;
    boundary.clear();
    n.verts.clear();
    vec3 nrm(0.0);
    for (index_t t : n.tris) {
      const auto& tr = mesh.triangles[t];
      for (int k = 0; k < 3; ++k) {
        const index_t v = tr[k];
        const KeyEdge& w = where[v];
        if (w.axis == 3) return;  // centre or feature vertex: stays fine
        for (unsigned d = 0; d < 3; ++d) {
          const std::int64_t hi = w.c[d] + (d == w.axis ? 1 : 0);
          if (w.c[d] < n.lo[d] || hi > n.lo[d] + n.size) return;  // not inside the node
        }
        if (s.stamp[v] != mark) {
          s.stamp[v] = mark;
          n.verts.push_back(v);
        }
        // A marching-cubes edge lies in a face of the node exactly when it
        // is on the boundary of the node's triangles (it then belongs to a
        // cell face shared with a cell outside; no triangle lies in a face).
        const index_t c = tr[(k + 1) % 3];
        if (common_planes(v, c, n) > 0) boundary.emplace_back(v, c);
      }
      const vec3 &p0 = mesh.positions[tr[0]], &p1 = mesh.positions[tr[1]], &p2 = mesh.positions[tr[2]];
      nrm += glm::cross(p1 - p0, p2 - p0);
    }
    const double len = glm::length(nrm);
    if (!(len > 0.0)) return;
    nrm /= len;
    for (index_t t : n.tris) {
      const auto& tr = mesh.triangles[t];
      const vec3 &p0 = mesh.positions[tr[0]], &p1 = mesh.positions[tr[1]], &p2 = mesh.positions[tr[2]];
      const vec3 m = glm::cross(p1 - p0, p2 - p0);
      if (!(glm::dot(m, nrm) >= o.cos_cone * glm::length(m))) return;
    }
    // Every interior edge is shared by two triangles (the marching-cubes
    // mesh is a closed 2-manifold), so E = (3F + boundary) / 2.
    const std::size_t n_edges = (3 * n.tris.size() + boundary.size()) / 2;
    // A disc: V - E + F = 1, and one loop through all boundary edges.
    if (static_cast<std::int64_t>(n.verts.size()) - static_cast<std::int64_t>(n_edges) +
            static_cast<std::int64_t>(n.tris.size()) != 1 || boundary.size() < 3)
      return;
    std::sort(boundary.begin(), boundary.end());
    for (std::size_t i = 1; i < boundary.size(); ++i)
      if (boundary[i].first == boundary[i - 1].first) return;
    n.loop.clear();
    index_t v = boundary.front().first;
    do {
      n.loop.push_back(v);
      auto it = std::lower_bound(boundary.begin(), boundary.end(), std::make_pair(v, index_t(0)));
      if (it == boundary.end() || it->first != v || n.loop.size() > boundary.size()) return;
      v = it->second;
    } while (v != n.loop.front());
    if (n.loop.size() != boundary.size()) return;
    n.normal = nrm;
    n.candidate = true;
  };
  // Replace node i by its non-empty children (appended, to be analyzed).
  const auto split = [&](std::size_t i) {
    const std::int64_t half = nodes[i].size / 2;
    Node kids[8];
    for (index_t t : nodes[i].tris) {
      int c = 0;
      for (int d = 0; d < 3; ++d)
        if (cen[t][d] >= static_cast<double>(nodes[i].lo[static_cast<std::size_t>(d)] + half)) c |= 1 << d;
      kids[c].tris.push_back(t);
    }
    for (int c = 0; c < 8; ++c) {
      if (kids[c].tris.empty()) continue;
      for (int d = 0; d < 3; ++d)
        kids[c].lo[static_cast<std::size_t>(d)] = nodes[i].lo[static_cast<std::size_t>(d)] + ((c >> d) & 1) * half;
      kids[c].size = half;
      kids[c].brick = nodes[i].brick;
      nodes.push_back(std::move(kids[c]));
    }
    nodes[i].state = Node::Split;
    nodes[i].tris = {};
    nodes[i].out = {};
  };
  // Analyze nodes [first, end); non-candidates above the smallest size are
  // split into their eight children (appended and analyzed in turn).
  const auto settle = [&](std::size_t first) {
    while (first < nodes.size()) {
      const std::size_t end = nodes.size();
      tbb::parallel_for(first, end, [&](std::size_t i) { analyze(nodes[i]); });
      for (std::size_t i = first; i < end; ++i) {
        if (nodes[i].candidate) {
          nodes[i].state = Node::Flat;
        } else if (nodes[i].size > kMinNode) {
          split(i);
        } else {
          nodes[i].state = Node::Fine;
        }
      }
      first = end;
    }
  };
  settle(0);
  for (const Node& n : nodes) st.candidates += n.state == Node::Flat ? 1 : 0;

  // Rounds: triangulate each flat node's loop of kept vertices and test it;
  // a node that fails is split (or stays fine), which keeps more vertices of
  // its neighbours, until nothing changes.
  std::vector<char> kept(nv, 0);
  const double limit = 0.9 * o.max_error;
  const double cell = lat.h[0];
  const double max_edge2 = o.max_edge > 0.0 ? o.max_edge * o.max_edge : 0.0;
  const auto run_rounds = [&] {
    for (;;) {
      progress.check();
      ++st.rounds;
      std::fill(kept.begin(), kept.end(), 0);
      for (const Node& n : nodes) {
        if (n.state == Node::Fine)
          for (index_t t : n.tris)
            for (index_t v : mesh.triangles[t]) kept[v] = 1;
        else if (n.state == Node::Flat)
          for (index_t v : n.loop)
            if (planes(v, n) >= 2) kept[v] = 1;
      }
      std::vector<char> failed(nodes.size(), 0);
      tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t ni) {
        Node& n = nodes[ni];
        if (n.state != Node::Flat) return;
        std::vector<index_t> poly;
        for (index_t v : n.loop)
          if (kept[v]) poly.push_back(v);
        if (!n.out.empty() && poly == n.kept) return;  // unchanged since it passed
        const auto fail = [&] {
          failed[ni] = 1;
          n.out.clear();
        };
        if (poly.size() < 3) return fail();
        Scratch& s = scratch.local();
        const vec3 nrm = n.normal;
        const vec3 u = glm::normalize(std::fabs(nrm.x) < 0.6 ? glm::cross(nrm, vec3(1, 0, 0)) : glm::cross(nrm, vec3(0, 1, 0)));
        const vec3 w = glm::cross(nrm, u);
        s.pts2.resize(poly.size());
        for (std::size_t i = 0; i < poly.size(); ++i) {
          const vec3& p = mesh.positions[poly[i]];
          s.pts2[i] = {glm::dot(p, u), glm::dot(p, w)};
        }
        std::vector<Mesh::Triangle> tris;
        try {
          tris = triangulate_polygon(std::vector<std::vector<vec2>>{s.pts2});
        } catch (const Error&) {
          return fail();  // the projected loop is not simple
        }
        const std::size_t m = poly.size();
        const auto boundary_edge = [&](index_t i, index_t j) {
          const index_t d = i > j ? i - j : j - i;
          return d == 1 || d == m - 1;
        };
        s.samples.clear();
        for (auto& t : tris) {
          const index_t a = poly[t[0]], c1 = poly[t[1]], c2 = poly[t[2]];
          const vec3 &pa = mesh.positions[a], &pb = mesh.positions[c1], &pc = mesh.positions[c2];
          const vec3 tn = glm::cross(pb - pa, pc - pa);
          const double tl = glm::length(tn);
          const double e2 = std::max({glm::dot(pb - pa, pb - pa), glm::dot(pc - pb, pc - pb), glm::dot(pa - pc, pa - pc)});
          if (!(tl > 1e-9 * e2) || !(glm::dot(tn, nrm) >= 0.5 * tl)) return fail();
          if (max_edge2 > 0.0 && e2 > max_edge2) return fail();
          // No diagonal inside a face plane of the node (so no triangle in
          // one either); a boundary chord lies in exactly one face (in two it
          // would run along a node edge, shared by four nodes).
          for (int k = 0; k < 3; ++k) {
            const int both = common_planes(poly[t[k]], poly[t[(k + 1) % 3]], n);
            if (boundary_edge(t[k], t[(k + 1) % 3]) ? both != 1 : both != 0) return fail();
          }
          // The centroid, the edge midpoints, the centres of the corner
          // sub-triangles, points just inside each edge and next to each
          // corner, and a barycentric grid
          // of about two cells' spacing on large triangles.
          s.samples.push_back((pa + pb + pc) / 3.0);
          for (const auto& [p, q, r] : {std::tie(pa, pb, pc), std::tie(pb, pc, pa), std::tie(pc, pa, pb)}) {
            s.samples.push_back(0.5 * (p + q));
            s.samples.push_back(0.5 * p + 0.25 * (q + r));
            s.samples.push_back(0.45 * (p + q) + 0.1 * r);
            s.samples.push_back(0.9 * p + 0.05 * (q + r));
          }
          const int g = std::min(8, static_cast<int>(std::ceil(std::sqrt(e2) / cell)));
          if (g > 2)
            for (int i = 1; i < g; ++i)
              for (int j = 1; i + j < g; ++j)
                s.samples.push_back(pa + (double(i) / g) * (pb - pa) + (double(j) / g) * (pc - pa));
          t = {a, c1, c2};
        }
        // Surface -> mesh: the dropped fine vertices lie on the surface.
        for (index_t v : n.verts) {
          if (kept[v]) continue;
          const vec3& p = mesh.positions[v];
          double best = INFINITY;
          for (const auto& t : tris)
            best = std::min(best, dist2_point_triangle(p, mesh.positions[t[0]], mesh.positions[t[1]],
                                                       mesh.positions[t[2]]));
          if (!(best <= limit * limit)) return fail();
        }
        // Mesh -> surface: the field at points of the new triangles.
        if (const Tape* tape = tape_of(n.brick)) {
          if (!s.ge) s.ge = std::make_unique<GradientEvaluator>(*tape);
          else s.ge->set_tape(*tape);
          s.values.resize(s.samples.size());
          s.grads.resize(s.samples.size());
          s.ge->eval(s.samples, s.values, s.grads);
          for (std::size_t q = 0; q < s.samples.size(); ++q)
            if (!(std::fabs(s.values[q]) <= limit * glm::length(s.grads[q]))) return fail();
        }
        n.out = std::move(tris);
        n.kept = std::move(poly);
      });
      const std::size_t before = nodes.size();
      std::size_t n_failed = 0;
      for (std::size_t i = 0; i < before; ++i) {
        if (!failed[i]) continue;
        ++n_failed;
        if (nodes[i].size > kMinNode) {
          split(i);  // the children are analyzed (and split further) below
        } else {
          nodes[i].state = Node::Fine;
        }
      }
      if (n_failed == 0) break;
      settle(before);
    }
  };
  run_rounds();


  // The new mesh, nodes in order, vertices compacted in their order.
  Mesh out;
  std::vector<index_t> remap(nv, static_cast<index_t>(-1));
  std::vector<Mesh::Triangle> tris;
  tris.reserve(nt);
  for (const Node& n : nodes) {
    if (n.state == Node::Flat) {
      ++st.flat;
      tris.insert(tris.end(), n.out.begin(), n.out.end());
    } else if (n.state == Node::Fine) {
      for (index_t t : n.tris) tris.push_back(mesh.triangles[t]);
    }
  }
  for (const auto& t : tris)
    for (index_t v : t) remap[v] = 0;
  index_t next_index = 0;
  for (std::size_t v = 0; v < nv; ++v)
    if (remap[v] == 0) {
      remap[v] = next_index++;
      out.positions.push_back(mesh.positions[v]);
      if (!mesh.normals.empty()) out.normals.push_back(mesh.normals[v]);
    }
  out.triangles.reserve(tris.size());
  for (const auto& t : tris) out.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
  if (stats) *stats = st;
  return out;
}

}  // namespace geom::detail
