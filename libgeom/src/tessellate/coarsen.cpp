// Adaptive coarsening against the field (see coarsen_impl.hpp).
//
// Why collapses on the fine marching-cubes mesh rather than merging octree
// cells before meshing: a collapse on a closed 2-manifold that passes the link
// condition keeps it closed and 2-manifold, and it never creates a crack or a
// T-junction (there are no hanging vertices, only fewer triangles), whatever
// the sizes of the neighbouring triangles; the error is measured against the
// exact field, not against the fine mesh, so it is a bound on the distance to
// the true surface at the sample points. The other way round, the points of
// the surface that the new triangles replace (fine vertices the flat nodes
// dropped, one per 2 x 2 cells, and the vertices the collapses remove) are
// carried by the triangles and must stay within the limit of them: sample
// points spaced up to eight to a side of a long triangle can miss a crease of
// the surface below the feature angle that crosses it (the drill's waist at
// z = 41 at a cell of 0.05: 1.14 E), the fine vertices along it do not.
#include "coarsen_impl.hpp"
#include "brick_impl.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <unordered_map>
#include <cmath>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <geom/core/error.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/mesh_ops.hpp>
#include <geom/mesh/openmesh.hpp>

namespace geom::detail {

namespace {

using OpenMesh::HalfedgeHandle;
using OpenMesh::VertexHandle;

vec3 P(const TriMesh& m, VertexHandle v) {
  const auto& p = m.point(v);
  return {p[0], p[1], p[2]};
}

enum Kind : unsigned char { Smooth = 0, Line = 1, Fixed = 2 };

// Tapes simplified on the cubes of an octree over the mesh (interval
// evaluation + simplify, computed on first use): the new triangles of a
// collapse are tested with the tape of the smallest cube that holds them.
// Each level has eight grids of cubes, shifted by half a cube or not along
// each axis: a box up to half a cube wide fits one of them wherever it lies
// (with the aligned grid alone, a small box across a cube boundary high in
// the tree gets that level's tape, or the whole one).
class TapeCache {
 public:
  TapeCache(const Tape& full, const vec3& origin, double base) : full_(full), ie_(full), origin_(origin), base_(base) {}

  const Tape& for_box(const Box3& b) {
    if (!(base_ > 0.0)) return full_;
    double size = base_;
    for (int level = 0; level < 24; ++level, size *= 2.0) {
      std::int64_t i0[3];
      unsigned shift = 0;
      bool fits = true;
      for (int k = 0; k < 3 && fits; ++k) {
        const double lo = (b.min[k] - origin_[k]) / size, hi = (b.max[k] - origin_[k]) / size;
        if (std::floor(lo) == std::floor(hi)) {
          i0[k] = static_cast<std::int64_t>(std::floor(lo));
        } else if (std::floor(lo + 0.5) == std::floor(hi + 0.5)) {
          i0[k] = static_cast<std::int64_t>(std::floor(lo + 0.5));  // cube [i0 - 1/2, i0 + 1/2)
          shift |= 1u << k;
        } else {
          fits = false;
        }
      }
      if (!fits) continue;
      if (i0[0] < 0 || i0[1] < 0 || i0[2] < 0 || i0[0] >= (1 << 18) || i0[1] >= (1 << 18) || i0[2] >= (1 << 18))
        return full_;
      const std::uint64_t key = (static_cast<std::uint64_t>(level) << 57) | (static_cast<std::uint64_t>(shift) << 54) |
                                (static_cast<std::uint64_t>(i0[0]) << 36) | (static_cast<std::uint64_t>(i0[1]) << 18) |
                                static_cast<std::uint64_t>(i0[2]);
      auto it = cache_.find(key);
      if (it == cache_.end()) {
        vec3 lo;
        for (int k = 0; k < 3; ++k)
          lo[k] = origin_[k] + (static_cast<double>(i0[k]) - ((shift >> k) & 1u ? 0.5 : 0.0)) * size;
        (void)ie_.eval(Box3(lo, lo + vec3(size)));
        it = cache_.emplace(key, ie_.simplify()).first;
      }
      return it->second;
    }
    return full_;
  }

 private:
  Tape full_;
  IntervalEvaluator ie_;
  vec3 origin_;
  double base_;
  std::unordered_map<std::uint64_t, Tape> cache_;
};

}  // namespace

namespace {

// One sequential coarsening (see coarsen()); `start` (null: all) marks the
// vertices whose halfedges are tried first; `survivors` receives, per output
// vertex, its index in the input. `carried` (may be null) holds, per
// triangle, the surface points it answers for: on input those of the
// input's triangles, on return those of the output's.
Mesh coarsen_serial(const Mesh& mesh, const Tape& tape, const CoarsenOptions& o, ProgressReporter& progress,
                    CoarsenStats* stats, const std::vector<char>* locked, const std::vector<char>* start,
                    std::vector<index_t>* survivors, Carried* carried) {
  CoarsenStats st;
  if (mesh.triangles.empty() || !(o.max_error > 0.0)) {
    if (stats) *stats = st;
    if (carried) carried->resize(mesh.triangles.size());
    return mesh;
  }
  TriMesh m = to_openmesh(mesh);  // (face t is triangle t)
  // The surface points each face answers for (each within the limit of it).
  Carried points;
  if (carried && carried->size() == mesh.triangles.size()) points.swap(*carried);
  else points.resize(mesh.triangles.size());
  m.update_face_normals();
  const std::size_t nv = m.n_vertices();

  // Sharp edges: dihedral angle beyond the feature angle. A vertex on none is
  // free, on exactly two it lies on a feature line (it may only slide along
  // it), otherwise it is a corner or on the boundary (fixed).
  const auto sharp = [&](OpenMesh::EdgeHandle e) {
    const HalfedgeHandle h0 = m.halfedge_handle(e, 0), h1 = m.halfedge_handle(e, 1);
    if (m.is_boundary(h0) || m.is_boundary(h1)) return true;
    const auto n0 = m.normal(m.face_handle(h0)), n1 = m.normal(m.face_handle(h1));
    return (n0 | n1) < o.cos_feature;
  };
  std::vector<unsigned char> kind(nv, Smooth);
  std::vector<unsigned char> edge_sharp(m.n_edges(), 0);
  for (const auto e : m.edges()) edge_sharp[static_cast<std::size_t>(e.idx())] = sharp(e) ? 1 : 0;
  for (const auto v : m.vertices()) {
    int count = 0;
    for (const auto h : m.voh_range(v)) count += edge_sharp[static_cast<std::size_t>(m.edge_handle(h).idx())];
    kind[static_cast<std::size_t>(v.idx())] = m.is_boundary(v) ? Fixed : count == 0 ? Smooth : count == 2 ? Line : Fixed;
  }
  if (locked)
    for (std::size_t i = 0; i < nv && i < locked->size(); ++i)
      if ((*locked)[i]) kind[i] = Fixed;

  GradientEvaluator ge(tape);
  const Tape* last_tape = nullptr;
  std::vector<vec3> grads;
  Box3 all;
  for (const vec3& p : mesh.positions) all.expand(p);
  TapeCache tapes(tape, all.min - vec3(o.cell), 8.0 * o.cell);
  Box3 fan_box;
  std::vector<vec3> samples, probes;
  struct Fan {
    vec3 a, b;  // the new face's corners other than v1, in order
    double e2;  // its longest edge, squared
    bool plain; // well shaped, and no corner on a feature line or fixed
    OpenMesh::FaceHandle f;  // the face (it keeps its handle through the collapse)
  };
  std::vector<Fan> fans;
  std::vector<NearTriangle> near;  // the fans, for the surface -> mesh test
  std::vector<vec3> moving;          // v0 and the points its faces answer for
  std::vector<std::uint32_t> holder;  // per moving point: the fan that takes it
  std::vector<double> values;
  const double max_edge2 = o.max_edge > 0.0 ? o.max_edge * o.max_edge : 0.0;
  // Only halfedges leaving a vertex whose neighbourhood changed in the
  // previous pass are tried again.
  std::vector<char> dirty(nv, 1), next_dirty(nv, 0);
  if (start)
    for (std::size_t i = 0; i < nv; ++i) dirty[i] = i < start->size() && (*start)[i] ? 1 : 0;

  const double limit = 0.9 * o.max_error;
  const double limit2 = limit * limit;
  const auto try_collapse = [&](HalfedgeHandle h) {
    const VertexHandle v0 = m.from_vertex_handle(h), v1 = m.to_vertex_handle(h);
    const auto k0 = kind[static_cast<std::size_t>(v0.idx())];
    if (k0 == Fixed) return false;
    const bool along_sharp = edge_sharp[static_cast<std::size_t>(m.edge_handle(h).idx())] != 0;
    if (k0 == Line && !along_sharp) return false;        // stay on the feature line
    if (k0 == Smooth && along_sharp) return false;       // cannot happen; be safe
    const vec3 p1 = P(m, v1);
    // The new faces (v1 and the two other corners, in order): geometry
    // first, the sample points only once every cheap test has passed.
    fans.clear();
    for (const auto f : m.vf_range(v0)) {
      vec3 q[3];
      int i0 = -1;
      bool has_v1 = false, smooth = kind[static_cast<std::size_t>(v1.idx())] == Smooth;
      int i = 0;
      for (const auto w : m.fv_range(f)) {
        if (w == v1) has_v1 = true;
        if (w == v0) i0 = i;
        else smooth = smooth && kind[static_cast<std::size_t>(w.idx())] == Smooth;
        q[i] = P(m, w);
        ++i;
      }
      if (has_v1) continue;  // removed by the collapse
      q[i0] = p1;
      const vec3 n = glm::cross(q[1] - q[0], q[2] - q[0]);
      const double len = glm::length(n);
      const double e2 = std::max({glm::dot(q[1] - q[0], q[1] - q[0]), glm::dot(q[2] - q[1], q[2] - q[1]),
                                  glm::dot(q[0] - q[2], q[0] - q[2])});
      if (!(len > 1e-12 * e2)) return false;  // degenerate
      if (max_edge2 > 0.0 && e2 > max_edge2) return false;
      const auto& old = m.normal(f);
      if ((n.x * old[0] + n.y * old[1] + n.z * old[2]) < o.cos_normal * len) return false;  // turns too far
      // (Well shaped: the height over the longest edge at least 0.3 of it.)
      fans.push_back({q[(i0 + 1) % 3], q[(i0 + 2) % 3], e2, smooth && len >= 0.3 * e2, f});
    }
    if (fans.empty()) return false;
    // v0 itself (on the surface) must end within the limit of a new face:
    // the first part of the surface -> mesh test below, and the cheapest
    // error test, so it comes before the topology and the field samples
    // (the order of the tests changes no outcome: a collapse is made only
    // when every one of them passes).
    near.clear();
    for (const auto& fan : fans) near.emplace_back(p1, fan.a, fan.b);
    {
      const vec3 q = P(m, v0);
      if (std::none_of(near.begin(), near.end(), [&](const NearTriangle& t) { return t.within(q, limit2); })) {
        ++st.rejected_error;
        return false;
      }
    }
    if (!m.is_collapse_ok(h)) return false;
    // Keep every vertex at valence >= 3 (a tetrahedron must not fold into a
    // doubled triangle): v1 ends with val(v0) + val(v1) − 4 neighbours, the
    // two vertices opposite the edge lose one each.
    if (m.valence(v0) + m.valence(v1) < 7) return false;
    for (const HalfedgeHandle side : {h, m.opposite_halfedge_handle(h)})
      if (!m.is_boundary(side) && m.valence(m.to_vertex_handle(m.next_halfedge_handle(side))) <= 3) return false;
    // A slab's open mesh (see slab_pass): no new edge between two of its
    // boundary vertices (the cut), which another slab may join as well; the
    // stitched mesh would have an edge of four triangles.
    if (m.is_boundary(v1))
      for (const auto w : m.vv_range(v0))
        if (w != v1 && m.is_boundary(w) && !m.find_halfedge(v1, w).is_valid()) return false;
    probes.clear();
    samples.clear();
    fan_box = Box3();
    for (const auto& fan : fans) {
      const vec3 &a = fan.a, &b = fan.b;
      probes.push_back((p1 + a + b) / 3.0);
      fan_box.expand(p1);
      fan_box.expand(a);
      fan_box.expand(b);
    }
    // (The sample points are convex combinations of the corners: the box of
    // the corners holds them all.)
    const Tape& local = tapes.for_box(fan_box);
    if (&local != last_tape) {
      ge.set_tape(local);
      last_tape = &local;
    }
    // Samples in two sets: first the points where failing collapses most
    // often fail (the midpoints of the new edges, each once, and points just
    // inside each edge: an edge on a feature line has its midpoint on the
    // surface while the triangle next to it may leave it), then the rest.
    // A well-shaped new triangle away from feature lines and fixed vertices
    // (`plain`) needs neither the points just inside its edges nor those
    // next to its corners: on a smooth piece of surface its distance is
    // largest inside, where the centres of its corner sub-triangles are.
    const auto add_edge_samples = [&] {
      for (std::size_t i = 0; i < fans.size(); ++i) {
        const vec3 &a = fans[i].a, &b = fans[i].b;
        samples.push_back(0.5 * (p1 + a));
        // (p1, b) is the next fan's (p1, a) unless the fan ends there.
        bool shared = false;
        for (std::size_t j = 0; j < fans.size() && !shared; ++j) shared = j != i && fans[j].a == b;
        if (!shared) samples.push_back(0.5 * (p1 + b));
        if (fans[i].plain) continue;
        samples.push_back(0.45 * (p1 + a) + 0.1 * b);
        samples.push_back(0.45 * (a + b) + 0.1 * p1);
        samples.push_back(0.45 * (b + p1) + 0.1 * a);
      }
    };
    const auto add_area_samples = [&] {
      for (const auto& fan : fans) {
        const vec3 &a = fan.a, &b = fan.b;
        // The centres of the corner sub-triangles: the new parts of the
        // surface.
        samples.push_back(0.5 * p1 + 0.25 * (a + b));
        samples.push_back(0.5 * a + 0.25 * (p1 + b));
        samples.push_back(0.5 * b + 0.25 * (p1 + a));
        // Near each corner (a sliver's error can sit next to one corner).
        if (!fan.plain) {
          samples.push_back(0.9 * p1 + 0.05 * (a + b));
          samples.push_back(0.9 * a + 0.05 * (p1 + b));
          samples.push_back(0.9 * b + 0.05 * (p1 + a));
        }
        // Large triangles: a barycentric grid of about two cells' spacing too.
        const int g = std::min(8, static_cast<int>(std::ceil(std::sqrt(fan.e2) / (2.0 * o.cell))));
        if (g > 2)
          for (int i = 1; i < g; ++i)
            for (int j = 1; i + j < g; ++j)
              samples.push_back(p1 + (double(i) / g) * (a - p1) + (double(j) / g) * (b - p1));
      }
    };
    // Distance to first order: |f| / |∇f| with the gradient at the sample
    // (fields that are not distances, such as quadrics or CSG of them, change
    // their gradient between the vertices and the sample: a cap's plane next
    // to a cylinder's quadric). A margin of 10 %: the samples bound the
    // error where they are, not between them. The new triangles' centroids
    // first: most collapses that fail, fail there, for a fraction of the cost.
    const auto within = [&](const std::vector<vec3>& pts) {
      values.resize(pts.size());
      grads.resize(pts.size());
      ge.eval(pts, values, grads);
      for (std::size_t s = 0; s < pts.size(); ++s)
        if (!(std::fabs(values[s]) <= limit * glm::length(grads[s]))) return false;
      return true;
    };
    const auto then = [&](auto&& add) {
      samples.clear();
      add();
      return within(samples);
    };
    if (!within(probes) || !then(add_edge_samples) || !then(add_area_samples)) {
      ++st.rejected_error;
      return false;
    }
    // Surface -> mesh: v0 and every removed vertex its faces answer for (all
    // on the surface) within the limit of a new face. The samples bound the
    // new faces' distance where they are; a crease of the surface below the
    // feature angle crossing a long face between them shows up here (the
    // fine vertices along it).
    moving.clear();
    holder.clear();
    moving.push_back(P(m, v0));
    for (const auto f : m.vf_range(v0)) {
      const auto& c = points[static_cast<std::size_t>(f.idx())];
      moving.insert(moving.end(), c.begin(), c.end());
    }
    std::size_t hit = 0;  // (the fan that took the last point: neighbours share it)
    for (const vec3& q : moving) {
      std::size_t j = hit, k = 0;
      for (; k < fans.size(); ++k, j = j + 1 == fans.size() ? 0 : j + 1)
        if (near[j].within(q, limit2)) break;
      if (k == fans.size()) {
        ++st.rejected_error;
        return false;
      }
      hit = j;
      holder.push_back(static_cast<std::uint32_t>(hit));
    }
    for (const auto f : m.vf_range(v0)) points[static_cast<std::size_t>(f.idx())].clear();
    for (std::size_t i = 0; i < moving.size(); ++i)
      points[static_cast<std::size_t>(fans[holder[i]].f.idx())].push_back(moving[i]);
    m.collapse(h);
    for (const auto f : m.vf_range(v1)) m.update_normal(f);
    next_dirty[static_cast<std::size_t>(v1.idx())] = 1;
    for (const auto w : m.vv_range(v1)) next_dirty[static_cast<std::size_t>(w.idx())] = 1;
    // A feature edge removed with a face continues in the edge that stays.
    for (const auto e : m.ve_range(v1)) edge_sharp[static_cast<std::size_t>(e.idx())] |= sharp(e) ? 1 : 0;
    return true;
  };

  // Passes over the halfedges, shortest first, until nothing collapses.
  std::vector<std::pair<double, int>> order;
  for (int pass = 0; pass < 16; ++pass) {
    progress.check();
    order.clear();
    for (const auto h : m.halfedges()) {
      if (m.status(m.edge_handle(h)).deleted()) continue;  // (no halfedge status in TriMesh)
      const auto from = static_cast<std::size_t>(m.from_vertex_handle(h).idx());
      if (!dirty[from] || kind[from] == Fixed) continue;  // (a fixed vertex never moves)
      const vec3 d = P(m, m.to_vertex_handle(h)) - P(m, m.from_vertex_handle(h));
      order.emplace_back(glm::dot(d, d), h.idx());
    }
    std::sort(order.begin(), order.end());
    std::size_t done = 0, k = 0;
    for (const auto& [len2, idx] : order) {
      if ((++k & 4095) == 0) {
        progress.check();
        progress.update(std::min(1.0, (pass + static_cast<double>(k) / order.size()) / 4.0));
      }
      const HalfedgeHandle h(idx);
      if (m.status(m.edge_handle(h)).deleted()) continue;
      if (try_collapse(h)) ++done;
    }
    st.collapses += done;
    st.passes = pass + 1;
    if (done == 0) break;
    dirty.swap(next_dirty);
    std::fill(next_dirty.begin(), next_dirty.end(), 0);
  }
  if (stats) *stats = st;
  // The surviving vertices in their input order, and the faces in theirs.
  Mesh out;
  std::vector<index_t> map(nv, static_cast<index_t>(-1));
  if (survivors) survivors->clear();
  for (std::size_t i = 0; i < nv; ++i) {
    const VertexHandle v(static_cast<int>(i));
    if (m.status(v).deleted()) continue;
    map[i] = static_cast<index_t>(out.positions.size());
    out.positions.push_back(P(m, v));
    if (survivors) survivors->push_back(static_cast<index_t>(i));
  }
  out.triangles.reserve(m.n_faces());
  if (carried) carried->clear();
  for (const auto f : m.all_faces()) {
    if (m.status(f).deleted()) continue;
    if (carried) carried->push_back(std::move(points[static_cast<std::size_t>(f.idx())]));
    Mesh::Triangle t{};
    int k = 0;
    for (const auto v : m.fv_range(f)) t[static_cast<std::size_t>(k++)] = map[static_cast<std::size_t>(v.idx())];
    out.triangles.push_back(t);
  }
  return out;
}

}  // namespace

namespace {

// One parallel pass: the triangles are cut into `slabs` slabs along the
// longest axis (equal numbers of triangles, a fixed count, so the result does
// not depend on the threads; `shifted`: the cuts half a slab further on),
// each slab is coarsened with its cut vertices fixed (they are boundary
// vertices of the slab's open mesh), and the slabs are stitched back.
// `locked` and `start` (may be null) are per input vertex; on return
// `locked_out` and `cut_out` are per output vertex (cut: on a cut of this
// pass).
Mesh slab_pass(const Mesh& mesh, const Tape& tape, const CoarsenOptions& o, ProgressReporter& progress,
               const std::vector<char>* locked, const std::vector<char>* start, bool shifted,
               std::vector<char>& locked_out, std::vector<char>& cut_out, CoarsenStats& acc,
               std::size_t slabs, Carried& carried) {
  const std::size_t nt = mesh.triangles.size(), nv = mesh.positions.size();
  Box3 all;
  for (const vec3& p : mesh.positions) all.expand(p);
  const int axis = all.longest_axis();
  std::vector<std::pair<double, index_t>> by_axis(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    const auto& tr = mesh.triangles[t];
    by_axis[t] = {mesh.positions[tr[0]][axis] + mesh.positions[tr[1]][axis] + mesh.positions[tr[2]][axis],
                  static_cast<index_t>(t)};
  }
  std::sort(by_axis.begin(), by_axis.end());
  const std::size_t n_slabs = shifted ? slabs + 1 : slabs;
  std::vector<unsigned char> slab_of(nt);
  for (std::size_t q = 0; q < nt; ++q)
    slab_of[by_axis[q].second] = static_cast<unsigned char>(shifted ? (2 * q * slabs / nt + 1) / 2 : q * slabs / nt);
  std::vector<unsigned char> first_slab(nv, 0xff);
  std::vector<char> cut(nv, 0);
  for (std::size_t t = 0; t < nt; ++t)
    for (index_t v : mesh.triangles[t]) {
      if (first_slab[v] == 0xff) first_slab[v] = slab_of[t];
      else if (first_slab[v] != slab_of[t]) cut[v] = 1;
    }
  std::vector<Mesh> parts(n_slabs);
  std::vector<std::vector<index_t>> global(n_slabs);  // part vertex -> mesh vertex
  std::vector<CoarsenStats> part_stats(n_slabs);
  std::vector<Carried> part_carried(n_slabs);
  if (carried.size() != nt) carried.assign(nt, {});
  ProgressReporter quiet(nullptr, progress.token());  // workers report no progress
  // The slabs start in order of their estimated cost, largest first (the
  // points their triangles carry, each tested at every collapse that moves
  // it, and their triangles): with equal triangle counts their times still
  // differ up to 2x, and the last slab started decides when the pass ends.
  // (Only the order of the work changes: each slab's result is its own.)
  std::vector<std::size_t> cost(n_slabs, 0), by_cost(n_slabs);
  for (std::size_t t = 0; t < nt; ++t) cost[slab_of[t]] += 3 + carried[t].size();
  for (std::size_t k = 0; k < n_slabs; ++k) by_cost[k] = k;
  std::stable_sort(by_cost.begin(), by_cost.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  const auto run_slab = [&](std::size_t k) {
    std::vector<index_t> local(nv, static_cast<index_t>(-1));
    std::vector<index_t> ids;
    Mesh sub;
    for (std::size_t t = 0; t < nt; ++t)
      if (slab_of[t] == k)
        for (index_t v : mesh.triangles[t]) local[v] = 0;
    for (std::size_t v = 0; v < nv; ++v)
      if (local[v] == 0) {
        local[v] = static_cast<index_t>(ids.size());
        ids.push_back(static_cast<index_t>(v));
        sub.positions.push_back(mesh.positions[v]);
      }
    if (ids.empty()) return;
    for (std::size_t t = 0; t < nt; ++t)
      if (slab_of[t] == k) {
        const auto& tr = mesh.triangles[t];
        sub.triangles.push_back({local[tr[0]], local[tr[1]], local[tr[2]]});
        part_carried[k].push_back(std::move(carried[t]));
      }
    std::vector<char> sub_locked, sub_start;
    if (locked) {
      sub_locked.resize(ids.size());
      for (std::size_t i = 0; i < ids.size(); ++i) sub_locked[i] = (*locked)[ids[i]];
    }
    if (start) {
      sub_start.resize(ids.size());
      for (std::size_t i = 0; i < ids.size(); ++i) sub_start[i] = (*start)[ids[i]];
    }
    std::vector<index_t> survivors;
    parts[k] = coarsen_serial(sub, tape, o, quiet, &part_stats[k], locked ? &sub_locked : nullptr,
                              start ? &sub_start : nullptr, &survivors, &part_carried[k]);
    global[k].resize(survivors.size());
    for (std::size_t i = 0; i < survivors.size(); ++i) global[k][i] = ids[survivors[i]];
  };
  std::atomic<std::size_t> next_slab{0};
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, n_slabs, 1),
      [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t i = r.begin(); i < r.end(); ++i)
          run_slab(by_cost[next_slab.fetch_add(1, std::memory_order_relaxed)]);
      },
      tbb::simple_partitioner());
  progress.check();
  for (const auto& ps : part_stats) {
    acc.collapses += ps.collapses;
    acc.rejected_error += ps.rejected_error;
    acc.passes = std::max(acc.passes, ps.passes);
  }
  // Stitch: vertices by their index in the input (deterministic order).
  std::vector<index_t> out_index(nv, static_cast<index_t>(-1));
  for (const auto& g : global)
    for (index_t v : g) out_index[v] = 0;
  Mesh stitched;
  locked_out.clear();
  cut_out.clear();
  for (std::size_t v = 0; v < nv; ++v)
    if (out_index[v] == 0) {
      out_index[v] = static_cast<index_t>(stitched.positions.size());
      stitched.positions.push_back(mesh.positions[v]);
      cut_out.push_back(cut[v]);
      locked_out.push_back(locked ? (*locked)[v] : 0);
    }
  carried.clear();
  for (std::size_t k = 0; k < n_slabs; ++k) {
    for (const auto& t : parts[k].triangles)
      stitched.triangles.push_back({out_index[global[k][t[0]]], out_index[global[k][t[1]]], out_index[global[k][t[2]]]});
    for (auto& c : part_carried[k]) carried.push_back(std::move(c));
  }
  return stitched;
}

}  // namespace

Mesh coarsen(const Mesh& mesh, const Tape& tape, const CoarsenOptions& o, ProgressReporter& progress,
             CoarsenStats* stats, const std::vector<char>* locked, const Carried* carried_in) {
  // Large meshes: a parallel pass on eight slabs, a second one on slabs cut
  // half a slab further on (which starts from the first pass's cut vertices),
  // a third on two halves starting from the second pass's cuts, then the
  // whole mesh once more, serially, starting from the halves' cut (a serial
  // pass from all of the second pass's cuts left one core idle: 14 of the
  // 87 ms of the drill's collapses at a cell of 0.1). Mid-sized ones (a few
  // thousand triangles, typically what the flat nodes leave): two halves in
  // parallel, then the whole mesh from the cut (thinner slabs would block
  // most collapses there: the coarse triangles span more than a slab).
  // Small ones: serially.
  constexpr std::size_t kMinHalves = 1000, kMinParallel = 5000;
  Carried carried;  // (passed from pass to pass)
  if (carried_in && carried_in->size() == mesh.triangles.size()) carried = *carried_in;
  if (mesh.triangles.size() < kMinHalves || !(o.max_error > 0.0))
    return coarsen_serial(mesh, tape, o, progress, stats, locked, nullptr, nullptr, &carried);
  std::vector<char> lock0, locked1, cut1, locked2, cut2;
  if (locked) {
    lock0 = *locked;
    lock0.resize(mesh.positions.size(), 0);
  }
  CoarsenStats acc, last;
  const Mesh m1 = slab_pass(mesh, tape, o, progress, locked ? &lock0 : nullptr, nullptr, false, locked1, cut1, acc,
                            mesh.triangles.size() < kMinParallel ? 2 : 8, carried);
  if (mesh.triangles.size() < kMinParallel) {
    Mesh out = coarsen_serial(m1, tape, o, progress, &last, &locked1, &cut1, nullptr, &carried);
    if (stats)
      *stats = {acc.collapses + last.collapses, acc.rejected_error + last.rejected_error,
                std::max(acc.passes, last.passes)};
    return out;
  }
  const Mesh m2 = slab_pass(m1, tape, o, progress, &locked1, &cut1, true, locked2, cut2, acc, 8, carried);
  std::vector<char> locked3, cut3;
  const Mesh m3 = slab_pass(m2, tape, o, progress, &locked2, &cut2, false, locked3, cut3, acc, 2, carried);
  Mesh out = coarsen_serial(m3, tape, o, progress, &last, &locked3, &cut3, nullptr, &carried);
  if (stats)
    *stats = {acc.collapses + last.collapses, acc.rejected_error + last.rejected_error, std::max(acc.passes, last.passes)};
  return out;
}

Mesh coarsen_checked(const Mesh& mesh, const Tape& tape, const CoarsenOptions& o, double cell,
                     ProgressReporter& progress, CoarsenStats* stats, const Mesh* fallback, bool* fell_back,
                     const Carried* carried) {
  if (fell_back) *fell_back = false;
  std::vector<char> locked(mesh.positions.size(), 0);
  CheckOptions co;
  co.self_intersections = true;
  co.max_reported = 100000;
  for (int round = 0; round < 4; ++round) {
    Mesh c;
    try {
      c = coarsen(mesh, tape, o, progress, stats, &locked, carried);
    } catch (const Error& e) {
      // The input is not a closed 2-manifold (OpenMesh refused it): a defect
      // of the stage before (none known); the fallback is the safe answer.
      if (e.code() != ErrorCode::InvalidTopology) throw;
      break;
    }
    const MeshReport r = check_mesh(c, co);
    if (r.intersecting_pairs.empty() && r.duplicate_triangles.empty() && r.closed && r.edge_manifold &&
        r.vertex_manifold && r.outward)
      return c;
    if (round == 3) break;
    // Lock the fine vertices near every offending triangle (its box grown by
    // two cells) and redo the coarsening.
    std::vector<Box3> boxes;
    const auto add = [&](index_t t) {
      Box3 b;
      for (index_t v : c.triangles[t]) b.expand(c.positions[v]);
      boxes.push_back(b.padded(2.0 * cell));
    };
    for (const auto& pr : r.intersecting_pairs) {
      add(pr[0]);
      add(pr[1]);
    }
    for (index_t t : r.duplicate_triangles) add(t);
    // Components turned inside out: a piece thinner than max_error can fold
    // through itself within the error (its two sides trade places, no face
    // turning far and none crossing another): the box of each.
    if (!r.inward_components.empty()) {
      const Components comp = connected_components(c);
      std::vector<Box3> inward(comp.count);
      std::vector<char> is_inward(comp.count, 0);
      for (index_t k : r.inward_components) is_inward[k] = 1;
      for (std::size_t t = 0; t < c.triangles.size(); ++t)
        if (is_inward[comp.triangle_component[t]])
          for (index_t v : c.triangles[t]) inward[comp.triangle_component[t]].expand(c.positions[v]);
      for (index_t k : r.inward_components) boxes.push_back(inward[k].padded(2.0 * cell));
    }
    for (std::size_t i = 0; i < mesh.positions.size(); ++i)
      for (const Box3& b : boxes)
        if (b.contains(mesh.positions[i])) {
          locked[i] = 1;
          break;
        }
  }
  if (stats) *stats = {};
  if (fell_back) *fell_back = true;
  return fallback ? *fallback : mesh;  // the fine mesh (checked by the caller)
}

}  // namespace geom::detail
