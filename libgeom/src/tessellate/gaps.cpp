// Feature mode: closing the gaps in chains of feature vertices (see
// brick_impl.hpp, close_feature_gaps).
//
// A cell whose feature point cannot be used (typically a sharp edge that
// clips a corner of the cell, so the fan around the point would fold) is
// triangulated plainly, and the sharp edge is cut off there: a notch of up to
// a tenth of a cell in the chain. The sharp edge crosses the cell's faces
// between two marching-cubes vertices on different sides of it; the pass
// inserts the crossing point X on that mesh edge (the point of the face plane
// on both surfaces, re-linearized with the field), splits the fans across it
// and re-fans the plain cell from its crossing points, so the chain runs
// ... - F - X - X' - F' - ... along the edge. Every split is checked for folds
// and the result for manifold edges; anything that does not pass is left as
// it was. Candidate edges are taken in vertex order and the new vertices
// appended in that order, so the result does not depend on the threads.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "brick_impl.hpp"

namespace geom::detail {

namespace {

// The cell face square holding the lattice edges of both vertices: its
// normal axis and its lower corner; false when they share no face.
bool common_face(const KeyEdge& a, const KeyEdge& b, int& axis, std::int64_t lo[3]) {
  for (int f = 0; f < 3; ++f) {
    if (static_cast<unsigned>(f) == a.axis || static_cast<unsigned>(f) == b.axis || a.c[f] != b.c[f]) continue;
    bool ok = true;
    for (int d = 0; d < 3 && ok; ++d) {
      if (d == f) {
        lo[d] = a.c[d];
        continue;
      }
      // Both edges lie on the square [lo, lo + 1] along d.
      const std::int64_t amin = a.c[d], amax = a.c[d] + (a.axis == static_cast<unsigned>(d) ? 1 : 0);
      const std::int64_t bmin = b.c[d], bmax = b.c[d] + (b.axis == static_cast<unsigned>(d) ? 1 : 0);
      const std::int64_t l = std::min(amin, bmin), u = std::max(amax, bmax);
      if (u - l != 1) ok = false;
      lo[d] = l;
    }
    if (ok) {
      axis = f;
      return true;
    }
  }
  return false;
}

// Point of the plane x[axis] = c on the planes n0·x = d0 and n1·x = d1.
bool three_planes(const vec3& n0, double d0, const vec3& n1, double d1, int axis, double c, vec3& x) {
  vec3 e(0.0);
  e[axis] = 1.0;
  const vec3 c01 = glm::cross(n1, e), c12 = glm::cross(e, n0), c20 = glm::cross(n0, n1);
  const double det = glm::dot(n0, c01);
  if (!(std::fabs(det) > 1e-6)) return false;  // the edge runs along the face
  x = (d0 * c01 + d1 * c12 + c * c20) / det;
  return std::isfinite(x.x) && std::isfinite(x.y) && std::isfinite(x.z);
}

// The sharp edge's crossing of the face between u (normal nu) and w (nw):
// start from the tangent planes at u and w, then twice take a point of each
// surface a distance delta from the estimate (delta = h/4, h/16), projected
// onto the surface within the face plane, and intersect their tangent planes
// with the face plane. With `strayed`, `ge` holds the field near the face
// (valid up to a cell from [lo, hi]): the points to project must stay
// within a quarter cell of the face square (a projection that would end
// more than h/2 away is refused, so only the Newton iterates between could
// leave that box, as inside a brick), else the answer is false with
// *strayed set, and the caller asks again with the whole field.
bool face_crossing(const vec3& pu, const vec3& nu, const vec3& pw, const vec3& nw, int axis, double plane,
                   const vec3& lo, const vec3& hi, double h, double cos_angle, GradientEvaluator& ge, vec3& out,
                   bool* strayed = nullptr) {
  vec3 x;
  if (!three_planes(nu, glm::dot(nu, pu), nw, glm::dot(nw, pw), axis, plane, x)) return false;
  for (const double delta : {0.25 * h, 0.0625 * h, 0.015625 * h}) {
    vec3 s[2], n[2];
    const vec3 ends[2] = {pu, pw}, sides[2] = {nu, nw};
    for (int k = 0; k < 2; ++k) {
      vec3 dir = ends[k] - x;
      dir[axis] = 0.0;
      const double dl = glm::length(dir);
      if (!(dl > 1e-12 * h)) return false;
      vec3 q = x + (std::min(delta, dl) / dl) * dir;
      if (strayed)
        for (int d = 0; d < 3; ++d)
          if (!(q[d] >= lo[d] - 0.25 * h && q[d] <= hi[d] + 0.25 * h)) {
            *strayed = true;
            return false;
          }
      if (!project_to_surface(ge, q, h, axis, n[k])) return false;
      if (glm::dot(n[k], sides[k]) < cos_angle) return false;  // jumped to another surface
      s[k] = q;
    }
    if (!three_planes(n[0], glm::dot(n[0], s[0]), n[1], glm::dot(n[1], s[1]), axis, plane, x)) return false;
  }
  x[axis] = plane;
  const double tol = 1e-9 * h;
  for (int d = 0; d < 3; ++d)
    if (!(x[d] >= lo[d] - tol && x[d] <= hi[d] + tol)) return false;
  // Near the segment, not on its ends.
  const vec3 e = pw - pu;
  const double t = std::clamp(glm::dot(x - pu, e) / glm::dot(e, e), 0.0, 1.0);
  if (!(glm::length(pu + t * e - x) <= 0.5 * h)) return false;
  if (!(glm::length(x - pu) > 1e-6 * h && glm::length(x - pw) > 1e-6 * h)) return false;
  out = x;
  return true;
}

std::uint64_t pair_key(index_t a, index_t b) { return (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b); }

struct PairHash {
  std::size_t operator()(std::uint64_t k) const noexcept { return std::hash<std::uint64_t>()(k * 0x9E3779B97F4A7C15ull); }
};

}  // namespace

std::uint64_t gap_vertex_key(std::uint64_t key_a, std::uint64_t key_b) {
  if (key_a > key_b) std::swap(key_a, key_b);
  std::uint64_t h = key_a * 0x9E3779B97F4A7C15ull ^ (key_b + 0x7F4A7C159E3779B9ull + (key_a << 6) + (key_a >> 2));
  h ^= h >> 29;
  return (h << 2) | kCenterAxis;  // decodes as "inside a cell"
}

std::size_t close_feature_gaps(Mesh& mesh, std::vector<std::uint8_t>& flags, std::vector<std::uint64_t>& keys,
                               const Lattice& lat, const FeatureOptions& f) {
  auto& T = mesh.triangles;
  auto& P = mesh.positions;
  auto& N = mesh.normals;
  const std::size_t nv = P.size();
  if (!f.tape || N.size() != nv || keys.size() != nv || flags.size() != nv) return 0;
  const double h = lat.h.x;

  // 1. Candidate edges: both ends plain marching-cubes vertices on one cell
  // face, their normals across the feature angle.
  struct Cand {
    index_t a, b;
    int axis;
    std::int64_t lo[3];
  };
  std::vector<Cand> cands;
  std::mutex cands_mutex;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, T.size(), 4096), [&](const auto& r) {
    std::vector<Cand> local;
    for (std::size_t t = r.begin(); t < r.end(); ++t)
      for (int k = 0; k < 3; ++k) {
        const index_t a = T[t][k], b = T[t][(k + 1) % 3];
        if (a > b || flags[a] || flags[b]) continue;
        if (!(glm::dot(N[a], N[b]) < f.cos_angle)) continue;
        const KeyEdge da = decode_key(keys[a]), db = decode_key(keys[b]);
        if (da.axis == kCenterAxis || db.axis == kCenterAxis) continue;
        Cand c{a, b, 0, {0, 0, 0}};
        if (!common_face(da, db, c.axis, c.lo)) continue;
        if (f.disabled && std::binary_search(f.disabled->begin(), f.disabled->end(), gap_vertex_key(keys[a], keys[b])))
          continue;
        local.push_back(c);
      }
    if (local.empty()) return;
    const std::lock_guard<std::mutex> lock(cands_mutex);
    cands.insert(cands.end(), local.begin(), local.end());
  });
  if (cands.empty()) return 0;
  std::sort(cands.begin(), cands.end(), [](const Cand& x, const Cand& y) { return x.a != y.a ? x.a < y.a : x.b < y.b; });
  cands.erase(std::unique(cands.begin(), cands.end(), [](const Cand& x, const Cand& y) { return x.a == y.a && x.b == y.b; }),
              cands.end());

  // 2. The crossing points (in parallel; a few field evaluations each).
  std::vector<vec3> X(cands.size());
  std::vector<char> found(cands.size(), 0);
  // (The field near the face first: the same values there, a shorter tape.)
  tbb::parallel_for(std::size_t(0), cands.size(), [&](std::size_t i) {
    const Cand& c = cands[i];
    vec3 lo = lat.point(c.lo[0], c.lo[1], c.lo[2]), hi = lo;
    for (int d = 0; d < 3; ++d)
      if (d != c.axis) hi[d] = lat.coord(d, c.lo[d] + 1);
    const auto cross = [&](const Tape& tape, bool* strayed) {
      return face_crossing(P[c.a], N[c.a], P[c.b], N[c.b], c.axis, lo[c.axis], lo, hi, h, f.cos_angle,
                           thread_gradient_evaluator(tape), X[i], strayed);
    };
    bool strayed = false;
    const bool ok = f.tape_near ? cross((*f.tape_near)({c.lo[0], c.lo[1], c.lo[2]}), &strayed) : cross(*f.tape, nullptr);
    found[i] = (ok || (strayed && cross(*f.tape, nullptr))) ? 1 : 0;
  });

  // 3. The triangles on both sides of each edge, and the plain patches: the
  // triangles of a cell without a feature vertex, connected to the edge.
  std::unordered_map<std::uint64_t, std::uint32_t, PairHash> cand_of;  // edge -> candidate
  for (std::uint32_t i = 0; i < cands.size(); ++i)
    if (found[i]) cand_of.emplace(pair_key(cands[i].a, cands[i].b), i);
  if (cand_of.empty()) return 0;
  // Triangles around the vertices near the edges (two rings: a patch is a
  // fan or a quad of one cell), for the triangles across an edge.
  std::vector<char> ring(nv, 0);
  for (std::uint32_t i = 0; i < cands.size(); ++i)
    if (found[i]) ring[cands[i].a] = ring[cands[i].b] = 1;
  std::vector<std::uint32_t> near;
  for (int level = 1; level <= 2; ++level) {
    near = parallel_filter(T.size(), [&](std::size_t t) {
      return (ring[T[t][0]] && ring[T[t][0]] <= level) || (ring[T[t][1]] && ring[T[t][1]] <= level) ||
             (ring[T[t][2]] && ring[T[t][2]] <= level);
    });
    if (level == 1)
      for (std::uint32_t t : near)
        for (index_t v : T[t])
          if (!ring[v]) ring[v] = 2;
  }
  std::unordered_map<index_t, std::vector<std::uint32_t>> around;
  for (std::uint32_t t : near)
    for (index_t v : T[t]) around[v].push_back(t);
  constexpr std::uint32_t kNone = 0xffffffffu;
  // The triangle holding the directed edge a -> b.
  const auto tri_with = [&](index_t a, index_t b) -> std::uint32_t {
    const auto it = around.find(a);
    if (it == around.end()) return kNone;
    for (std::uint32_t t : it->second) {
      const auto& tr = T[t];
      for (int k = 0; k < 3; ++k)
        if (tr[k] == a && tr[(k + 1) % 3] == b) return t;
    }
    return kNone;
  };
  const auto cell_of = [&](std::uint32_t t) {
    const vec3 c = (P[T[t][0]] + P[T[t][1]] + P[T[t][2]]) / 3.0;
    std::uint64_t key = 0;
    for (int d = 0; d < 3; ++d)
      key = (key << 21) | (static_cast<std::uint64_t>(std::floor((c[d] - lat.origin[d]) / lat.h[d]) + 1) & 0x1FFFFF);
    return key;
  };
  const auto dkey = [](index_t a, index_t b) { return (std::uint64_t(a) << 32) | b; };

  // A patch: triangles of one cell without feature vertices, connected by
  // edges, starting at t0; false if it has an interior vertex (a centre
  // vertex: it would be left unused), more than 16 triangles, or a boundary
  // that is not one loop.
  struct Patch {
    std::vector<std::uint32_t> tris;
    std::vector<index_t> loop;  // boundary, in the triangles' orientation
  };
  const auto has_feature = [&](std::uint32_t t) { return flags[T[t][0]] || flags[T[t][1]] || flags[T[t][2]]; };
  const auto make_patch = [&](std::uint32_t t0, Patch& p) {
    p.tris.clear();
    p.loop.clear();
    const std::uint64_t c = cell_of(t0);
    std::vector<std::uint32_t> stack{t0};
    const auto in = [&](std::uint32_t t) { return std::find(p.tris.begin(), p.tris.end(), t) != p.tris.end(); };
    while (!stack.empty()) {
      const std::uint32_t t = stack.back();
      stack.pop_back();
      if (in(t)) continue;
      if (has_feature(t) || cell_of(t) != c) continue;
      p.tris.push_back(t);
      if (p.tris.size() > 16) return false;
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t across = tri_with(T[t][(k + 1) % 3], T[t][k]);
        if (across != kNone) stack.push_back(across);
      }
    }
    // Boundary: directed edges whose reverse is not in the patch.
    std::vector<std::pair<index_t, index_t>> bd;
    for (std::uint32_t t : p.tris)
      for (int k = 0; k < 3; ++k) {
        const index_t a = T[t][k], b = T[t][(k + 1) % 3];
        const std::uint32_t across = tri_with(b, a);
        if (across == kNone || !in(across)) bd.emplace_back(a, b);
      }
    const std::size_t V = [&] {
      std::vector<index_t> vs;
      for (std::uint32_t t : p.tris) vs.insert(vs.end(), T[t].begin(), T[t].end());
      std::sort(vs.begin(), vs.end());
      return static_cast<std::size_t>(std::unique(vs.begin(), vs.end()) - vs.begin());
    }();
    if (bd.size() < 3 || V != bd.size()) return false;  // an interior vertex
    std::sort(bd.begin(), bd.end());
    for (std::size_t i = 1; i < bd.size(); ++i)
      if (bd[i].first == bd[i - 1].first) return false;
    index_t v = bd.front().first;
    do {
      p.loop.push_back(v);
      auto it = std::lower_bound(bd.begin(), bd.end(), std::make_pair(v, index_t(0)));
      if (it == bd.end() || it->first != v || p.loop.size() > bd.size()) return false;
      v = it->second;
    } while (v != p.loop.front());
    return p.loop.size() == bd.size();
  };

  // Positions and normals of the new vertices (index nv + candidate).
  const auto pos = [&](index_t v) -> vec3 { return v < nv ? P[v] : X[v - nv]; };
  const auto nrm = [&](index_t v) -> vec3 {
    if (v < nv) return N[v];
    const Cand& c = cands[v - nv];
    const vec3 s = N[c.a] + N[c.b];
    const double l = glm::length(s);
    return l > 0.0 ? s / l : N[c.a];
  };
  // A triangle that neither folds nor degenerates: it faces the way the
  // normals of `ref_a` and `ref_b` do.
  const auto good = [&](index_t a, index_t b, index_t c, index_t ref_a, index_t ref_b) {
    const vec3 tn = glm::cross(pos(b) - pos(a), pos(c) - pos(a));
    const double l = glm::length(tn);
    return l > 1e-12 * h * h && glm::dot(tn, nrm(ref_a) + nrm(ref_b)) > 0.0;
  };

  // 4. Accept crossings until stable: each side of an accepted edge must be
  // re-triangulable with every accepted crossing on its boundary.
  std::vector<char> accepted(cands.size(), 0);
  for (const auto& [k, i] : cand_of) {
    (void)k;
    accepted[i] = 1;
  }
  const auto crossing_on = [&](index_t a, index_t b) -> index_t {
    auto it = cand_of.find(pair_key(a, b));
    return it != cand_of.end() && accepted[it->second] ? static_cast<index_t>(nv + it->second) : index_t(-1);
  };
  struct Plan {
    std::vector<std::uint32_t> remove;
    std::vector<Mesh::Triangle> add;
  };
  // The new triangles for the side of edge (a -> b) held by triangle t.
  const auto plan_side = [&](std::uint32_t t, Plan& plan, std::vector<char>& reject) -> bool {
    if (has_feature(t)) {
      // A fan triangle (F, A, B), F first: only A -> B can hold a crossing.
      const index_t F = T[t][0], A = T[t][1], B = T[t][2];
      const index_t x = crossing_on(A, B);
      if (x == index_t(-1)) return true;
      if (!flags[F] || !good(F, A, x, A, A) || !good(F, x, B, B, B)) {
        reject[x - nv] = 1;
        return false;
      }
      plan.remove.push_back(t);
      plan.add.push_back({F, A, x});
      plan.add.push_back({F, x, B});
      return true;
    }
    Patch p;
    const auto reject_all = [&] {
      for (std::uint32_t q : p.tris.empty() ? std::vector<std::uint32_t>{t} : p.tris)
        for (int k = 0; k < 3; ++k) {
          const index_t x = crossing_on(T[q][k], T[q][(k + 1) % 3]);
          if (x != index_t(-1)) reject[x - nv] = 1;
        }
      return false;
    };
    if (!make_patch(t, p)) return reject_all();
    std::vector<index_t> poly;
    std::vector<index_t> xs;
    for (std::size_t i = 0; i < p.loop.size(); ++i) {
      const index_t a = p.loop[i], b = p.loop[(i + 1) % p.loop.size()];
      poly.push_back(a);
      const index_t x = crossing_on(a, b);
      if (x != index_t(-1)) {
        poly.push_back(x);
        xs.push_back(x);
      }
    }
    if (xs.empty()) return true;
    // Fan from one of the crossings (the first that does not fold).
    const std::size_t m = poly.size();
    for (index_t apex : xs) {
      const std::size_t at = static_cast<std::size_t>(std::find(poly.begin(), poly.end(), apex) - poly.begin());
      bool ok = true;
      std::vector<Mesh::Triangle> fan;
      for (std::size_t i = 1; i + 1 < m && ok; ++i) {
        const index_t a = poly[(at + i) % m], b = poly[(at + i + 1) % m];
        ok = good(apex, a, b, a, b);
        fan.push_back({apex, a, b});
      }
      if (!ok) continue;
      plan.remove.insert(plan.remove.end(), p.tris.begin(), p.tris.end());
      plan.add.insert(plan.add.end(), fan.begin(), fan.end());
      return true;
    }
    return reject_all();
  };
  Plan plan;
  for (int round = 0; round < 8; ++round) {
    plan = {};
    std::vector<char> reject(cands.size(), 0);
    std::vector<char> planned(T.size(), 0);
    bool any_reject = false;
    for (std::uint32_t i = 0; i < cands.size(); ++i) {
      if (!accepted[i]) continue;
      for (const std::uint64_t dk : {dkey(cands[i].a, cands[i].b), dkey(cands[i].b, cands[i].a)}) {
        const std::uint32_t t = tri_with(static_cast<index_t>(dk >> 32), static_cast<index_t>(dk & 0xffffffffu));
        if (t == kNone) {
          reject[i] = 1;
          continue;
        }
        if (planned[t]) continue;
        const std::size_t before = plan.remove.size();
        if (!plan_side(t, plan, reject)) any_reject = true;
        for (std::size_t q = before; q < plan.remove.size(); ++q) planned[plan.remove[q]] = 1;
        planned[t] = 1;
      }
    }
    for (std::uint32_t i = 0; i < cands.size(); ++i)
      if (reject[i] && accepted[i]) {
        accepted[i] = 0;
        any_reject = true;
      }
    if (!any_reject) break;
    if (round == 7) return 0;
  }
  if (plan.add.empty()) return 0;

  // 5. Apply: new vertices in candidate order, triangles replaced in place.
  std::vector<index_t> new_index(cands.size(), index_t(-1));
  std::size_t added = 0;
  for (std::uint32_t i = 0; i < cands.size(); ++i)
    if (accepted[i]) new_index[i] = static_cast<index_t>(nv + added++);
  const auto resolve = [&](index_t v) { return v < nv ? v : new_index[v - nv]; };
  {
    std::vector<std::uint32_t> r(plan.remove);
    std::sort(r.begin(), r.end());
    if (std::adjacent_find(r.begin(), r.end()) != r.end()) return 0;
  }
  // The change keeps the mesh closed and manifold: the removed and the added
  // triangles have the same boundary (directed edges without their reverse
  // in the same set; split edges are inside both), and no directed edge is
  // added twice (the new inner edges all end at a new vertex).
  const auto boundary = [&](const std::vector<Mesh::Triangle>& tris, bool map) {
    std::unordered_map<std::uint64_t, int, PairHash> count;
    for (const auto& tr : tris)
      for (int k = 0; k < 3; ++k) {
        const index_t a = map ? resolve(tr[k]) : tr[k], b = map ? resolve(tr[(k + 1) % 3]) : tr[(k + 1) % 3];
        if (a == index_t(-1) || b == index_t(-1) || a == b || ++count[dkey(a, b)] > 1) return std::vector<std::uint64_t>{0};
      }
    std::vector<std::uint64_t> out;
    for (const auto& [e, n] : count) {
      (void)n;
      if (!count.count(dkey(static_cast<index_t>(e & 0xffffffffu), static_cast<index_t>(e >> 32)))) out.push_back(e);
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  std::vector<Mesh::Triangle> old_tris;
  for (std::uint32_t t : plan.remove) old_tris.push_back(T[t]);
  const auto b_old = boundary(old_tris, false), b_new = boundary(plan.add, true);
  if (b_old != b_new || (b_new.size() == 1 && b_new[0] == 0)) return 0;
  // In place: the new triangles take the removed ones' slots (in order),
  // the rest are appended (a re-fanned patch never has fewer triangles).
  std::vector<std::uint32_t> slots(plan.remove);
  std::sort(slots.begin(), slots.end());
  if (plan.add.size() < slots.size()) return 0;
  for (std::size_t i = 0; i < plan.add.size(); ++i) {
    const auto& tr = plan.add[i];
    const Mesh::Triangle nt{resolve(tr[0]), resolve(tr[1]), resolve(tr[2])};
    if (i < slots.size()) T[slots[i]] = nt;
    else T.push_back(nt);
  }
  for (std::uint32_t i = 0; i < cands.size(); ++i) {
    if (!accepted[i]) continue;
    P.push_back(X[i]);
    N.push_back(nrm(static_cast<index_t>(nv + i)));
    flags.push_back(1);
    keys.push_back(gap_vertex_key(keys[cands[i].a], keys[cands[i].b]));
  }
  return added;
}

}  // namespace geom::detail
