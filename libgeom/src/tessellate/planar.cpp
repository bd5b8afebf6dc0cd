// Planar blocks of the adaptive mode (see brick_impl.hpp, reduce_planar_block).
//
// A block whose crossings all lie in one plane holds one flat polygon: the
// plane cut by the block's box, with a vertex on every lattice edge of the
// box's faces that the plane crosses. Its fine triangles are replaced by a
// triangulation of that polygon made of ears cut at its corners, which
// keeps every vertex on the block's faces (the blocks across share them, so
// the mesh stays closed and crack-free whatever those blocks do) and needs no
// error test (the polygon is the surface, to the planarity tolerance).
//
// Why the ears never put a triangle in a face of the block (which the block
// across could overlap): the polygon is convex with one side per face, the
// vertices inside a side are collinear with its ends, and an ear is cut only
// at a strictly convex vertex, between two sides: its diagonal joins points
// of two different sides, which share no face unless the polygon is the
// final triangle. The new triangles lie in the box (their corners are on its
// boundary and it is convex), as the fine ones did, so they meet the
// neighbours' triangles only along the shared face segments.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "brick_impl.hpp"

namespace geom::detail {

bool planar_candidate(const BlockMesh& m, double tol) {
  const std::size_t n = m.verts.size();
  if (n < 3 || !(tol > 0.0)) return false;
  for (const auto& v : m.verts)
    if (v.is_center()) return false;
  // A plane through three well-spread vertices: the first, the farthest
  // from it, and the one farthest from the line through those two.
  const vec3& p0 = m.positions[0];
  std::size_t i1 = 0;
  double d1 = 0.0;
  for (std::size_t i = 1; i < n; ++i)
    if (const double d = glm::dot(m.positions[i] - p0, m.positions[i] - p0); d > d1) {
      d1 = d;
      i1 = i;
    }
  const vec3 e = m.positions[i1] - p0;
  vec3 nrm(0.0);
  double best = 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    const vec3 c = glm::cross(e, m.positions[i] - p0);
    if (const double l = glm::dot(c, c); l > best) {
      best = l;
      nrm = c;
    }
  }
  const double len = glm::length(nrm);
  if (!(len > 0.0) || !(len > 1e-6 * d1)) return false;  // (nearly) collinear
  nrm /= len;
  for (std::size_t i = 1; i < n; ++i)
    if (!(std::fabs(glm::dot(m.positions[i] - p0, nrm)) <= tol)) return false;
  return true;
}

namespace {

// Reused by the bricks a thread reduces (most of a reduction's cost was its
// dozen allocations).
struct PlanarScratch {
  std::vector<vec3> cross;                      // per triangle: twice its area along its normal
  std::vector<unsigned char> faces;             // per vertex: the block face planes through its lattice edge
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::vector<std::vector<std::size_t>> loops;
  std::vector<std::uint32_t> loop, prev, next, corners, index;
  std::vector<vec2> q;
  std::vector<double> qual;
};

// The face planes of the box lo..hi through a lattice edge (bit 2d: the
// plane at lo[d], 2d + 1: at hi[d]; none along the edge's own axis): two
// edges share popcount(a & b) face planes (common_face_planes).
unsigned char face_bits(const KeyEdge& w, const std::array<std::int64_t, 3>& lo, const std::array<std::int64_t, 3>& hi) {
  unsigned bits = 0;
  for (unsigned d = 0; d < 3; ++d) {
    if (d == w.axis) continue;
    if (w.c[d] == lo[d]) bits |= 1u << (2 * d);
    if (w.c[d] == hi[d]) bits |= 2u << (2 * d);
  }
  return static_cast<unsigned char>(bits);
}

double cross2(const vec2& a, const vec2& b) { return a.x * b.y - a.y * b.x; }
double len2(const vec2& a) { return a.x * a.x + a.y * a.y; }

}  // namespace

bool reduce_planar_block(BlockMesh& m, const std::array<std::int64_t, 3>& lo, const std::array<std::int64_t, 3>& hi,
                         double max_edge) {
  const std::size_t nv = m.keys.size(), nt = m.tris.size();
  if (nt < 2 || m.num_comps != 1 || m.positions.size() != nv) return false;
  thread_local PlanarScratch s;
  const std::size_t fine_tris = nt;
  // The polygon's normal, along the triangles (every one must face along it,
  // to 1e-12 of its area; compared squared).
  s.cross.resize(nt);
  vec3 nrm(0.0);
  for (std::size_t i = 0; i < nt; ++i) {
    const auto& t = m.tris[i];
    s.cross[i] = glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]);
    nrm += s.cross[i];
  }
  const double nl = glm::length(nrm);
  if (!(nl > 0.0)) return false;
  nrm /= nl;
  constexpr double kFacing = (1.0 - 1e-12) * (1.0 - 1e-12);
  for (const vec3& c : s.cross) {
    const double l2 = glm::dot(c, c), d = glm::dot(c, nrm);
    if (!(l2 > 0.0) || !(d >= 0.0) || !(d * d >= kFacing * l2)) return false;
  }
  s.faces.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    const KeyEdge w = decode_key(m.keys[i]);
    if (w.axis == kCenterAxis) return false;
    s.faces[i] = face_bits(w, lo, hi);
  }
  const auto share_face = [&](std::uint32_t a, std::uint32_t b) { return (s.faces[a] & s.faces[b]) != 0; };
  // Boundary edges: marching-cubes edges in a face of the block (no
  // triangle lies in one, so exactly those have no twin in the block).
  auto& edges = s.edges;
  edges.clear();
  for (const auto& t : m.tris)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = t[k], b = t[(k + 1) % 3];
      if (share_face(a, b)) edges.emplace_back(a, b);
    }
  // One disc: V - E + F = 1 with E = (3F + boundary) / 2.
  if (edges.size() < 3 || (3 * nt + edges.size()) % 2 != 0) return false;
  if (static_cast<std::int64_t>(nv) - static_cast<std::int64_t>((3 * nt + edges.size()) / 2) +
          static_cast<std::int64_t>(nt) != 1)
    return false;
  // The loop (one, without a pinch), from its smallest vertex.
  std::sort(edges.begin(), edges.end());
  if (!edge_loops(edges, [](const auto& e) { return e.first; }, [](const auto& e) { return e.second; }, s.loops) ||
      s.loops.size() != 1)
    return false;
  auto& loop = s.loop;
  loop.clear();
  for (const std::size_t e : s.loops[0]) loop.push_back(edges[e].first);
  // In the plane: (u, w, nrm) right-handed, the loop counter-clockwise.
  const vec3 u = glm::normalize(std::fabs(nrm.x) < 0.6 ? glm::cross(nrm, vec3(1, 0, 0)) : glm::cross(nrm, vec3(0, 1, 0)));
  const vec3 w = glm::cross(nrm, u);
  const std::size_t n = loop.size();
  auto& q = s.q;
  q.resize(n);
  for (std::size_t i = 0; i < n; ++i) q[i] = {glm::dot(m.positions[loop[i]], u), glm::dot(m.positions[loop[i]], w)};
  double area2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) area2 += cross2(q[i], q[(i + 1) % n]);
  if (!(area2 > 0.0)) return false;
  // Convex, up to rounding along its sides (a crossing kept 2^-32 cells off a
  // lattice corner that lies on the plane can make a vertex reflex by far
  // more: such a brick takes the normal path). The tolerances below are on
  // |e0 x e1| / (|e0| |e1|), compared squared.
  for (std::size_t i = 0; i < n; ++i) {
    const vec2 e0 = q[i] - q[(i + n - 1) % n], e1 = q[(i + 1) % n] - q[i];
    const double cr = cross2(e0, e1);
    if (!(cr >= 0.0) && !(cr * cr <= 1e-24 * len2(e0) * len2(e1))) return false;
  }
  // Ears at strictly convex corners, the best-shaped first (twice the area
  // over the longest edge squared), until three are left; the corners are
  // kept in a short list (a convex polygon has at most six, and an ear
  // changes only its two neighbours).
  auto &prev = s.prev, &next = s.next;
  prev.resize(n);
  next.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    prev[i] = static_cast<std::uint32_t>((i + n - 1) % n);
    next[i] = static_cast<std::uint32_t>((i + 1) % n);
  }
  const double max_edge2 = max_edge > 0.0 ? max_edge * max_edge : 0.0;
  const auto quality = [&](std::uint32_t i) {
    const vec2 a = q[prev[i]], b = q[i], c = q[next[i]];
    const vec2 e0 = b - a, e1 = c - b, e2 = a - c;
    const double s0 = len2(e0), s1 = len2(e1), s2 = len2(e2);
    const double cr = cross2(e0, e1);  // > 0: convex
    if (!(cr > 0.0) || !(cr * cr > 1e-18 * s0 * s1) || !(s2 > 0.0)) return -1.0;
    if (max_edge2 > 0.0 && s2 > max_edge2) return -1.0;  // (in the plane: the same length)
    // No diagonal in a face plane (cannot happen for a convex polygon with
    // one side per face; checked, being cheap).
    if (share_face(loop[prev[i]], loop[next[i]])) return -1.0;
    return cr / std::max({s0, s1, s2});
  };
  auto& qual = s.qual;
  qual.resize(n);
  auto& corners = s.corners;
  corners.clear();
  for (std::uint32_t i = 0; i < n; ++i)
    if ((qual[i] = quality(i)) > 0.0) corners.push_back(i);
  std::vector<Mesh::Triangle> tris;
  tris.reserve(n - 2);
  std::uint32_t any = 0;  // a vertex still in the polygon
  for (std::size_t left = n; left > 3; --left) {
    std::size_t best = corners.size();
    for (std::size_t k = 0; k < corners.size(); ++k)
      if (best == corners.size() || qual[corners[k]] > qual[corners[best]]) best = k;
    if (best == corners.size()) return false;
    const std::uint32_t i = corners[best];
    const std::uint32_t a = prev[i], b = next[i];
    tris.push_back({loop[a], loop[i], loop[b]});
    next[a] = b;
    prev[b] = a;
    any = a;
    corners.erase(corners.begin() + static_cast<std::ptrdiff_t>(best));
    if (left - 1 == 3) break;
    for (const std::uint32_t j : {a, b}) {
      const auto at = std::find(corners.begin(), corners.end(), j);
      qual[j] = quality(j);
      if (qual[j] > 0.0 && at == corners.end()) corners.push_back(j);
      if (!(qual[j] > 0.0) && at != corners.end()) corners.erase(at);
    }
    std::sort(corners.begin(), corners.end());  // (ties go the same way every time)
  }
  {
    // The last three: a proper triangle.
    const std::uint32_t a = any, b = next[a], c = next[b];
    const vec2 e0 = q[b] - q[a], e1 = q[c] - q[b];
    const double cr = cross2(e0, e1);
    if (!(cr > 0.0) || !(cr * cr > 1e-18 * len2(e0) * len2(e1))) return false;
    tris.push_back({loop[a], loop[b], loop[c]});
  }
  // Only the loop's vertices stay, in their order.
  std::sort(loop.begin(), loop.end());
  auto& index = s.index;
  index.resize(nv);
  for (std::size_t k = 0; k < n; ++k) index[loop[k]] = static_cast<std::uint32_t>(k);
  std::vector<std::uint64_t> keys(n);
  std::vector<vec3> positions(n);
  for (std::size_t k = 0; k < n; ++k) {
    keys[k] = m.keys[loop[k]];
    positions[k] = m.positions[loop[k]];
  }
  for (auto& t : tris)
    for (auto& c : t) c = index[c];
  m.keys.swap(keys);
  m.positions.swap(positions);
  m.tris.swap(tris);
  m.comp.assign(m.keys.size(), 0);
  m.feature.assign(m.keys.size(), 0);
  m.normals.clear();
  m.base_vertices = m.keys.size();
  release(m.loops);
  release(m.loop_verts);
  release(m.saved_centers);
  m.planar = true;
  m.fine_triangles = fine_tris;
  return true;
}

}  // namespace geom::detail
