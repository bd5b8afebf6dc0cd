// The self-intersection test: the one translation unit of check_mesh that
// includes CGAL (expensive to compile). Candidate pairs come from CGAL's box
// intersection (as in Polygon_mesh_processing::self_intersections); each pair
// is decided with exact predicates. CGAL 5.5's PMP only accepts a valid
// polygon mesh, which a non-manifold or misoriented input (exactly what a
// check must handle) is not, so the same method is applied to the soup here.
// Before CGAL's exact tests, certified floating-point ones (Shewchuk's first
// error bounds) settle most pairs: separation by a triangle's plane, and in
// the projection along a triangle's dominant axis (one to one on its plane)
// disjoint shadows, shadows meeting only at a shared vertex, or the far
// corners of an edge-sharing pair on opposite sides of their edge.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <cstdint>
#include <array>
#include <atomic>
#include <mutex>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include "orient_impl.hpp"
#include "topology_impl.hpp"

namespace geom::detail {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Segment = K::Segment_3;
using Triangle = K::Triangle_3;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::size_t>;

// Triangles sharing exactly the vertex v whose other corners all lie in one
// lattice-like plane (a coordinate equal in all five points, so the 2-D
// picture is exact), e.g. two triangles of a box face: they meet only at v
// when the other triangle's corners are strictly outside one edge line of a
// triangle at v. True when that is certified; false: undecided.
bool apart_at_vertex_along(const vec3& v, const vec3& a1, const vec3& a2, const vec3& b1, const vec3& b2, int axis) {
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  // Both corners of one triangle strictly on the far side of an edge line
  // (through v) of the other, from that triangle's third corner.
  const auto outside = [&](const vec3& e, const vec3& third, const vec3& p, const vec3& q) {
    const int side = orient2d_sign(v, e, third, i, j);
    return side != 0 && orient2d_sign(v, e, p, i, j) == -side && orient2d_sign(v, e, q, i, j) == -side;
  };
  return outside(a1, a2, b1, b2) || outside(a2, a1, b1, b2) || outside(b1, b2, a1, a2) || outside(b2, b1, a1, a2);
}

bool coplanar_apart_at_vertex(const vec3& v, const vec3& a1, const vec3& a2, const vec3& b1, const vec3& b2) {
  for (int k = 0; k < 3; ++k)
    if (a1[k] == v[k] && a2[k] == v[k] && b1[k] == v[k] && b2[k] == v[k])
      return apart_at_vertex_along(v, a1, a2, b1, b2, k);
  return false;
}

// The axis along which triangle (a, b, c) projects largest (its normal's
// largest component, in floating point): projecting along it maps the
// triangle's plane one to one onto the other two axes' plane.
int dominant_axis(const vec3& a, const vec3& b, const vec3& c) {
  const vec3 n = glm::cross(b - a, c - a);
  const double x = std::fabs(n.x), y = std::fabs(n.y), z = std::fabs(n.z);
  return x >= y && x >= z ? 0 : y >= z ? 1 : 2;
}

// Sign of orient3d(a, b, c, d) = det[b - a, c - a, d - a] when floating
// point certifies it (Shewchuk's stage-A error bound), else 0.
int orient3d_sign(const vec3& a, const vec3& b, const vec3& c, const vec3& d) {
  const double adx = a.x - d.x, bdx = b.x - d.x, cdx = c.x - d.x;
  const double ady = a.y - d.y, bdy = b.y - d.y, cdy = c.y - d.y;
  const double adz = a.z - d.z, bdz = b.z - d.z, cdz = c.z - d.z;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double det = adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
  const double permanent = (std::fabs(bdxcdy) + std::fabs(cdxbdy)) * std::fabs(adz) +
                           (std::fabs(cdxady) + std::fabs(adxcdy)) * std::fabs(bdz) +
                           (std::fabs(adxbdy) + std::fabs(bdxady)) * std::fabs(cdz);
  const double bound = 7.771561172376103e-16 * permanent;
  if (!(bound > 1e-290)) return 0;  // tiny (or zero) products: the bound assumes no underflow
  return det > bound ? 1 : -det > bound ? -1 : 0;
}

// All of p, q (and r, unless null) strictly on one side of the plane of
// triangle (a, b, c), certified.
bool strictly_one_side(const vec3& a, const vec3& b, const vec3& c, const vec3& p, const vec3& q, const vec3* r) {
  const int sp = orient3d_sign(a, b, c, p);
  if (sp == 0 || orient3d_sign(a, b, c, q) != sp) return false;
  return !r || orient3d_sign(a, b, c, *r) == sp;
}

// The axis whose coordinate all the points share exactly (they lie in one
// axis-aligned plane, so 2-D orientations there are exact), or -1.
int common_axis_plane(std::initializer_list<const vec3*> pts) {
  for (int k = 0; k < 3; ++k) {
    bool same = true;
    for (const vec3* p : pts) same = same && (*p)[k] == (**pts.begin())[k];
    if (same) return k;
  }
  return -1;
}

// Two triangles in the axis plane `axis` are certified apart: some edge line
// of one has the other's three corners strictly on the side away from its
// own third corner.
bool apart_in_plane(const vec3* a[3], const vec3* b[3], int axis) {
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  const auto separates = [&](const vec3* const t[3], const vec3* const o[3]) {
    for (int e = 0; e < 3; ++e) {
      const vec3 &p = *t[e], &q = *t[(e + 1) % 3], &r = *t[(e + 2) % 3];
      const int side = orient2d_sign(p, q, r, i, j);
      if (side == 0) continue;
      bool all = true;
      for (int k = 0; k < 3 && all; ++k) all = orient2d_sign(p, q, *o[k], i, j) == -side;
      if (all) return true;
    }
    return false;
  };
  return separates(a, b) || separates(b, a);
}

bool intersect(const Mesh& mesh, const std::vector<Point>& pts, index_t ta, index_t tb) {
  const auto& A = mesh.triangles[ta];
  const auto& B = mesh.triangles[tb];
  int shared = 0;
  std::array<int, 3> in_b{-1, -1, -1};  // position in B of A's corner, or -1
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (A[static_cast<std::size_t>(i)] == B[static_cast<std::size_t>(j)]) {
        in_b[static_cast<std::size_t>(i)] = j;
        ++shared;
      }
  const auto P = [&](index_t v) -> const Point& { return pts[v]; };
  const auto& X = mesh.positions;
  if (shared == 0) {
    // Certified separation by either triangle's plane (most candidate pairs
    // of the box sweep), else the exact test.
    if (strictly_one_side(X[A[0]], X[A[1]], X[A[2]], X[B[0]], X[B[1]], &X[B[2]]) ||
        strictly_one_side(X[B[0]], X[B[1]], X[B[2]], X[A[0]], X[A[1]], &X[A[2]]))
      return false;
    // Both in one axis plane (a flat face of a part): exact 2-D separation.
    const vec3* a[3] = {&X[A[0]], &X[A[1]], &X[A[2]]};
    const vec3* b[3] = {&X[B[0]], &X[B[1]], &X[B[2]]};
    if (const int axis = common_axis_plane({a[0], a[1], a[2], b[0], b[1], b[2]}); axis >= 0 && apart_in_plane(a, b, axis))
      return false;
    // Disjoint shadows along any axis (certified): disjoint triangles.
    if (apart_in_plane(a, b, dominant_axis(X[A[0]], X[A[1]], X[A[2]]))) return false;
    return CGAL::do_intersect(Triangle(P(A[0]), P(A[1]), P(A[2])), Triangle(P(B[0]), P(B[1]), P(B[2])));
  }
  if (shared >= 3) return true;  // the same triangle twice
  const Triangle tA(P(A[0]), P(A[1]), P(A[2]));
  const Triangle tB(P(B[0]), P(B[1]), P(B[2]));
  if (shared == 1) {
    int ia = 0;
    while (in_b[static_cast<std::size_t>(ia)] < 0) ++ia;
    const int ib = in_b[static_cast<std::size_t>(ia)];
    // The other two corners of one strictly on one side of the other's
    // plane: they meet only at the shared vertex (certified).
    if (strictly_one_side(X[A[0]], X[A[1]], X[A[2]], X[B[static_cast<std::size_t>((ib + 1) % 3)]],
                          X[B[static_cast<std::size_t>((ib + 2) % 3)]], nullptr) ||
        strictly_one_side(X[B[0]], X[B[1]], X[B[2]], X[A[static_cast<std::size_t>((ia + 1) % 3)]],
                          X[A[static_cast<std::size_t>((ia + 2) % 3)]], nullptr))
      return false;
    if (coplanar_apart_at_vertex(X[A[static_cast<std::size_t>(ia)]], X[A[static_cast<std::size_t>((ia + 1) % 3)]],
                                 X[A[static_cast<std::size_t>((ia + 2) % 3)]], X[B[static_cast<std::size_t>((ib + 1) % 3)]],
                                 X[B[static_cast<std::size_t>((ib + 2) % 3)]]))
      return false;  // the exact predicates agree (certified signs); far cheaper on flat faces
    {
      // Shadows along A's dominant axis (one to one on A's plane) that meet
      // only at the shared vertex: so do the triangles.
      const vec3& v = X[A[static_cast<std::size_t>(ia)]];
      const vec3 &a1 = X[A[static_cast<std::size_t>((ia + 1) % 3)]], &a2 = X[A[static_cast<std::size_t>((ia + 2) % 3)]];
      const int axis = dominant_axis(v, a1, a2);
      if (orient2d_sign(v, a1, a2, (axis + 1) % 3, (axis + 2) % 3) != 0 &&
          apart_at_vertex_along(v, a1, a2, X[B[static_cast<std::size_t>((ib + 1) % 3)]],
                                X[B[static_cast<std::size_t>((ib + 2) % 3)]], axis))
        return false;
    }
    const Segment oa(P(A[static_cast<std::size_t>((ia + 1) % 3)]), P(A[static_cast<std::size_t>((ia + 2) % 3)]));
    const Segment ob(P(B[static_cast<std::size_t>((ib + 1) % 3)]), P(B[static_cast<std::size_t>((ib + 2) % 3)]));
    return CGAL::do_intersect(oa, tB) || CGAL::do_intersect(ob, tA);
  }
  // Two shared corners (an edge p-q): they intersect only when folded onto
  // each other, i.e. coplanar with the opposite corners on the same side.
  int ra = 0;
  while (in_b[static_cast<std::size_t>(ra)] >= 0) ++ra;
  const index_t r = A[static_cast<std::size_t>(ra)];
  const index_t p = A[static_cast<std::size_t>((ra + 1) % 3)], q = A[static_cast<std::size_t>((ra + 2) % 3)];
  index_t s = B[0];
  for (const index_t v : B)
    if (v != p && v != q) s = v;
  if (orient3d_sign(X[p], X[q], X[r], X[s]) != 0) return false;  // certified not coplanar
  // In one axis plane: folded exactly when r and s are on the same side of
  // the line p-q (exact 2-D signs; unfolded neighbours on a flat face).
  if (const int axis = common_axis_plane({&X[p], &X[q], &X[r], &X[s]}); axis >= 0) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    const int sr = orient2d_sign(X[p], X[q], X[r], i, j), ss = orient2d_sign(X[p], X[q], X[s], i, j);
    if (sr != 0 && ss != 0) return sr == ss;
  }
  {
    // r and s on opposite sides of p-q in a one-to-one shadow of A's plane
    // (certified): not folded (coplanar, they would be so in the plane too).
    const int axis = dominant_axis(X[p], X[q], X[r]);
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    const int sr = orient2d_sign(X[p], X[q], X[r], i, j), ss = orient2d_sign(X[p], X[q], X[s], i, j);
    if (sr != 0 && ss != 0 && sr != ss) return false;
  }
  if (!CGAL::coplanar(P(p), P(q), P(r), P(s))) return false;
  return CGAL::coplanar_orientation(P(p), P(q), P(r), P(s)) == CGAL::POSITIVE;
}

// Broad phase on a uniform grid of cell g, for meshes of small triangles
// of similar size (CGAL's box sweep degenerates when many boxes are flat in
// one axis, as on the faces of a box). Every pair of closed boxes that
// overlap is passed to visit(i, j, worker) once: in the cell holding the low
// corner of their overlap, unless skip(i, j) says the pair of boxes i and j
// is not wanted. The cells are visited in parallel; `worker` (< the number
// of chunks, see the return value, at most kMaxGridChunks) tells the calls of one task apart, so
// visit can keep per-worker results. Returns the number of chunks, or 0
// (nothing visited) when a box spans more than 8 cells on an axis or the
// grid would be too large.
constexpr std::size_t kMaxGridChunks = 64;  ///< grid_pairs visits at most this many chunks

template <class Skip, class Visit>
std::size_t grid_pairs(const std::vector<Box>& boxes, double g, const Skip& skip, const Visit& visit) {
  if (boxes.empty()) return 1;
  const std::size_t n = boxes.size();
  double lo[3] = {boxes[0].min_coord(0), boxes[0].min_coord(1), boxes[0].min_coord(2)};
  for (const Box& b : boxes)
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], b.min_coord(d));
  const auto cell = [&](double v, int d) { return static_cast<std::int64_t>(std::floor((v - lo[d]) / g)); };
  // Each box's cell range, and its number of cells.
  std::vector<std::array<std::uint32_t, 6>> range(n);
  std::vector<std::size_t> count(n + 1, 0);
  std::atomic<bool> fits{true};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      std::size_t c = 1;
      for (int d = 0; d < 3; ++d) {
        const std::int64_t c0 = cell(boxes[i].min_coord(d), d), c1 = cell(boxes[i].max_coord(d), d);
        if (!(c1 - c0 <= 8 && c1 < (1 << 20) && c0 >= 0)) {
          fits.store(false, std::memory_order_relaxed);
          return;
        }
        range[i][static_cast<std::size_t>(d)] = static_cast<std::uint32_t>(c0);
        range[i][static_cast<std::size_t>(d) + 3] = static_cast<std::uint32_t>(c1);
        c *= static_cast<std::size_t>(c1 - c0 + 1);
      }
      count[i + 1] = c;
    }
  });
  if (!fits) return 0;
  // Cell keys packed into as few bits as the grid needs (for the radix sort).
  std::uint32_t top[3] = {0, 0, 0};
  for (const auto& rg : range)
    for (int d = 0; d < 3; ++d) top[d] = std::max(top[d], rg[static_cast<std::size_t>(d) + 3]);
  int bits[3];
  for (int d = 0; d < 3; ++d) {
    bits[d] = 1;
    while ((std::uint64_t(1) << bits[d]) <= top[d]) ++bits[d];
  }
  const int key_bits = bits[0] + bits[1] + bits[2];
  const auto key_of = [&](std::uint64_t x, std::uint64_t y, std::uint64_t z) {
    return (x << (bits[1] + bits[2])) | (y << bits[2]) | z;
  };
  for (std::size_t i = 0; i < n; ++i) count[i + 1] += count[i];
  struct Entry {
    std::uint64_t key;
    std::uint32_t box;
  };
  std::vector<Entry> entries(count[n]), other(count[n]);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t i = r.begin(); i < r.end(); ++i) {
      const auto& rg = range[i];
      std::size_t q = count[i];
      for (std::uint32_t x = rg[0]; x <= rg[3]; ++x)
        for (std::uint32_t y = rg[1]; y <= rg[4]; ++y)
          for (std::uint32_t z = rg[2]; z <= rg[5]; ++z) entries[q++] = {key_of(x, y, z), static_cast<std::uint32_t>(i)};
    }
  });
  // Grouped by cell: least significant digit radix sort (stable, so a
  // cell's boxes keep their order), 11 bits per pass.
  constexpr int kDigit = 11;
  for (int shift = 0; shift < key_bits; shift += kDigit) {
    std::vector<std::size_t> start(std::size_t(1) << kDigit, 0);
    const std::uint64_t mask = (std::uint64_t(1) << kDigit) - 1;
    for (const Entry& e : entries) ++start[(e.key >> shift) & mask];
    std::size_t sum = 0;
    for (auto& c : start) {
      const std::size_t k = c;
      c = sum;
      sum += k;
    }
    for (const Entry& e : entries) other[start[(e.key >> shift) & mask]++] = e;
    entries.swap(other);
  }
  // Chunks of whole cells, visited in parallel.
  const std::size_t m = entries.size();
  const std::size_t chunks = std::max<std::size_t>(1, std::min<std::size_t>(kMaxGridChunks, m / 2048));
  std::vector<std::size_t> cut(chunks + 1, m);
  cut[0] = 0;
  for (std::size_t c = 1; c < chunks; ++c) {
    std::size_t q = std::max(cut[c - 1], c * m / chunks);
    while (q > 0 && q < m && entries[q].key == entries[q - 1].key) ++q;
    cut[c] = q;
  }
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    for (std::size_t a = cut[c]; a < cut[c + 1];) {
      std::size_t e = a;
      while (e < m && entries[e].key == entries[a].key) ++e;
      const std::uint64_t key = entries[a].key;
      for (std::size_t i = a; i < e; ++i)
        for (std::size_t j = i + 1; j < e; ++j) {
          if (skip(entries[i].box, entries[j].box)) continue;
          const Box &p = boxes[entries[i].box], &q = boxes[entries[j].box];
          bool overlap = true;
          std::uint64_t owner[3];
          for (int d = 0; d < 3 && overlap; ++d) {
            const double l = std::max(p.min_coord(d), q.min_coord(d)), u = std::min(p.max_coord(d), q.max_coord(d));
            overlap = l <= u;
            owner[d] = static_cast<std::uint64_t>(cell(l, d));
          }
          if (overlap && key_of(owner[0], owner[1], owner[2]) == key)
            visit(static_cast<index_t>(p.info()), static_cast<index_t>(q.info()), c);
        }
      a = e;
    }
  });
  return chunks;
}

}  // namespace

std::size_t self_intersections(const Mesh& mesh, const std::vector<char>& skip,
                               std::size_t max_reported,
                               std::vector<std::array<index_t, 2>>& pairs,
                               const std::vector<char>* seed, double grid_cell, const CancelToken* cancel) {
  const auto check_cancel = [cancel] {
    if (cancel) cancel->throw_if_cancelled("check_mesh (self-intersections)");
  };
  std::vector<Point> pts;
  pts.reserve(mesh.positions.size());
  for (const auto& p : mesh.positions) pts.emplace_back(p.x, p.y, p.z);
  std::vector<Box> boxes;
  boxes.reserve(mesh.triangles.size());
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (skip[t]) continue;
    const auto& f = mesh.triangles[t];
    boxes.emplace_back(pts[f[0]].bbox() + pts[f[1]].bbox() + pts[f[2]].bbox(), t);
  }
  // Candidate pairs from the boxes, decided in parallel (the exact tests
  // are most of the cost); the sort makes the order deterministic.
  std::vector<std::array<index_t, 2>> found;
  const auto wanted = [&](index_t ta, index_t tb) { return !seed || (*seed)[ta] || (*seed)[tb]; };
  // (With seeds, pairs of two other triangles are not wanted: the grid skips
  // them before their boxes are compared.)
  const auto unwanted = [&](std::uint32_t i, std::uint32_t j) {
    return seed && !(*seed)[boxes[i].info()] && !(*seed)[boxes[j].info()];
  };
  std::vector<std::vector<std::array<index_t, 2>>> per_chunk(kMaxGridChunks);
  const auto visit = [&](index_t ta, index_t tb, std::size_t chunk) {
    check_cancel();  // (a relaxed load: cheap beside the exact test)
    if (intersect(mesh, pts, ta, tb)) per_chunk[chunk].push_back({std::min(ta, tb), std::max(ta, tb)});
  };
  if (grid_cell > 0.0 && grid_pairs(boxes, grid_cell, unwanted, visit) > 0) {
    for (const auto& part : per_chunk) found.insert(found.end(), part.begin(), part.end());
  } else {
    // CGAL's box sweep (sequential) in batches, each decided in parallel.
    std::vector<std::array<index_t, 2>> batch;
    std::mutex found_mutex;
    constexpr std::size_t kBatch = 1 << 18;
    const auto decide = [&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, batch.size(), 1024), [&](const auto& r) {
        check_cancel();
        std::vector<std::array<index_t, 2>> local;
        for (std::size_t i = r.begin(); i < r.end(); ++i)
          if (intersect(mesh, pts, batch[i][0], batch[i][1])) local.push_back(batch[i]);
        if (local.empty()) return;
        const std::lock_guard<std::mutex> lock(found_mutex);
        found.insert(found.end(), local.begin(), local.end());
      });
      batch.clear();
    };
    CGAL::box_self_intersection_d<CGAL::Sequential_tag>(boxes.begin(), boxes.end(), [&](const Box& a, const Box& b) {
      const auto ta = static_cast<index_t>(a.info()), tb = static_cast<index_t>(b.info());
      if (!wanted(ta, tb)) return;
      if ((batch.size() & 4095) == 0) check_cancel();
      batch.push_back({std::min(ta, tb), std::max(ta, tb)});
      if (batch.size() == kBatch) decide();
    });
    decide();
  }
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  const std::size_t count = found.size();
  if (found.size() > max_reported) found.resize(max_reported);
  pairs = std::move(found);
  return count;
}

}  // namespace geom::detail
