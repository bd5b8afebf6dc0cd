// Polygon-with-holes triangulation: CGAL constrained Delaunay triangulation,
// inside faces selected by nesting depth. The only CGAL triangulation TU.
#include <geom/mesh/triangulate.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <string>

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <geom/core/error.hpp>

#include "orient_impl.hpp"
#include "core/format_impl.hpp"

namespace geom {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::size_t, K>;
using Fb0 = CGAL::Constrained_triangulation_face_base_2<K>;
using Fb = CGAL::Triangulation_face_base_with_info_2<int, K, Fb0>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::No_constraint_intersection_tag>;
using P2 = K::Point_2;

constexpr const char* kWho = "triangulate_polygon";

std::string pt(const vec2& p) {
  return "(" + detail::num(p.x) + ", " + detail::num(p.y) + ")";
}

// Do the closed segments ab and cd intersect (exact predicates)?
bool segments_intersect(const P2& a, const P2& b, const P2& c, const P2& d) {
  return CGAL::do_intersect(K::Segment_2(a, b), K::Segment_2(c, d));
}

void check_input(const std::vector<std::vector<vec2>>& loops) {
  if (loops.empty())
    throw Error(ErrorCode::InvalidArgument, std::string(kWho) + ": at least one loop (the outer boundary) is needed");
  std::size_t total = 0;
  for (std::size_t l = 0; l < loops.size(); ++l) {
    if (loops[l].size() < 3)
      throw Error(ErrorCode::InvalidArgument, std::string(kWho) + ": loop " + std::to_string(l) +
                                                  " has " + std::to_string(loops[l].size()) +
                                                  " vertices (at least 3 needed)");
    for (std::size_t i = 0; i < loops[l].size(); ++i)
      if (!std::isfinite(loops[l][i].x) || !std::isfinite(loops[l][i].y))
        throw Error(ErrorCode::InvalidArgument, std::string(kWho) + ": loop " + std::to_string(l) +
                                                    " vertex " + std::to_string(i) + " is not finite");
    total += loops[l].size();
  }
  // Coincident vertices.
  struct Ref {
    vec2 p;
    std::size_t loop, index;
  };
  std::vector<Ref> refs;
  refs.reserve(total);
  for (std::size_t l = 0; l < loops.size(); ++l)
    for (std::size_t i = 0; i < loops[l].size(); ++i) refs.push_back({loops[l][i], l, i});
  std::sort(refs.begin(), refs.end(), [](const Ref& a, const Ref& b) {
    return a.p.x != b.p.x ? a.p.x < b.p.x : a.p.y < b.p.y;
  });
  for (std::size_t i = 1; i < refs.size(); ++i)
    if (refs[i].p == refs[i - 1].p)
      throw Error(ErrorCode::InvalidArgument,
                  std::string(kWho) + ": vertices coincide (loop " + std::to_string(refs[i - 1].loop) +
                      " vertex " + std::to_string(refs[i - 1].index) + " and loop " +
                      std::to_string(refs[i].loop) + " vertex " + std::to_string(refs[i].index) +
                      " at " + pt(refs[i].p) + ")");
  // Crossing edges, with names; quadratic, so only for moderate inputs (the
  // triangulation itself detects crossings in larger ones).
  if (total > 4000) return;
  struct E {
    P2 a, b;
    std::size_t loop, index, n;
  };
  std::vector<E> edges;
  for (std::size_t l = 0; l < loops.size(); ++l) {
    const auto& L = loops[l];
    for (std::size_t i = 0; i < L.size(); ++i) {
      const vec2 &a = L[i], &b = L[(i + 1) % L.size()];
      edges.push_back({P2(a.x, a.y), P2(b.x, b.y), l, i, L.size()});
    }
  }
  for (std::size_t i = 0; i < edges.size(); ++i)
    for (std::size_t j = i + 1; j < edges.size(); ++j) {
      const E &e = edges[i], &f = edges[j];
      if (e.loop == f.loop) {
        const bool adjacent = (e.index + 1) % e.n == f.index || (f.index + 1) % f.n == e.index;
        if (adjacent) {
          // Neighbours share a corner; they only overlap when folded back.
          const P2& shared = (e.index + 1) % e.n == f.index ? e.b : e.a;
          const P2& other_e = (e.index + 1) % e.n == f.index ? e.a : e.b;
          const P2& other_f = (e.index + 1) % e.n == f.index ? f.b : f.a;
          if (CGAL::orientation(other_e, shared, other_f) != CGAL::COLLINEAR) continue;
          if (!CGAL::collinear_are_ordered_along_line(other_e, shared, other_f)) {
          } else {
            continue;
          }
        }
      }
      if (segments_intersect(e.a, e.b, f.a, f.b))
        throw Error(ErrorCode::InvalidArgument,
                    std::string(kWho) + ": the loops intersect (loop " + std::to_string(e.loop) +
                        " edge " + std::to_string(e.index) + " and loop " + std::to_string(f.loop) +
                        " edge " + std::to_string(f.index) + ")");
    }
}

// One small loop that is certified strictly convex (every corner strictly on
// the same side of every edge line): its Delaunay triangulation directly,
// which is what the constrained triangulation gives (up to the choice among
// cocircular corners), without building one. False: not such a loop.
bool triangulate_convex(const std::vector<vec2>& L, std::vector<Mesh::Triangle>& out) {
  const std::size_t n = L.size();
  constexpr std::size_t kMaxConvex = 32;
  if (n < 3 || n > kMaxConvex) return false;
  for (const vec2& p : L)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
  const int side = detail::orient2d_sign(L[0], L[1], L[2]);
  if (side == 0) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const vec2 &a = L[i], &b = L[(i + 1) % n];
    for (std::size_t k = 2; k < n; ++k)
      if (detail::orient2d_sign(a, b, L[(i + k) % n]) != side) return false;
  }
  // Corner j of the counter-clockwise order.
  const auto at = [&](std::size_t j) { return side > 0 ? j : n - 1 - j; };
  const auto inside_circle = [&](std::size_t a, std::size_t b, std::size_t c, std::size_t d) {
    const vec2 &pa = L[at(a)], &pb = L[at(b)], &pc = L[at(c)], &pd = L[at(d)];
    const double ax = pa.x - pd.x, ay = pa.y - pd.y, bx = pb.x - pd.x, by = pb.y - pd.y;
    const double cx = pc.x - pd.x, cy = pc.y - pd.y;
    return (ax * ax + ay * ay) * (bx * cy - cx * by) - (bx * bx + by * by) * (ax * cy - cx * ay) +
               (cx * cx + cy * cy) * (ax * by - bx * ay) > 0.0;
  };
  // The triangle on chord (i, j) takes the corner between them whose circle
  // holds no other one (it sees the chord under the largest angle).
  std::size_t stack[2 * kMaxConvex][2];
  std::size_t top = 0;
  stack[top][0] = 0;
  stack[top++][1] = n - 1;
  out.clear();
  while (top > 0) {
    const std::size_t i = stack[--top][0], j = stack[top][1];
    if (j < i + 2) continue;
    std::size_t k = i + 1;
    for (std::size_t m = i + 2; m < j; ++m)
      if (inside_circle(i, k, j, m)) k = m;
    out.push_back({static_cast<index_t>(at(i)), static_cast<index_t>(at(k)), static_cast<index_t>(at(j))});
    stack[top][0] = i;
    stack[top++][1] = k;
    stack[top][0] = k;
    stack[top++][1] = j;
  }
  for (auto& t : out) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  std::sort(out.begin(), out.end());
  return true;
}

}  // namespace

std::vector<Mesh::Triangle> triangulate_polygon(const std::vector<std::vector<vec2>>& loops) {
  if (loops.size() == 1) {
    std::vector<Mesh::Triangle> out;
    if (triangulate_convex(loops[0], out)) return out;
  }
  check_input(loops);
  CDT cdt;
  std::size_t base = 0;
  try {
    for (const auto& L : loops) {
      std::vector<CDT::Vertex_handle> vh;
      vh.reserve(L.size());
      for (std::size_t i = 0; i < L.size(); ++i) {
        auto v = cdt.insert(P2(L[i].x, L[i].y));
        v->info() = base + i;
        vh.push_back(v);
      }
      for (std::size_t i = 0; i < L.size(); ++i)
        cdt.insert_constraint(vh[i], vh[(i + 1) % L.size()]);
      base += L.size();
    }
  } catch (const CDT::Intersection_of_constraints_exception&) {
    throw Error(ErrorCode::InvalidArgument, std::string(kWho) + ": the loops intersect");
  }
  // Nesting depth: 0 outside, +1 across each constraint.
  for (auto f = cdt.all_faces_begin(); f != cdt.all_faces_end(); ++f) f->info() = -1;
  std::deque<std::pair<CDT::Face_handle, int>> border{{cdt.infinite_face(), 0}};
  while (!border.empty()) {
    auto [start, level] = border.front();
    border.pop_front();
    if (start->info() != -1) continue;
    std::deque<CDT::Face_handle> queue{start};
    start->info() = level;
    while (!queue.empty()) {
      const auto f = queue.front();
      queue.pop_front();
      for (int i = 0; i < 3; ++i) {
        const auto nb = f->neighbor(i);
        if (nb->info() != -1) continue;
        if (cdt.is_constrained(CDT::Edge(f, i))) {
          border.emplace_back(nb, level + 1);
        } else {
          nb->info() = level;
          queue.push_back(nb);
        }
      }
    }
  }
  std::vector<Mesh::Triangle> out;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
    if (f->info() % 2 == 1)
      out.push_back({static_cast<index_t>(f->vertex(0)->info()),
                     static_cast<index_t>(f->vertex(1)->info()),
                     static_cast<index_t>(f->vertex(2)->info())});
  // Deterministic order independent of CGAL's face storage.
  for (auto& t : out) std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  std::sort(out.begin(), out.end());
  return out;
}

Mesh triangulate_polygon(const std::vector<std::vector<vec3>>& loops, const vec3& normal) {
  if (loops.empty() || loops[0].size() < 3)
    throw Error(ErrorCode::InvalidArgument,
                std::string(kWho) + ": the outer loop needs at least 3 vertices");
  vec3 n = normal;
  if (n == vec3(0.0)) {
    const auto& L = loops[0];
    for (std::size_t i = 0; i < L.size(); ++i) {
      const vec3& a = L[i];
      const vec3& b = L[(i + 1) % L.size()];
      n.x += (a.y - b.y) * (a.z + b.z);
      n.y += (a.z - b.z) * (a.x + b.x);
      n.z += (a.x - b.x) * (a.y + b.y);
    }
  }
  const double len = glm::length(n);
  if (!(len > 0.0) || !std::isfinite(len))
    throw Error(ErrorCode::InvalidArgument,
                std::string(kWho) + ": the loops have no plane (zero or non-finite normal)");
  n /= len;
  // Orthonormal basis (u, v, n), right-handed so CCW in (u, v) faces along n.
  const vec3 a = std::fabs(n.x) < 0.9 ? vec3(1, 0, 0) : vec3(0, 1, 0);
  const vec3 u = glm::normalize(glm::cross(a, n));
  const vec3 v = glm::cross(n, u);
  Mesh mesh;
  std::vector<std::vector<vec2>> flat;
  for (const auto& L : loops) {
    auto& F = flat.emplace_back();
    for (const auto& p : L) {
      F.emplace_back(glm::dot(p, u), glm::dot(p, v));
      mesh.positions.push_back(p);
    }
  }
  mesh.triangles = triangulate_polygon(flat);
  return mesh;
}

}  // namespace geom
