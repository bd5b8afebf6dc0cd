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
//
// Feature nodes (feature mode: a node holding feature vertices, e.g. a brick
// along a box edge): the triangles are cut along the sharp edges between
// feature vertices into patches, each a flat disc with one loop, and each
// patch is re-triangulated from its loop's kept vertices. A loop vertex is
// kept at a corner (a chain vertex with other than two sharp edges), where a
// loop leaves a chain, on a node edge, and where three or more nodes use it;
// so between two kept vertices a loop runs either inside one chain (both
// patches replace it by the same chord) or along one neighbour (which, having
// the same kept vertices, replaces it by the same chord): still crack-free
// and closed. Fan triangles reach out of their cell, so these patches are not
// confined to the node's box: the no-intersection argument above does not
// hold for them, and the final check of the coarsening (coarsen_checked:
// exact self-intersection test, falling back to the fine mesh) is what keeps
// the guarantee there.
#include "flatten_impl.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <geom/core/error.hpp>
#include <geom/mesh/triangulate.hpp>

namespace geom::detail {

namespace {

#if !defined(NDEBUG) || defined(LIBGEOM_CHECK_INVARIANTS)
// The property the flat nodes keep (checked in debug builds, independently
// of the per-node bookkeeping of covered and pending vertices): every vertex
// of `mesh` that `tris` no longer uses lies within `limit` of one of `tris`
// (a hash grid of cell `g` over the triangles' boxes grown by the limit).
void check_dropped_vertices(const Mesh& mesh, const std::vector<Mesh::Triangle>& tris, double limit, double g) {
  const auto cell_of = [g](double c) { return static_cast<std::int64_t>(std::floor(c / g)); };
  const auto key = [](std::int64_t i, std::int64_t j, std::int64_t k) {
    return (static_cast<std::uint64_t>(i & 0x1FFFFF) << 42) | (static_cast<std::uint64_t>(j & 0x1FFFFF) << 21) |
           static_cast<std::uint64_t>(k & 0x1FFFFF);
  };
  std::unordered_map<std::uint64_t, std::vector<index_t>> grid;
  std::vector<char> used(mesh.positions.size(), 0);
  for (std::size_t t = 0; t < tris.size(); ++t) {
    vec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (index_t v : tris[t]) {
      used[v] = 1;
      lo = glm::min(lo, mesh.positions[v]);
      hi = glm::max(hi, mesh.positions[v]);
    }
    for (std::int64_t i = cell_of(lo.x - limit); i <= cell_of(hi.x + limit); ++i)
      for (std::int64_t j = cell_of(lo.y - limit); j <= cell_of(hi.y + limit); ++j)
        for (std::int64_t k = cell_of(lo.z - limit); k <= cell_of(hi.z + limit); ++k)
          grid[key(i, j, k)].push_back(static_cast<index_t>(t));
  }
  const double bound2 = limit * limit * (1.0 + 1e-9);
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (used[v]) continue;
    const vec3& p = mesh.positions[v];
    const auto it = grid.find(key(cell_of(p.x), cell_of(p.y), cell_of(p.z)));
    bool near = false;
    if (it != grid.end())
      for (index_t t : it->second) {
        const auto& tr = tris[t];
        if (dist2_point_triangle(p, mesh.positions[tr[0]], mesh.positions[tr[1]], mesh.positions[tr[2]]) <= bound2) {
          near = true;
          break;
        }
      }
    if (!near)
      throw Error(ErrorCode::Internal, "flatten_bricks: dropped vertex " + std::to_string(v) + " at (" +
                                           std::to_string(p.x) + ", " + std::to_string(p.y) + ", " +
                                           std::to_string(p.z) + ") is farther than " + std::to_string(limit) +
                                           " from the new triangles");
  }
}
#endif

using EdgePair = std::pair<index_t, index_t>;
const auto first_of = [](const EdgePair& e) { return e.first; };
const auto second_of = [](const EdgePair& e) { return e.second; };


// The mesh with these triangles and the vertices they use, in their order
// (with their normals, if any).
Mesh with_triangles(const Mesh& mesh, const std::vector<Mesh::Triangle>& tris) {
  Mesh out;
  std::vector<index_t> remap(mesh.positions.size(), static_cast<index_t>(-1));
  for (const auto& t : tris)
    for (index_t v : t) remap[v] = 0;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v)
    if (remap[v] == 0) {
      remap[v] = static_cast<index_t>(out.positions.size());
      out.positions.push_back(mesh.positions[v]);
      if (!mesh.normals.empty()) out.normals.push_back(mesh.normals[v]);
    }
  out.triangles.reserve(tris.size());
  for (const auto& t : tris) out.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
  return out;
}

// The triangles around each vertex v with keep(v), as offsets `start`
// (nv + 1 entries) into `around`; in parallel, so the order of a vertex's
// triangles depends on the threads (callers only look for one triangle or
// count distinct owners).
template <class Keep>
void triangles_around(const Mesh& mesh, const Keep& keep, std::vector<index_t>& start, std::vector<index_t>& around) {
  const std::size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  start.assign(nv + 1, 0);
  tbb::parallel_for(std::size_t(0), nt, [&](std::size_t t) {
    for (index_t v : mesh.triangles[t])
      if (keep(v)) std::atomic_ref<index_t>(start[v + 1]).fetch_add(1, std::memory_order_relaxed);
  });
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  around.resize(start[nv]);
  std::vector<index_t> fill(start.begin(), start.end() - 1);
  tbb::parallel_for(std::size_t(0), nt, [&](std::size_t t) {
    for (index_t v : mesh.triangles[t])
      if (keep(v)) around[std::atomic_ref<index_t>(fill[v]).fetch_add(1, std::memory_order_relaxed)] = static_cast<index_t>(t);
  });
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
  // Feature nodes (some vertex is a feature vertex): the triangles split by
  // the sharp edges between feature vertices into flat discs (patches), each
  // with its own loop; `loop` and `normal` above are unused then.
  struct Patch {
    std::vector<index_t> loop;
    std::vector<char> sharp;  // per loop position i: edge (loop[i], loop[i+1]) is a sharp edge inside the node
    std::vector<char> must;   // per loop position: a vertex the node's structure keeps (corner, patches meeting)
    vec3 normal{0.0};
  };
  std::vector<Patch> patches;
  std::vector<index_t> verts;  // every vertex of its triangles
  std::vector<index_t> kept;   // the loop's kept vertices when last triangulated
  std::vector<index_t> keeps;  // a flat node: the vertices it keeps (incremental rounds)
  // Dropped loop vertices near this node's new triangles (`covered`), and
  // those that are not, which another node using them must cover (`pending`).
  std::vector<index_t> covered, pending;
  std::vector<Mesh::Triangle> out;
  std::vector<std::pair<std::uint32_t, index_t>> held;  // (triangle of `out`, dropped vertex within the limit of it; see Carried)
};

struct Scratch {
  std::unique_ptr<GradientEvaluator> ge;
  std::vector<std::uint32_t> stamp;  // per vertex: the last analysis that saw it
  std::uint32_t mark = 0;
  std::vector<std::pair<index_t, index_t>> boundary;
  std::vector<vec2> pts2;
  std::vector<vec3> probes, samples, grads;
  std::vector<double> values;
  std::vector<index_t> twin;    // per local half-edge: its twin's local half-edge, or -1
  std::vector<index_t> parent;  // union-find over local triangles
  std::vector<index_t> patch_of, root_patch, sharp_degree, on_loops;
  std::vector<std::vector<std::size_t>> loops;  // edge_loops output
  std::vector<vec3> tri_normal;
  std::vector<index_t> local;  // per vertex: its index in the analysed node's vertex list (valid where stamped)
  std::vector<index_t> out_start, out_fill, out_he, he_to;  // a node's half-edges by start vertex, and their ends
  std::vector<NearTriangle> near;  // a tested node's new triangles (surface -> mesh)
};

}  // namespace

Mesh flatten_bricks(const Mesh& mesh, const std::vector<std::uint64_t>& keys, const Lattice& lat,
                    const FlattenOptions& o, const std::function<const Tape*(std::int64_t)>& tape_of,
                    ProgressReporter& progress, FlattenStats* stats, Carried* carried) {
  FlattenStats st;
  const std::size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  if (nt == 0 || keys.size() != nv || !(o.max_error > 0.0)) {
    if (stats) *stats = st;
    if (carried) carried->assign(nt, {});
    return mesh;
  }
  const std::int64_t B = o.brick;
  constexpr std::int64_t kMinNode = 2;
  const auto& nb = o.bricks;
  // (Per-vertex and per-triangle arrays left uninitialized: every entry is
  // written by a parallel loop, which also takes the first-touch page faults.)
  std::unique_ptr<KeyEdge[]> where(new KeyEdge[nv]);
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
    return common_face_planes(where[a], where[b], n.lo, {n.lo[0] + n.size, n.lo[1] + n.size, n.lo[2] + n.size});
  };

  // Triangle centroids in lattice units (a marching-cubes triangle lies in
  // one cell and never in one of its faces, so its centroid names the cell);
  // computed when needed rather than stored (large meshes: memory traffic).
  const auto cen = [&](std::size_t t) {
    const auto& tr = mesh.triangles[t];
    const vec3 c = (mesh.positions[tr[0]] + mesh.positions[tr[1]] + mesh.positions[tr[2]]) / 3.0;
    return vec3((c - lat.origin) / lat.h);
  };
  std::unique_ptr<std::int64_t[]> brick_of(new std::int64_t[nt]);
  tbb::parallel_for(std::size_t(0), nt, [&](std::size_t t) {
    const vec3 c = cen(t);
    std::int64_t b[3];
    for (int d = 0; d < 3; ++d)
      b[d] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(c[d] / static_cast<double>(B))), 0,
                                      nb[static_cast<std::size_t>(d)] - 1);
    brick_of[t] = (b[2] * nb[1] + b[1]) * nb[0] + b[0];
  });
  // The triangles of each brick, bricks in order, triangles in their order.
  // The triangles come nearly in brick order (merged brick by brick): runs of
  // one brick, each run's node by a search, then every run copied into its
  // node's list in parallel.
  const std::vector<std::uint32_t> run_start =
      parallel_filter(nt, [&](std::size_t t) { return t == 0 || brick_of[t] != brick_of[t - 1]; });
  const std::size_t n_runs = run_start.size();
  std::vector<std::int64_t> distinct(n_runs);
  for (std::size_t r = 0; r < n_runs; ++r) distinct[r] = brick_of[run_start[r]];
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  std::vector<Node> nodes(distinct.size());
  std::vector<std::uint32_t> run_node(n_runs);
  std::vector<index_t> run_offset(n_runs);
  tbb::parallel_for(std::size_t(0), n_runs, [&](std::size_t r) {
    run_node[r] = static_cast<std::uint32_t>(
        std::lower_bound(distinct.begin(), distinct.end(), brick_of[run_start[r]]) - distinct.begin());
  });
  std::vector<index_t> node_size(distinct.size(), 0);
  for (std::size_t r = 0; r < n_runs; ++r) {
    const std::size_t end = r + 1 < n_runs ? run_start[r + 1] : nt;
    run_offset[r] = node_size[run_node[r]];
    node_size[run_node[r]] += static_cast<index_t>(end - run_start[r]);
  }
  tbb::parallel_for(std::size_t(0), distinct.size(), [&](std::size_t i) {
    Node& n = nodes[i];
    n.brick = distinct[i];
    std::int64_t id = n.brick;
    n.lo[0] = (id % nb[0]) * B;
    id /= nb[0];
    n.lo[1] = (id % nb[1]) * B;
    n.lo[2] = (id / nb[1]) * B;
    n.size = B;
    n.tris.resize(node_size[i]);
  });
  std::vector<std::uint32_t> node_of(nt);  // the current (unsplit) node of each triangle (see n_users)
  tbb::parallel_for(std::size_t(0), n_runs, [&](std::size_t r) {
    const std::size_t end = r + 1 < n_runs ? run_start[r + 1] : nt;
    auto& tris = nodes[run_node[r]].tris;
    for (std::size_t t = run_start[r], q = run_offset[r]; t < end; ++t, ++q) {
      node_of[t] = run_node[r];
      tris[q] = static_cast<index_t>(t);
    }
  });
  progress.check();

  tbb::enumerable_thread_specific<Scratch> scratch;
  // The triangles around each vertex of bricks holding feature vertices
  // (filled below, before the first analysis).
  std::vector<index_t> adj_start, adj;
  const auto is_feature = [&](index_t v) { return o.flags && v < o.flags->size() && (*o.flags)[v] != 0; };
  // Feature node candidate: every vertex with axis 3 is a feature vertex; the
  // triangles, cut along the sharp edges between feature vertices, form at
  // most kMaxPatches discs, each with one loop and its normals inside a cone,
  // and no sharp edge has the same disc on both sides. Its triangles may
  // reach out of the node (fans around feature points are flipped across
  // cells), so its boundary is found from the edges' twins, not from faces.
  constexpr std::size_t kMaxPatches = 8;
  const auto analyze_feature = [&](Node& n, Scratch& s) {
    const std::size_t F = n.tris.size();
    s.tri_normal.resize(F);
    s.parent.resize(F);
    s.twin.resize(3 * F);
    if (s.local.size() != nv) s.local.resize(nv);
    const std::uint32_t mark = ++s.mark;
    n.verts.clear();
    for (std::size_t i = 0; i < F; ++i) {
      const auto& tr = mesh.triangles[n.tris[i]];
      for (int k = 0; k < 3; ++k) {
        const index_t v = tr[k];
        if (where[v].axis == 3 && !is_feature(v)) return;  // a marching-cubes centre vertex
        if (s.stamp[v] != mark) {
          s.stamp[v] = mark;
          s.local[v] = static_cast<index_t>(n.verts.size());
          n.verts.push_back(v);
        }
      }
      const vec3 &p0 = mesh.positions[tr[0]], &p1 = mesh.positions[tr[1]], &p2 = mesh.positions[tr[2]];
      s.tri_normal[i] = glm::cross(p1 - p0, p2 - p0);
      s.parent[i] = static_cast<index_t>(i);
    }
    // Half-edge 3i + k runs from corner k to corner k + 1 of triangle i; its
    // twin, if in the node, is the half-edge back among those leaving its
    // end (the mesh is a closed 2-manifold: each directed edge is in one
    // triangle), found from the node's half-edges listed per start vertex.
    constexpr index_t kNone = static_cast<index_t>(-1);
    const std::size_t nl = n.verts.size();
    s.out_start.assign(nl + 1, 0);
    s.he_to.resize(3 * F);
    for (std::size_t i = 0; i < F; ++i) {
      const auto& tr = mesh.triangles[n.tris[i]];
      for (int k = 0; k < 3; ++k) {
        ++s.out_start[s.local[tr[k]] + 1];
        s.he_to[3 * i + static_cast<std::size_t>(k)] = tr[(k + 1) % 3];
      }
    }
    for (std::size_t v = 0; v < nl; ++v) s.out_start[v + 1] += s.out_start[v];
    s.out_fill.assign(s.out_start.begin(), s.out_start.end() - 1);
    s.out_he.resize(3 * F);
    for (std::size_t i = 0; i < F; ++i) {
      const auto& tr = mesh.triangles[n.tris[i]];
      for (int k = 0; k < 3; ++k)
        s.out_he[s.out_fill[s.local[tr[k]]]++] = static_cast<index_t>(3 * i + static_cast<std::size_t>(k));
    }
    for (std::size_t i = 0; i < F; ++i) {
      const auto& tr = mesh.triangles[n.tris[i]];
      for (int k = 0; k < 3; ++k) {
        const index_t from = tr[k], l = s.local[tr[(k + 1) % 3]];
        index_t t = kNone;
        for (index_t q = s.out_start[l]; q < s.out_start[l + 1]; ++q)
          if (s.he_to[s.out_he[q]] == from) t = s.out_he[q];
        s.twin[3 * i + static_cast<std::size_t>(k)] = t;
      }
    }
    const auto head = [&](index_t e) { return mesh.triangles[n.tris[e / 3]][e % 3]; };
    const auto tail = [&](index_t e) { return mesh.triangles[n.tris[e / 3]][(e % 3 + 1) % 3]; };
    const auto find = [&](index_t x) {
      while (s.parent[x] != x) x = s.parent[x] = s.parent[s.parent[x]];
      return x;
    };
    const auto sharp = [&](index_t e, index_t r) {
      if (!is_feature(head(e)) || !is_feature(tail(e))) return false;
      const vec3 &m0 = s.tri_normal[e / 3], &m1 = s.tri_normal[r / 3];
      return !(glm::dot(m0, m1) >= o.cos_sharp * glm::length(m0) * glm::length(m1));
    };
    const auto n_half = static_cast<index_t>(3 * F);
    for (index_t e = 0; e < n_half; ++e)
      if (const index_t r = s.twin[e]; r != kNone && e < r && !sharp(e, r)) s.parent[find(e / 3)] = find(r / 3);
    // Patches numbered in the order of their first triangle (deterministic).
    auto& patch_of = s.patch_of;
    patch_of.assign(F, kNone);
    auto& root_patch = s.root_patch;
    root_patch.assign(F, kNone);
    n.patches.clear();
    for (std::size_t i = 0; i < F; ++i) {
      const index_t r = find(static_cast<index_t>(i));
      if (root_patch[r] == kNone) {
        if (n.patches.size() == kMaxPatches) return;
        root_patch[r] = static_cast<index_t>(n.patches.size());
        n.patches.emplace_back();
      }
      patch_of[i] = root_patch[r];
      n.patches[patch_of[i]].normal += s.tri_normal[i];
    }
    for (auto& p : n.patches) {
      const double len = glm::length(p.normal);
      if (!(len > 0.0)) return;
      p.normal /= len;
    }
    for (std::size_t i = 0; i < F; ++i) {
      const vec3& m = s.tri_normal[i];
      if (!(glm::dot(m, n.patches[patch_of[i]].normal) >= o.cos_cone * glm::length(m))) return;
    }
    // Loop edges of each patch: no twin in the node, or a twin in another
    // patch (a sharp edge). Per vertex: the loops through it and its sharp
    // edges.
    struct LoopEdge {
      index_t a, b;
      bool sharp;
      bool operator<(const LoopEdge& o) const { return a < o.a; }
    };
    std::vector<std::vector<LoopEdge>> edges(n.patches.size());
    auto& sharp_degree = s.sharp_degree;  // one entry per sharp edge end
    sharp_degree.clear();
    for (index_t e = 0; e < n_half; ++e) {
      const index_t r = s.twin[e];
      const index_t p = patch_of[e / 3];
      if (r != kNone && patch_of[r / 3] == p) continue;  // inside the patch
      if (r != kNone && !sharp(e, r)) return;            // cannot happen (joined above); be safe
      edges[p].push_back({head(e), tail(e), r != kNone});
      if (r != kNone && e < r) {
        sharp_degree.push_back(head(e));
        sharp_degree.push_back(tail(e));
      }
    }
    std::sort(sharp_degree.begin(), sharp_degree.end());
    const auto degree = [&](index_t v) {
      return static_cast<int>(std::upper_bound(sharp_degree.begin(), sharp_degree.end(), v) -
                              std::lower_bound(sharp_degree.begin(), sharp_degree.end(), v));
    };
    auto& on_loops = s.on_loops;  // every loop vertex once per patch
    on_loops.clear();
    for (std::size_t p = 0; p < n.patches.size(); ++p) {
      auto& b = edges[p];
      // A disc: V - E + F = 1 with E = (3F + loop edges) / 2, one loop.
      std::size_t fp = 0, vp = 0;
      const std::uint32_t pm = ++s.mark;
      for (std::size_t i = 0; i < F; ++i) {
        if (patch_of[i] != p) continue;
        ++fp;
        for (index_t v : mesh.triangles[n.tris[i]])
          if (s.stamp[v] != pm) {
            s.stamp[v] = pm;
            ++vp;
          }
      }
      if (b.size() < 3 || (3 * fp + b.size()) % 2 != 0) return;
      if (static_cast<std::int64_t>(vp) - static_cast<std::int64_t>((3 * fp + b.size()) / 2) +
              static_cast<std::int64_t>(fp) != 1)
        return;
      std::sort(b.begin(), b.end());
      if (!edge_loops(b, [](const LoopEdge& e) { return e.a; }, [](const LoopEdge& e) { return e.b; }, s.loops) ||
          s.loops.size() != 1)
        return;
      auto& P = n.patches[p];
      for (std::size_t e : s.loops[0]) {
        P.loop.push_back(b[e].a);
        P.sharp.push_back(b[e].sharp);  // a twin in the node is in another patch: sharp
      }
      on_loops.insert(on_loops.end(), P.loop.begin(), P.loop.end());
    }
    std::sort(on_loops.begin(), on_loops.end());
    for (auto& P : n.patches) {
      P.must.resize(P.loop.size());
      for (std::size_t i = 0; i < P.loop.size(); ++i) {
        const index_t v = P.loop[i];
        const int pc = static_cast<int>(std::upper_bound(on_loops.begin(), on_loops.end(), v) -
                                        std::lower_bound(on_loops.begin(), on_loops.end(), v));
        const int sd = degree(v);
        // Droppable: inside one patch's loop without sharp edges, or inside
        // a chain between exactly two patches.
        P.must[i] = !((pc == 1 && sd == 0) || (pc == 2 && sd == 2));
      }
    }
    n.candidate = true;
  };
  // Candidate: the node's triangles form one disc bounded by one loop on the
  // node's boundary, with every normal inside a cone.
  const auto analyze = [&](std::size_t index) {
    Node& n = nodes[index];
    n.candidate = false;
    n.patches.clear();
    Scratch& s = scratch.local();
    if (s.stamp.size() != nv) s.stamp.assign(nv, 0);
    const std::uint32_t mark = ++s.mark;
    auto& boundary = s.boundary;
    boundary.clear();
    n.verts.clear();
    // A feature vertex anywhere: a feature node. Otherwise every vertex must
    // be a lattice-edge vertex inside the node.
    const auto rest_has_feature = [&](std::size_t from) {
      for (std::size_t i = from; i < n.tris.size(); ++i)
        for (index_t v : mesh.triangles[n.tris[i]])
          if (is_feature(v)) return true;
      return false;
    };
    const std::array<std::int64_t, 3> n_hi{n.lo[0] + n.size, n.lo[1] + n.size, n.lo[2] + n.size};
    const auto common = [&](const KeyEdge& wa, const KeyEdge& wb) { return common_face_planes(wa, wb, n.lo, n_hi); };
    s.tri_normal.resize(n.tris.size());
    vec3 nrm(0.0);
    for (std::size_t i = 0; i < n.tris.size(); ++i) {
      const auto& tr = mesh.triangles[n.tris[i]];
      const KeyEdge* w[3];
      for (int k = 0; k < 3; ++k) {
        const index_t v = tr[k];
        if (is_feature(v)) return analyze_feature(n, s);
        w[k] = &where[v];
        bool bad = w[k]->axis == 3;  // a centre vertex: stays fine
        for (unsigned d = 0; d < 3 && !bad; ++d) {
          const std::int64_t hi = w[k]->c[d] + (d == w[k]->axis ? 1 : 0);
          bad = w[k]->c[d] < n.lo[d] || hi > n.lo[d] + n.size;  // not inside the node
        }
        if (bad) {
          if (rest_has_feature(i)) analyze_feature(n, s);
          return;
        }
        if (s.stamp[v] != mark) {
          s.stamp[v] = mark;
          n.verts.push_back(v);
        }
      }
      // A marching-cubes edge lies in a face of the node exactly when it
      // is on the boundary of the node's triangles (it then belongs to a
      // cell face shared with a cell outside; no triangle lies in a face).
      for (int k = 0; k < 3; ++k)
        if (common(*w[k], *w[(k + 1) % 3]) > 0) boundary.emplace_back(tr[k], tr[(k + 1) % 3]);
      const vec3 &p0 = mesh.positions[tr[0]], &p1 = mesh.positions[tr[1]], &p2 = mesh.positions[tr[2]];
      s.tri_normal[i] = glm::cross(p1 - p0, p2 - p0);
      nrm += s.tri_normal[i];
    }
    const double len = glm::length(nrm);
    if (!(len > 0.0)) return;
    nrm /= len;
    for (const vec3& m : s.tri_normal)
      if (!(glm::dot(m, nrm) >= o.cos_cone * glm::length(m))) return;
    // Every interior edge is shared by two triangles (the marching-cubes
    // mesh is a closed 2-manifold), so E = (3F + boundary) / 2.
    const std::size_t n_edges = (3 * n.tris.size() + boundary.size()) / 2;
    // A disc: V - E + F = 1, and one loop through all boundary edges.
    if (static_cast<std::int64_t>(n.verts.size()) - static_cast<std::int64_t>(n_edges) +
            static_cast<std::int64_t>(n.tris.size()) != 1 || boundary.size() < 3)
      return;
    std::sort(boundary.begin(), boundary.end());
    if (!edge_loops(boundary, first_of, second_of, s.loops) || s.loops.size() != 1) return;
    n.loop.clear();
    for (std::size_t e : s.loops[0]) n.loop.push_back(boundary[e].first);
    n.normal = nrm;
    n.candidate = true;
  };
  // Replace the nodes `which` by their non-empty children, appended in
  // that order (to be analyzed). Which child holds a triangle (its centroid)
  // is found in parallel: that is most of the cost.
  std::vector<std::array<std::vector<index_t>, 8>> kid_tris;
  const auto split = [&](const std::vector<std::uint32_t>& which) {
    kid_tris.resize(std::max(kid_tris.size(), which.size()));
    tbb::parallel_for(std::size_t(0), which.size(), [&](std::size_t k) {
      const Node& n = nodes[which[k]];
      const std::int64_t half = n.size / 2;
      for (auto& v : kid_tris[k]) v.clear();
      for (index_t t : n.tris) {
        int c = 0;
        const vec3 ct = cen(t);
        for (int d = 0; d < 3; ++d)
          if (ct[d] >= static_cast<double>(n.lo[static_cast<std::size_t>(d)] + half)) c |= 1 << d;
        kid_tris[k][static_cast<std::size_t>(c)].push_back(t);
      }
    });
    for (std::size_t k = 0; k < which.size(); ++k) {
      const std::size_t i = which[k];
      const std::int64_t half = nodes[i].size / 2;
      for (int c = 0; c < 8; ++c) {
        auto& tris = kid_tris[k][static_cast<std::size_t>(c)];
        if (tris.empty()) continue;
        Node kid;
        for (int d = 0; d < 3; ++d)
          kid.lo[static_cast<std::size_t>(d)] = nodes[i].lo[static_cast<std::size_t>(d)] + ((c >> d) & 1) * half;
        kid.size = half;
        kid.brick = nodes[i].brick;
        kid.tris.assign(tris.begin(), tris.end());
        for (index_t t : kid.tris) node_of[t] = static_cast<std::uint32_t>(nodes.size());
        nodes.push_back(std::move(kid));
      }
      nodes[i].state = Node::Split;
      release(nodes[i].tris);
      release(nodes[i].out);
      release(nodes[i].held);
      release(nodes[i].patches);
    }
  };
  // Analyze nodes [first, end); non-candidates above the smallest size are
  // split into their eight children (appended and analyzed in turn).
  const auto settle = [&](std::size_t first) {
    while (first < nodes.size()) {
      const std::size_t end = nodes.size();
      tbb::parallel_for(first, end, [&](std::size_t i) { analyze(i); });
      std::vector<std::uint32_t> to_split;
      for (std::size_t i = first; i < end; ++i) {
        if (nodes[i].candidate) {
          nodes[i].state = Node::Flat;
        } else if (nodes[i].size > kMinNode) {
          to_split.push_back(static_cast<std::uint32_t>(i));
        } else {
          nodes[i].state = Node::Fine;
        }
      }
      split(to_split);
      first = end;
    }
  };
  // The triangles around each vertex of a brick holding feature vertices
  // (every later feature node's loop is made of those), to count the nodes
  // using a loop vertex.
  {
    std::vector<char> watched(nv, 0);
    std::atomic<bool> any{false};
    tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t i) {
      const Node& n = nodes[i];
      bool feature = false;
      for (index_t t : n.tris)
        for (index_t v : mesh.triangles[t]) feature = feature || is_feature(v);
      if (!feature) return;
      any.store(true, std::memory_order_relaxed);
      for (index_t t : n.tris)
        for (index_t v : mesh.triangles[t]) std::atomic_ref<char>(watched[v]).store(1, std::memory_order_relaxed);
    });
    if (any) triangles_around(mesh, [&](index_t v) { return watched[v] != 0; }, adj_start, adj);
  }
  settle(0);
  for (const Node& n : nodes) st.candidates += n.state == Node::Flat ? 1 : 0;

  // Rounds: triangulate each flat node's loop of kept vertices and test it;
  // a node that fails is split (or stays fine), which keeps more vertices of
  // its neighbours, until nothing changes.
  std::vector<char> kept(nv, 0), is_pending(nv, 0), touched(nv, 0);
  // Per vertex: its kept state flipped in this round's update (a flat node
  // none of whose loop vertices flipped has the same kept loop as when it
  // last passed, and is not tested again).
  std::vector<char> changed(nv, 0), next_kept;
  bool changed_everywhere = false;  // `changed` written for every vertex (a full round): cleared in full
  const double limit = 0.9 * o.max_error;
  const double cell = lat.h[0];
  const double max_edge2 = o.max_edge > 0.0 ? o.max_edge * o.max_edge : 0.0;
  // Distinct nodes using v (at most 3 counted).
  const auto n_users = [&](index_t v) {
    std::uint32_t seen[2];
    int k = 0;
    for (index_t q = adj_start[v]; q < adj_start[v + 1]; ++q) {
      const std::uint32_t u = node_of[adj[q]];
      if ((k > 0 && seen[0] == u) || (k > 1 && seen[1] == u)) continue;
      if (k == 2) return 3;
      seen[k++] = u;
    }
    return k;
  };

  // Triangulate the kept vertices `poly` of a loop in the plane of `nrm` and
  // test the triangles (appended to `tris`, their sample points to
  // s.samples). Feature loops run through vertices off the node's faces:
  // the face-plane rules hold between marching-cubes vertices only.
  const auto triangulate_loop = [&](const std::vector<index_t>& poly, const vec3& nrm, const Node& n, bool feature,
                                    Scratch& s, std::vector<Mesh::Triangle>& tris) {
    if (poly.size() < 3) return false;
    const auto [u, w] = plane_axes(nrm);
    s.pts2.resize(poly.size());
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const vec3& p = mesh.positions[poly[i]];
      s.pts2[i] = {glm::dot(p, u), glm::dot(p, w)};
    }
    // The kept vertices must still turn around the normal the way the loop
    // does (a chord across a bulging run can reverse a small polygon; the
    // triangulation would then face the other way along the loop).
    double area2 = 0.0;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const vec2 &p = s.pts2[i], &q = s.pts2[(i + 1) % poly.size()];
      area2 += p.x * q.y - p.y * q.x;
    }
    if (!(area2 > 0.0)) return false;
    std::vector<Mesh::Triangle> local;
    try {
      local = triangulate_polygon(std::vector<std::vector<vec2>>{s.pts2});
    } catch (const Error&) {
      return false;  // the projected loop is not simple
    }
    const std::size_t m = poly.size();
    const auto boundary_edge = [&](index_t i, index_t j) {
      const index_t d = i > j ? i - j : j - i;
      return d == 1 || d == m - 1;
    };
    for (auto& t : local) {
      const index_t a = poly[t[0]], c1 = poly[t[1]], c2 = poly[t[2]];
      const vec3 &pa = mesh.positions[a], &pb = mesh.positions[c1], &pc = mesh.positions[c2];
      const vec3 tn = glm::cross(pb - pa, pc - pa);
      const double tl = glm::length(tn);
      const double e2 = std::max({glm::dot(pb - pa, pb - pa), glm::dot(pc - pb, pc - pb), glm::dot(pa - pc, pa - pc)});
      if (!(tl > 1e-9 * e2) || !(glm::dot(tn, nrm) >= 0.5 * tl)) return false;
      if (max_edge2 > 0.0 && e2 > max_edge2) return false;
      // No diagonal inside a face plane of the node (so no triangle in
      // one either); a boundary chord lies in exactly one face (in two it
      // would run along a node edge, shared by four nodes).
      for (int k = 0; k < 3; ++k) {
        const index_t p = poly[t[k]], q = poly[t[(k + 1) % 3]];
        if (feature && (where[p].axis == 3 || where[q].axis == 3)) continue;
        const int both = common_planes(p, q, n);
        if (boundary_edge(t[k], t[(k + 1) % 3]) ? (feature ? both > 1 : both != 1) : both != 0) return false;
      }
      // The centroid (tested first), the edge midpoints, the centres of the
      // corner sub-triangles, points just inside each edge and next to each
      // corner, and a barycentric grid of about two cells' spacing on large
      // triangles.
      s.probes.push_back((pa + pb + pc) / 3.0);
      const vec3* c[3] = {&pa, &pb, &pc};
      for (int k = 0; k < 3; ++k) {
        const vec3 &p = *c[k], &q = *c[(k + 1) % 3], &r = *c[(k + 2) % 3];
        // (A diagonal's midpoint once, from the side where it runs forward.)
        if (boundary_edge(t[k], t[(k + 1) % 3]) || t[k] < t[(k + 1) % 3]) s.samples.push_back(0.5 * (p + q));
        s.samples.push_back(0.5 * p + 0.25 * (q + r));
        s.samples.push_back(0.45 * (p + q) + 0.1 * r);
        s.samples.push_back(0.9 * p + 0.05 * (q + r));
      }
      const int g = std::min(8, static_cast<int>(std::ceil(std::sqrt(e2) / (2.0 * cell))));
      if (g > 2)
        for (int i = 1; i < g; ++i)
          for (int j = 1; i + j < g; ++j)
            s.samples.push_back(pa + (double(i) / g) * (pb - pa) + (double(j) / g) * (pc - pa));
      tris.push_back({a, c1, c2});
    }
    return true;
  };

  // The rounds after the sixth are incremental: their work is proportional
  // to what changed (a cascade of failures, each making a neighbour keep more
  // vertices and fail in turn, can take a hundred rounds with one node
  // failing in each: the drill part at a cell of 0.2 and max_error 0.0492,
  // 123 rounds, 0.45-0.67 s when every round went over every node). What a round
  // decides is the same either way: the kept vertices are counted per
  // vertex and updated from the nodes that changed; only nodes with a loop
  // vertex whose kept state flipped, and new nodes, are tested (the others
  // would find their kept loop unchanged); covering nodes of a pending
  // vertex are among the nodes around it; a repeated directed edge that
  // fails a node involves a triangle new in this round (otherwise it was
  // there in the round before and failed the node then). Debug builds check
  // each against the full computation.
  std::vector<char> failed;
  std::vector<index_t> fadj_start, fadj;  // every vertex's triangles (incremental rounds)
  std::vector<int> keep_count;            // per vertex: keeping nodes (a Fine node once per use)
  std::vector<std::uint32_t> vmark, nmark;  // per vertex / node: the last round that saw it
  std::vector<std::uint32_t> last_failed, test_set, around;
  std::vector<index_t> touched_v, flipped;
  std::size_t fresh_from = 0;  // nodes [fresh_from, size) are new since the round before
  bool counting = false;       // keep_count is up to date (the incremental rounds have begun)
  // The distinct current nodes with a fine triangle at v (a node's loop and
  // new triangles use only vertices of its fine triangles).
  const auto nodes_around = [&](index_t v, std::vector<std::uint32_t>& out) {
    out.clear();
    for (index_t q = fadj_start[v]; q < fadj_start[v + 1]; ++q) {
      const std::uint32_t m = node_of[fadj[q]];
      if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
    }
  };
  // What node n keeps: f(v) for each kept vertex (a Fine node: every vertex
  // of its triangles, once per triangle).
  const auto each_kept = [&](const Node& n, auto&& f) {
    if (n.state == Node::Fine) {
      for (index_t t : n.tris)
        for (index_t v : mesh.triangles[t]) f(v);
    } else if (n.state == Node::Flat && n.patches.empty()) {
      for (index_t v : n.loop)
        if (planes(v, n) >= 2) f(v);
    } else if (n.state == Node::Flat) {
      // A feature node keeps a loop vertex where the node's structure
      // needs it, on a node edge, where three or more nodes meet, and
      // where its loop passes from one neighbour (or the inside of a
      // chain) to another: between two kept vertices a loop then runs
      // along one neighbour only, which keeps the same two vertices.
      for (const auto& P : n.patches) {
        const std::size_t m = P.loop.size();
        for (std::size_t i = 0; i < m; ++i) {
          const index_t v = P.loop[i];
          const std::size_t ip = (i + m - 1) % m;
          // (With two users, both of its boundary edges are shared with
          // the other one.)
          if (P.must[i] || P.sharp[ip] != P.sharp[i] || (where[v].axis < 3 && planes(v, n) >= 2) ||
              (!P.sharp[i] && n_users(v) >= 3))
            f(v);
        }
      }
    }
  };
  const auto full_keep = [&](std::vector<char>& out) {
    std::fill(out.begin(), out.end(), 0);
    tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t ni) {
      each_kept(nodes[ni], [&](index_t v) { std::atomic_ref<char>(out[v]).store(1, std::memory_order_relaxed); });
    });
  };
  // The kept vertices of a flat node's loop (a feature node: of each
  // patch's loop, each followed by -1); a node whose list is unchanged since
  // it passed (none of its loop vertices flipped: `changed`) is not tested
  // again.
  const auto kept_loops = [&](const Node& n) {
    std::vector<index_t> all;
    if (n.patches.empty()) {
      for (index_t v : n.loop)
        if (kept[v]) all.push_back(v);
    }
    for (const auto& P : n.patches) {
      for (index_t v : P.loop)
        if (kept[v]) all.push_back(v);
      all.push_back(static_cast<index_t>(-1));
    }
    return all;
  };
  // Node m fails this round: its new triangles and what they answered for go.
  const auto fail_node = [&](std::size_t m) {
    failed[m] = 1;
    nodes[m].out.clear();
    nodes[m].held.clear();
    nodes[m].covered.clear();
    nodes[m].pending.clear();
  };
  // Triangulate and test flat node ni with the current kept vertices.
  const auto test_node = [&](std::size_t ni) {
    Node& n = nodes[ni];
    if (n.state != Node::Flat) return;
    const bool feature = !n.patches.empty();
    if (!n.out.empty()) {  // passed before: unchanged unless a loop vertex flipped
      const auto flipped_in = [&](const std::vector<index_t>& loop) {
        return std::any_of(loop.begin(), loop.end(), [&](index_t v) { return changed[v] != 0; });
      };
      bool any = n.patches.empty() && flipped_in(n.loop);
      for (std::size_t i = 0; i < n.patches.size() && !any; ++i) any = flipped_in(n.patches[i].loop);
      if (!any) {
#if !defined(NDEBUG) || defined(LIBGEOM_CHECK_INVARIANTS)
        if (kept_loops(n) != n.kept)
          throw Error(ErrorCode::Internal, "flatten_bricks: a node with no flipped loop vertex has changed");
#endif
        return;
      }
    }
    std::vector<index_t> all = kept_loops(n);
    const auto fail = [&] { fail_node(ni); };
    Scratch& s = scratch.local();
    s.probes.clear();
    s.samples.clear();
    std::vector<Mesh::Triangle> tris;
    if (!feature) {
      if (!triangulate_loop(all, n.normal, n, false, s, tris)) return fail();
    } else {
      // (One kept loop per patch in `all`, each ended by -1.)
      std::vector<index_t> poly;
      std::size_t patch = 0;
      for (index_t v : all) {
        if (v != static_cast<index_t>(-1)) {
          poly.push_back(v);
          continue;
        }
        if (!triangulate_loop(poly, n.patches[patch++].normal, n, true, s, tris)) return fail();
        poly.clear();
      }
    }
    // Surface -> mesh: the dropped fine vertices lie on the surface; each
    // must be within the limit of some new triangle (the one that was
    // last found first: neighbouring vertices share it). In a feature
    // node, a dropped loop vertex is shared with the node across its
    // run, which replaces the run by the same chord, and where the run
    // bends round the end of a sharp chain (a box edge leaving the node)
    // the surface there is under that node's triangles instead: it is
    // left pending, to be covered by a node that uses it. (Smooth nodes
    // keep the strict test: their runs bend with the surface, and a
    // vertex off the chord there is off both nodes' triangles.)
    if (s.stamp.size() != nv) s.stamp.assign(nv, 0);
    const std::uint32_t on_loop = ++s.mark;
    if (!feature) {
      for (index_t v : n.loop) s.stamp[v] = on_loop;
    } else {
      for (const auto& P : n.patches)
        for (index_t v : P.loop) s.stamp[v] = on_loop;
    }
    std::vector<index_t> covered, pending;
    std::vector<std::pair<std::uint32_t, index_t>> held;
    std::size_t hit = 0;
    s.near.clear();
    for (const auto& t : tris) s.near.emplace_back(mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]);
    for (index_t v : n.verts) {
      if (kept[v]) continue;
      const vec3& p = mesh.positions[v];
      bool near = false;
      for (std::size_t q = 0; q < tris.size() && !near; ++q) {
        const std::size_t t = (hit + q) % tris.size();
        if (s.near[t].within(p, limit * limit)) {
          near = true;
          hit = t;
        }
      }
      if (near) {
        // Held for the collapses (see Carried): the vertices on every
        // other lattice line across the surface, about one per 2 x 2
        // cells, and all off the lattice edges (feature vertices).
        const KeyEdge& w = where[v];
        if (w.axis == 3 || (w.c[(w.axis + 1) % 3] % 2 == 0 && w.c[(w.axis + 2) % 3] % 2 == 0))
          held.emplace_back(static_cast<std::uint32_t>(hit), v);
        if (s.stamp[v] == on_loop) covered.push_back(v);
      } else if (feature && s.stamp[v] == on_loop) {
        pending.push_back(v);
      } else {
        return fail();
      }
    }
    // Mesh -> surface: the field at points of the new triangles, with
    // the brick's tape when they are all in the brick (a feature node's
    // triangles may reach into the next one: then the field near the brick
    // when they are within a cell of it, else the whole one).
    std::int64_t tape_id = n.brick;
    const Tape* near = nullptr;
    if (feature) {
      const vec3 blo = lat.origin + lat.h * vec3(double(n.lo[0] / B * B), double(n.lo[1] / B * B), double(n.lo[2] / B * B));
      const Box3 bb(blo, blo + lat.h * double(B));
      const auto inside = [&](const Box3& box) {
        const auto in = [&](const vec3& q) { return box.contains(q); };
        return std::all_of(s.probes.begin(), s.probes.end(), in) && std::all_of(s.samples.begin(), s.samples.end(), in);
      };
      if (!inside(bb)) {
        tape_id = -1;
        // (The samples lie in the hull of mesh vertices, inside the
        // lattice: within a cell of the brick, they are in the box of the
        // field near it, which is the brick's grown by a cell, clipped a
        // cell beyond the lattice.)
        if (o.tape_near && inside(bb.padded(0.999 * lat.h.x))) near = &(*o.tape_near)(n.lo);
      }
    }
    const bool in_plane = !feature && n.size == B && o.planar &&
                          std::binary_search(o.planar->begin(), o.planar->end(), n.brick);
    if (const Tape* tape = in_plane ? nullptr : near ? near : tape_of(tape_id)) {
      if (!s.ge) s.ge = std::make_unique<GradientEvaluator>(*tape);
      else s.ge->set_tape(*tape);
      for (const auto* set : {&s.probes, &s.samples}) {
        s.values.resize(set->size());
        s.grads.resize(set->size());
        s.ge->eval(*set, s.values, s.grads);
        for (std::size_t q = 0; q < set->size(); ++q)
          if (!(std::fabs(s.values[q]) <= limit * glm::length(s.grads[q]))) return fail();
      }
    }
    n.out = std::move(tris);
    n.held = std::move(held);
    n.kept = std::move(all);
    n.covered = std::move(covered);
    n.pending = std::move(pending);
  };
  // Repeated directed edges among the current triangles (flat nodes' new
  // ones, fine nodes' own): calls fail(node) for every feature node in such
  // a group. `only` (may be null): just the groups holding one of these
  // triangles.
  const auto repeated_edges = [&](const std::vector<Mesh::Triangle>* only, auto&& fail) {
    if (only) {
      std::vector<std::uint32_t> group;
      for (const auto& t : *only) {
        for (int k = 0; k < 3; ++k) {
          const index_t x = t[k], y = t[(k + 1) % 3];
          const auto has = [&](const Mesh::Triangle& u) {
            for (int j = 0; j < 3; ++j)
              if (u[j] == x && u[(j + 1) % 3] == y) return true;
            return false;
          };
          group.clear();
          std::size_t members = 0;
          nodes_around(x, around);
          for (const std::uint32_t m : around) {
            const Node& n = nodes[m];
            if (n.state == Node::Flat && !failed[m]) {
              for (const auto& u : n.out)
                if (has(u)) {
                  ++members;
                  if (!n.patches.empty()) group.push_back(m);
                }
            } else if (n.state == Node::Fine) {
              for (index_t q = fadj_start[x]; q < fadj_start[x + 1]; ++q)
                if (node_of[fadj[q]] == m && has(mesh.triangles[fadj[q]])) ++members;
            }
          }
          if (members > 1)
            for (const std::uint32_t m : group) fail(m);
        }
      }
      return;
    }
    // (Every triangle at a vertex of a feature node's new triangles; the
    // edges gathered in parallel, then sorted: the order is the same.)
    std::fill(touched.begin(), touched.end(), 0);
    std::atomic<bool> any{false};
    tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t ni) {
      const Node& n = nodes[ni];
      if (n.state != Node::Flat || failed[ni] || n.patches.empty()) return;
      any.store(true, std::memory_order_relaxed);
      for (const auto& t : n.out)
        for (index_t v : t) std::atomic_ref<char>(touched[v]).store(1, std::memory_order_relaxed);
    });
    if (!any) return;
    using Edge = std::pair<std::uint64_t, std::uint32_t>;  // (directed edge, node)
    tbb::enumerable_thread_specific<std::vector<Edge>> gathered;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nodes.size(), 64), [&](const auto& r) {
      auto& local = gathered.local();
      const auto add = [&](const Mesh::Triangle& t, std::size_t ni) {
        if (!touched[t[0]] && !touched[t[1]] && !touched[t[2]]) return;
        for (int k = 0; k < 3; ++k)
          local.emplace_back((static_cast<std::uint64_t>(t[k]) << 32) | t[(k + 1) % 3], static_cast<std::uint32_t>(ni));
      };
      for (std::size_t ni = r.begin(); ni < r.end(); ++ni) {
        const Node& n = nodes[ni];
        if (n.state == Node::Flat && !failed[ni]) {
          for (const auto& t : n.out) add(t, ni);
        } else if (n.state == Node::Fine) {
          for (index_t t : n.tris) add(mesh.triangles[t], ni);
        }
      }
    });
    std::vector<Edge> edges;
    for (const auto& g : gathered) edges.insert(edges.end(), g.begin(), g.end());
    tbb::parallel_sort(edges.begin(), edges.end());
    for (std::size_t i = 0; i + 1 < edges.size(); ++i) {
      if (edges[i].first != edges[i + 1].first) continue;
      for (std::size_t j = i; j < edges.size() && edges[j].first == edges[i].first; ++j) {
        const Node& n = nodes[edges[j].second];
        if (n.state == Node::Flat && !n.patches.empty() && !failed[edges[j].second]) fail(edges[j].second);
      }
    }
  };
  const auto run_rounds = [&] {
    for (;;) {
      progress.check();
      ++st.rounds;
      // (The first six rounds go over everything: most meshes need at most
      // five, where the incremental set-up, a full count and every vertex's
      // triangles, would not pay.)
      const bool incremental = counting || st.rounds > 6;
      const std::uint32_t stamp = static_cast<std::uint32_t>(st.rounds);
      if (!incremental) {
        next_kept.resize(nv);
        full_keep(next_kept);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 1 << 14), [&](const auto& r) {
          for (std::size_t v = r.begin(); v < r.end(); ++v) changed[v] = next_kept[v] != kept[v] ? 1 : 0;
        });
        kept.swap(next_kept);
        changed_everywhere = true;
      } else {
        // (Only the last round's flips to clear, unless it was a full one.)
        if (changed_everywhere) std::fill(changed.begin(), changed.end(), 0);
        else
          for (index_t v : flipped) changed[v] = 0;
        changed_everywhere = false;
        flipped.clear();
        nmark.resize(nodes.size(), 0);
        if (!counting) {
          // Counts from scratch (and every flat node's kept vertices, to be
          // taken back when it changes).
          counting = true;
          triangles_around(mesh, [](index_t) { return true; }, fadj_start, fadj);
          keep_count.assign(nv, 0);
          vmark.assign(nv, 0);
          tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t ni) {
            Node& n = nodes[ni];
            n.keeps.clear();
            each_kept(n, [&](index_t v) {
              std::atomic_ref<int>(keep_count[v]).fetch_add(1, std::memory_order_relaxed);
              if (n.state == Node::Flat) n.keeps.push_back(v);
            });
          });
          for (std::size_t v = 0; v < nv; ++v)
            if ((keep_count[v] > 0) != (kept[v] != 0)) flipped.push_back(static_cast<index_t>(v));
        } else {
          touched_v.clear();
          const auto count = [&](index_t v, int d) {
            keep_count[v] += d;
            if (vmark[v] != stamp) {
              vmark[v] = stamp;
              touched_v.push_back(v);
            }
          };
          const auto take_back = [&](Node& n) {
            for (index_t v : n.keeps) count(v, -1);
            n.keeps.clear();
          };
          const auto put = [&](Node& n) {
            each_kept(n, [&](index_t v) {
              count(v, 1);
              if (n.state == Node::Flat) n.keeps.push_back(v);
            });
          };
          for (const std::uint32_t ni : last_failed) {
            take_back(nodes[ni]);
            if (nodes[ni].state == Node::Fine) put(nodes[ni]);
          }
          for (std::size_t ni = fresh_from; ni < nodes.size(); ++ni) put(nodes[ni]);
          // A split moves triangles to new nodes, which changes the number
          // of nodes using their vertices (n_users): feature nodes there
          // may keep other vertices now.
          for (std::size_t ni = fresh_from; ni < nodes.size(); ++ni)
            for (index_t t : nodes[ni].tris)
              for (index_t v : mesh.triangles[t])
                for (index_t q = fadj_start[v]; q < fadj_start[v + 1]; ++q) {
                  const std::uint32_t m = node_of[fadj[q]];
                  Node& n = nodes[m];
                  if (m >= fresh_from || n.state != Node::Flat || n.patches.empty() || nmark[m] == stamp) continue;
                  nmark[m] = stamp;
                  take_back(n);
                  put(n);
                }
          for (index_t v : touched_v)
            if ((keep_count[v] > 0) != (kept[v] != 0)) flipped.push_back(v);
        }
        for (index_t v : flipped) {
          kept[v] = keep_count[v] > 0 ? 1 : 0;
          changed[v] = 1;
        }
#if !defined(NDEBUG) || defined(LIBGEOM_CHECK_INVARIANTS)
        std::vector<char> full(nv, 0);
        full_keep(full);
        if (full != kept) throw Error(ErrorCode::Internal, "flatten_bricks: incremental kept vertices differ");
#endif
        // To test: new flat nodes and those with a flipped loop vertex.
        test_set.clear();
        const auto want = [&](std::uint32_t m) {
          if (nodes[m].state != Node::Flat || nmark[m] == stamp + (1u << 31)) return;
          nmark[m] = stamp + (1u << 31);
          test_set.push_back(m);
        };
        for (std::size_t ni = fresh_from; ni < nodes.size(); ++ni) want(static_cast<std::uint32_t>(ni));
        for (index_t v : flipped) {
          nodes_around(v, around);
          for (const std::uint32_t m : around) want(m);
        }
        std::sort(test_set.begin(), test_set.end());
      }
      failed.assign(nodes.size(), 0);
      if (!incremental) {
        tbb::parallel_for(std::size_t(0), nodes.size(), test_node);
      } else {
        tbb::parallel_for(std::size_t(0), test_set.size(), [&](std::size_t i) { test_node(test_set[i]); });
#if !defined(NDEBUG) || defined(LIBGEOM_CHECK_INVARIANTS)
        for (std::size_t ni = 0; ni < nodes.size(); ++ni) {
          const Node& n = nodes[ni];
          if (n.state != Node::Flat || std::binary_search(test_set.begin(), test_set.end(), ni)) continue;
          if (n.out.empty() || kept_loops(n) != n.kept)
            throw Error(ErrorCode::Internal, "flatten_bricks: a node left untested has changed");
        }
#endif
      }
      // Pending vertices: a node passes when every one of its pending
      // vertices is covered by some passing node (this round's or an
      // unchanged one); nodes that do not are failed until that holds for
      // all that are left (the coverage is geometric, so the dropped
      // vertices are then within the limit of the final mesh). The largest
      // such set, found by counting each pending vertex's covering nodes and
      // failing nodes from a work list (the result does not depend on the
      // order).
      std::vector<std::pair<index_t, std::uint32_t>> waiting;  // (pending vertex, node)
      for (std::size_t ni = 0; ni < nodes.size(); ++ni) {
        const Node& n = nodes[ni];
        if (n.state == Node::Flat && !failed[ni])
          for (index_t v : n.pending) waiting.emplace_back(v, static_cast<std::uint32_t>(ni));
      }
      if (!waiting.empty()) {
        std::sort(waiting.begin(), waiting.end());
        for (const auto& [v, ni] : waiting) is_pending[v] = 1;
        const auto slot = [&](index_t v) {
          return static_cast<std::size_t>(
              std::lower_bound(waiting.begin(), waiting.end(), std::make_pair(v, std::uint32_t(0))) - waiting.begin());
        };
        std::vector<int> coverers(waiting.size(), 0);  // at the first entry of each vertex
        const auto count_all = [&](std::vector<int>& count) {
          tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t ni) {
            const Node& n = nodes[ni];
            if (n.state != Node::Flat) return;
            for (index_t v : n.covered)
              if (is_pending[v]) std::atomic_ref<int>(count[slot(v)]).fetch_add(1, std::memory_order_relaxed);
          });
        };
        if (!incremental) {
          count_all(coverers);
        } else {
          // (A node covering v uses it: the nodes around v.)
          for (std::size_t q = 0; q < waiting.size(); ++q) {
            if (q > 0 && waiting[q].first == waiting[q - 1].first) continue;
            const index_t v = waiting[q].first;
            nodes_around(v, around);
            for (const std::uint32_t m : around)
              if (nodes[m].state == Node::Flat &&
                  std::find(nodes[m].covered.begin(), nodes[m].covered.end(), v) != nodes[m].covered.end())
                ++coverers[q];
          }
#if !defined(NDEBUG) || defined(LIBGEOM_CHECK_INVARIANTS)
          std::vector<int> full(waiting.size(), 0);
          count_all(full);
          if (full != coverers) throw Error(ErrorCode::Internal, "flatten_bricks: incremental covering counts differ");
#endif
        }
        const auto has_cover = [&](index_t v) { return coverers[slot(v)] > 0; };
        std::vector<std::uint32_t> work;
        for (const auto& [v, ni] : waiting) work.push_back(ni);
        while (!work.empty()) {
          const std::uint32_t ni = work.back();
          work.pop_back();
          Node& n = nodes[ni];
          if (failed[ni] || std::all_of(n.pending.begin(), n.pending.end(), has_cover)) continue;
          for (index_t v : n.covered) {
            if (!is_pending[v]) continue;
            const std::size_t q = slot(v);
            if (--coverers[q] > 0) continue;
            for (std::size_t r = q; r < waiting.size() && waiting[r].first == v; ++r) work.push_back(waiting[r].second);
          }
          fail_node(ni);
        }
        for (const auto& [v, ni] : waiting) is_pending[v] = 0;
      }
      // Every directed edge once: a feature node's loop can run twice
      // between the same two kept vertices (along a sharp chain and round
      // through a neighbour), or a chord can be a sharp edge another patch
      // keeps; both chords become the same edge, of four triangles. The
      // feature nodes with such an edge fail. (Between other nodes the
      // chords are shared, see the top of this file.) Checked on the edges
      // of every triangle at a vertex of a feature node's new triangles.
      {
        if (!incremental) {
          repeated_edges(nullptr, fail_node);
        } else {
          // The triangles new in this round: tested nodes that passed, and
          // nodes that stay fine since the round before.
          std::vector<Mesh::Triangle> fresh_tris;
          for (const std::uint32_t m : test_set)
            if (!failed[m])
              fresh_tris.insert(fresh_tris.end(), nodes[m].out.begin(), nodes[m].out.end());
          const auto add_fine = [&](std::uint32_t m) {
            if (nodes[m].state == Node::Fine)
              for (index_t t : nodes[m].tris) fresh_tris.push_back(mesh.triangles[t]);
          };
          for (const std::uint32_t m : last_failed) add_fine(m);
          for (std::size_t m = fresh_from; m < nodes.size(); ++m) add_fine(static_cast<std::uint32_t>(m));
          std::vector<std::uint32_t> to_fail;
          repeated_edges(&fresh_tris, [&](std::uint32_t m) { to_fail.push_back(m); });
          for (const std::uint32_t m : to_fail) fail_node(m);
#if !defined(NDEBUG) || defined(LIBGEOM_CHECK_INVARIANTS)
          bool missed = false;
          repeated_edges(nullptr, [&](std::uint32_t) { missed = true; });
          if (missed) throw Error(ErrorCode::Internal, "flatten_bricks: a repeated edge was not found incrementally");
#endif
        }
      }
      const std::size_t before = nodes.size();
      std::size_t n_failed = 0;
      last_failed.clear();
      std::vector<std::uint32_t> to_split;
      for (std::size_t i = 0; i < before; ++i) {
        if (!failed[i]) continue;
        ++n_failed;
        last_failed.push_back(static_cast<std::uint32_t>(i));
        if (nodes[i].size > kMinNode) {
          to_split.push_back(static_cast<std::uint32_t>(i));
        } else {
          nodes[i].state = Node::Fine;
        }
      }
      split(to_split);  // the children are analyzed (and split further) below
      if (n_failed == 0) break;
      settle(before);
      fresh_from = before;
    }
  };
  run_rounds();

  // The new mesh, nodes in order, vertices compacted in their order (each
  // node's triangles and carried points written at its offset, in parallel).
  std::vector<std::size_t> offset(nodes.size() + 1, 0);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const Node& n = nodes[i];
    st.flat += n.state == Node::Flat ? 1 : 0;
    offset[i + 1] = offset[i] + (n.state == Node::Flat ? n.out.size() : n.state == Node::Fine ? n.tris.size() : 0);
  }
  std::vector<Mesh::Triangle> tris(offset.back());
  if (carried) {
    carried->clear();
    carried->resize(tris.size());
  }
  tbb::parallel_for(std::size_t(0), nodes.size(), [&](std::size_t i) {
    const Node& n = nodes[i];
    const std::size_t base = offset[i];
    if (n.state == Node::Flat) {
      std::copy(n.out.begin(), n.out.end(), tris.begin() + static_cast<std::ptrdiff_t>(base));
      if (carried)
        for (const auto& [t, v] : n.held) (*carried)[base + t].push_back(mesh.positions[v]);
    } else if (n.state == Node::Fine) {
      for (std::size_t q = 0; q < n.tris.size(); ++q) tris[base + q] = mesh.triangles[n.tris[q]];
    }
  });
#if !defined(NDEBUG) || defined(LIBGEOM_CHECK_INVARIANTS)
  check_dropped_vertices(mesh, tris, limit, static_cast<double>(B) * lat.h[0]);
#endif
  if (stats) *stats = st;
  return with_triangles(mesh, tris);
}

Mesh merge_planar_regions(const Mesh& mesh, double max_edge, std::size_t* regions, Carried* carried) {
  if (regions) *regions = 0;
  const auto& T = mesh.triangles;
  const auto& P = mesh.positions;
  const std::size_t nt = T.size();
  if (nt < 4) return mesh;
  std::vector<vec3> nrm(nt);
  std::vector<char> usable(nt, 0);
  tbb::parallel_for(std::size_t(0), nt, [&](std::size_t t) {
    const vec3 c = glm::cross(P[T[t][1]] - P[T[t][0]], P[T[t][2]] - P[T[t][0]]);
    const double l = glm::length(c);
    usable[t] = l > 0.0 && std::isfinite(l);
    nrm[t] = usable[t] ? c / l : vec3(0.0);
  });
  // The triangles around each vertex; the twin of a -> b is the triangle
  // around b holding b -> a.
  std::vector<index_t> start, around;
  triangles_around(mesh, [](index_t) { return true; }, start, around);
  const auto twin = [&](index_t a, index_t b) -> std::int64_t {
    for (index_t q = start[b]; q < start[b + 1]; ++q) {
      const auto& u = T[around[q]];
      for (int j = 0; j < 3; ++j)
        if (u[j] == b && u[(j + 1) % 3] == a) return static_cast<std::int64_t>(around[q]);
    }
    return -1;
  };
  // Regions: union-find across edges between coplanar usable triangles.
  std::vector<index_t> parent(nt);
  for (std::size_t t = 0; t < nt; ++t) parent[t] = static_cast<index_t>(t);
  const auto find = [&](index_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (std::size_t t = 0; t < nt; ++t) {
    if (!usable[t]) continue;
    for (int k = 0; k < 3; ++k) {
      const index_t a = T[t][k], b = T[t][(k + 1) % 3];
      if (a > b) continue;
      const std::int64_t r = twin(a, b);
      if (r < 0 || !usable[static_cast<std::size_t>(r)]) continue;
      if (glm::dot(nrm[t], nrm[static_cast<std::size_t>(r)]) >= 1.0 - 1e-12)
        parent[find(static_cast<index_t>(t))] = find(static_cast<index_t>(r));
    }
  }
  // Regions of at least three triangles (an inner vertex needs three), in
  // the order of their first triangle; the others are left alone.
  constexpr std::uint32_t kNo = 0xffffffffu;
  std::vector<std::uint32_t> size_of(nt, 0);
  for (std::size_t t = 0; t < nt; ++t) ++size_of[find(static_cast<index_t>(t))];
  std::vector<std::uint32_t> region_of(nt, kNo), id_of_root(nt, kNo);
  std::vector<std::vector<index_t>> members;
  for (std::size_t t = 0; t < nt; ++t) {
    const index_t r = find(static_cast<index_t>(t));
    if (size_of[r] < 3) continue;
    if (id_of_root[r] == kNo) {
      id_of_root[r] = static_cast<std::uint32_t>(members.size());
      members.emplace_back();
      members.back().reserve(size_of[r]);
    }
    region_of[t] = id_of_root[r];
    members[region_of[t]].push_back(static_cast<index_t>(t));
  }
  if (members.empty()) return mesh;
  // Re-triangulate each region (in parallel; results by region).
  std::vector<std::vector<Mesh::Triangle>> redone(members.size());
  std::vector<char> done(members.size(), 0);
  tbb::parallel_for(std::size_t(0), members.size(), [&](std::size_t g) {
    const auto& tris = members[g];
    // Boundary half-edges: twin outside the region.
    std::vector<std::pair<index_t, index_t>> boundary;
    std::vector<index_t> verts;
    for (index_t t : tris)
      for (int k = 0; k < 3; ++k) {
        const index_t a = T[t][k], b = T[t][(k + 1) % 3];
        verts.push_back(a);
        const std::int64_t r = twin(a, b);
        if (r < 0 || region_of[static_cast<std::size_t>(r)] != g) boundary.emplace_back(a, b);
      }
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    std::sort(boundary.begin(), boundary.end());
    if (boundary.size() < 3) return;
    // Loops (a vertex starting two boundary edges: pinched, not simple).
    std::vector<std::vector<std::size_t>> edge_ids;
    if (!edge_loops(boundary, first_of, second_of, edge_ids)) return;
    // Inner vertices: not on the boundary (each boundary vertex starts one
    // boundary edge now); nothing to gain without them.
    const std::size_t inner = verts.size() - boundary.size();
    if (inner == 0) return;
    std::vector<std::vector<index_t>> loops;
    for (const auto& L : edge_ids) {
      if (L.size() < 3) return;
      loops.emplace_back();
      for (std::size_t e : L) loops.back().push_back(boundary[e].first);
    }
    // In the region's plane, right-handed (u, w, n): counter-clockwise there
    // is the triangles' orientation.
    const vec3 n = nrm[tris.front()];
    const auto [u, w] = plane_axes(n);
    std::vector<std::vector<vec2>> loops2;
    std::vector<index_t> ids;
    for (const auto& L : loops) {
      std::vector<vec2> q;
      for (index_t v : L) {
        q.push_back({glm::dot(P[v], u), glm::dot(P[v], w)});
        ids.push_back(v);
      }
      loops2.push_back(std::move(q));
    }
    std::vector<Mesh::Triangle> out;
    try {
      out = triangulate_polygon(loops2);
    } catch (const Error&) {
      return;  // the loops cross in the plane
    }
    if (out.size() + 2 * inner != tris.size()) return;
    const double max_edge2 = max_edge > 0.0 ? max_edge * max_edge : 0.0;
    for (auto& t : out) {
      t = {ids[t[0]], ids[t[1]], ids[t[2]]};
      const vec3 &a = P[t[0]], &b = P[t[1]], &c = P[t[2]];
      const vec3 m = glm::cross(b - a, c - a);
      const double l = glm::length(m);
      const double e2 = std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
      if (!(l > 1e-9 * e2) || !(glm::dot(m, n) > 0.999 * l)) return;  // degenerate, or facing away
      if (max_edge2 > 0.0 && e2 > max_edge2) return;
      // A diagonal (not a loop edge) must not be an edge of a triangle
      // outside the region: two boundary vertices joined round the region
      // (across a sharp edge) would get an edge of four triangles.
      for (int k = 0; k < 3; ++k) {
        const index_t from = t[k], to = t[(k + 1) % 3];
        if (std::binary_search(boundary.begin(), boundary.end(), std::make_pair(from, to))) continue;
        for (index_t q = start[from]; q < start[from + 1]; ++q) {
          const auto& other = T[around[q]];
          if (region_of[around[q]] != g && (other[0] == to || other[1] == to || other[2] == to)) return;
        }
      }
    }
    redone[g] = std::move(out);
    done[g] = 1;
  });
  std::size_t count = 0;
  for (char d : done) count += d ? 1 : 0;
  if (regions) *regions = count;
  if (count == 0) return mesh;
  // Triangles: each region where its first triangle was. The points a
  // region's triangles answered for go to the nearest new triangle of the
  // region unless they lie in its plane (then they are on it).
  std::vector<Mesh::Triangle> tris;
  tris.reserve(nt);
  std::vector<char> emitted(members.size(), 0);
  const bool carry = carried && carried->size() == nt;
  Carried out_carried;
  for (std::size_t t = 0; t < nt; ++t) {
    const std::uint32_t g = region_of[t];
    if (g == kNo || !done[g]) {
      tris.push_back(T[t]);
      if (carry) out_carried.push_back(std::move((*carried)[t]));
    } else if (!emitted[g]) {
      emitted[g] = 1;
      const std::size_t base = tris.size();
      tris.insert(tris.end(), redone[g].begin(), redone[g].end());
      if (!carry) continue;
      out_carried.resize(tris.size());
      const vec3 n = nrm[members[g].front()];
      const vec3& o = P[T[members[g].front()][0]];
      const double scale = 1e-12 * (1.0 + glm::length(o));
      for (index_t old : members[g])
        for (const vec3& q : (*carried)[old]) {
          if (std::fabs(glm::dot(q - o, n)) <= scale) continue;
          std::size_t best = base;
          double bd = std::numeric_limits<double>::infinity();
          for (std::size_t k = base; k < tris.size(); ++k) {
            const double d = dist2_point_triangle(q, P[tris[k][0]], P[tris[k][1]], P[tris[k][2]]);
            if (d < bd) bd = d, best = k;
          }
          out_carried[best].push_back(q);
        }
    }
  }
  if (carry) carried->swap(out_carried);
  return with_triangles(mesh, tris);
}

}  // namespace geom::detail
