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
//
// Plane blocks (planar_field, plane_block): when the block's simplified tape
// provably has the sign of an affine L on the block, the same polygon is
// built from L without meshing the block. Why the neighbours still agree:
// they evaluate the shared corners with their own tapes, which agree with
// the full field there, hence in sign with L wherever |L| exceeds the margin
// (a corner inside it sends the block down the normal path); so both see the
// same crossed lattice edges on the shared face, and the block keeps a
// vertex on each, keyed by its edge, as the marching-cubes path would. The
// positions (L's roots against the neighbour's polished roots of the same
// field) differ by rounding only, and the merge keeps one of them.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include <geom/implicit/tape.hpp>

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
// dozen allocations). (Reached through a call the compiler cannot see into:
// in a shared library each access to a thread_local is a call, which GCC
// would repeat at every use rather than keep the address.)
struct PlanarScratch {
  std::vector<vec3> cross;                      // per triangle: twice its area along its normal
  std::vector<unsigned char> faces;             // per vertex: the block face planes through its lattice edge
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  std::vector<std::vector<std::size_t>> loops;
  std::vector<std::uint32_t> loop, prev, next, corners, index;
  std::vector<double> values, angle;  // plane_block: corner values, loop vertices' angles
  std::vector<std::uint64_t> keys;
  std::vector<vec3> points;
  std::vector<unsigned char> faces_found;
  std::vector<vec2> q;
  std::vector<double> qual;
};

[[gnu::noinline]] PlanarScratch& scratch() {
  thread_local PlanarScratch s;
  return s;
}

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

// Twice the signed area of the polygon q.
double area2_of(const std::vector<vec2>& q) {
  double a = 0.0;
  for (std::size_t i = 0; i < q.size(); ++i) a += cross2(q[i], q[(i + 1) % q.size()]);
  return a;
}


// Ears at strictly convex corners of the convex loop s.loop (plane
// coordinates s.q, counter-clockwise; face planes s.faces), the best-shaped
// first (twice the area over the longest edge squared), until three are
// left; the corners are kept in a short list (a convex polygon has at most
// six, and an ear changes only its two neighbours). False when no ear can be
// cut (a diagonal longer than `max_edge` (> 0) or in a face plane).
bool cut_ears(PlanarScratch& s, double max_edge, std::vector<Mesh::Triangle>& tris) {
  const auto& loop = s.loop;
  const auto& q = s.q;
  const std::size_t n = loop.size();
  const auto share_face = [&](std::uint32_t a, std::uint32_t b) { return (s.faces[a] & s.faces[b]) != 0; };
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
  tris.clear();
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
  return true;
}

// The block reduced to the triangles `tris` over the vertices `loop` (block
// vertex indices, sorted here), which stay in their order.
void finish_planar(BlockMesh& m, PlanarScratch& s, std::vector<Mesh::Triangle>&& tris, std::size_t fine_tris) {
  auto& loop = s.loop;
  auto& index = s.index;
  const std::size_t nv = m.keys.size(), n = loop.size();
  // Only the loop's vertices stay, in their order.
  std::sort(loop.begin(), loop.end());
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
}

}  // namespace


bool planar_field(const Tape& tape, const Box3& box, vec3& g, double& c) {
  if (!tape.valid() || tape.data().result >= 3 + tape.size()) return false;
  // Each SSA value as an affine function L = g . p + c of the position, as
  // the largest of a few affine values (Convex: the members' ids), or as a
  // function of known sign on the box: Sign (the sign of L: positive, zero
  // and negative where L is), Pos (positive where L is, zero elsewhere:
  // max(L, 0), its square, its square root) or Neg (negative where L is,
  // zero elsewhere: min(L, 0)); `arg` names the affine value L. max(X, B)
  // has X's sign (that of L) when L > 0 wherever B >= 0 on the box (L then
  // dominates B). That covers the exact distance of a box near one face,
  // sqrt(max(q, 0)^2 + 0 + 0) + min(max(q, q', ...), 0) with q dominating
  // the other faces' q', and the meshed region's bounds joined by a max.
  enum Form : unsigned char { Bad, Affine, Convex, Sign, Pos, Neg };
  constexpr std::size_t kMaxMembers = 8;
  struct Value {
    Form form = Bad;
    bool constant = false;  // an affine constant
    vec3 g{0.0};
    double c = 0.0;
    std::uint32_t arg = 0;  // Sign, Pos, Neg: the affine value L
    std::uint32_t n = 0, members[kMaxMembers] = {};  // Convex
  };
  thread_local std::vector<Value> v;
  const auto code = tape.code();
  v.resize(3 + code.size());
  for (std::uint32_t k = 0; k < 3; ++k) {
    v[k] = Value{};
    v[k].form = Affine;
    v[k].g[static_cast<glm::length_t>(k)] = 1.0;
  }
  // (Not finite, e.g. a division by 0: no form, so no test passes vacuously.)
  const auto affine = [](const vec3& gg, double cc, bool constant) {
    Value r;
    if (!std::isfinite(cc) || !std::isfinite(gg.x) || !std::isfinite(gg.y) || !std::isfinite(gg.z)) return r;
    r.form = Affine;
    r.g = gg;
    r.c = cc;
    r.constant = constant;
    return r;
  };
  const auto signed_form = [](Form f, std::uint32_t arg) {
    Value r;
    r.form = f;
    r.arg = arg;
    return r;
  };
  // The size of an affine value's terms over the box, and a margin far
  // above the rounding of its evaluation.
  const auto margin_of = [&](const Value& a) {
    double scale = std::fabs(a.c);
    for (int k = 0; k < 3; ++k) scale += std::fabs(a.g[k]) * std::max(std::fabs(box.min[k]), std::fabs(box.max[k]));
    return 1e-9 * scale;
  };
  const auto eval = [](const Value& a, const vec3& p) { return glm::dot(a.g, p) + a.c; };
  // L dominates B: L > its margin wherever B >= -(B's margin) on the box
  // (the smallest L over that polytope, at one of its vertices: a box corner
  // or where a box edge crosses B's plane); true when B < 0 on all of it.
  const auto dominates = [&](const Value& L, const Value& B) {
    const double mb = margin_of(B);
    double lowest = std::numeric_limits<double>::infinity();
    vec3 corner[8];
    double b[8];
    for (int q = 0; q < 8; ++q) {
      corner[q] = vec3((q & 1) ? box.max.x : box.min.x, (q & 2) ? box.max.y : box.min.y, (q & 4) ? box.max.z : box.min.z);
      b[q] = eval(B, corner[q]) + mb;
      if (b[q] >= 0.0) lowest = std::min(lowest, eval(L, corner[q]));
    }
    for (int q = 0; q < 8; ++q)
      for (int d = 0; d < 3; ++d) {
        const int r = q | (1 << d);
        if (r == q || (b[q] >= 0.0) == (b[r] >= 0.0)) continue;
        const double t = b[q] / (b[q] - b[r]);
        lowest = std::min(lowest, eval(L, corner[q] + t * (corner[r] - corner[q])));
      }
    return lowest > margin_of(L);
  };
  // The affine members of an Affine or Convex value (false otherwise).
  const auto members = [&](std::uint32_t id, std::uint32_t* out, std::uint32_t& n) {
    const Value& a = v[id];
    if (a.form == Affine) {
      out[0] = id;
      n = 1;
      return true;
    }
    if (a.form != Convex) return false;
    n = a.n;
    std::copy(a.members, a.members + a.n, out);
    return true;
  };
  // Sign-like operand: an affine non-constant value (its own L), a Sign, or
  // a Convex with a member that dominates all the others.
  const auto sign_arg = [&](std::uint32_t id, std::uint32_t& arg) {
    const Value& a = v[id];
    if (a.form == Affine && !a.constant) {
      arg = id;
      return true;
    }
    if (a.form == Sign) {
      arg = a.arg;
      return true;
    }
    if (a.form == Convex) {
      for (std::uint32_t i = 0; i < a.n; ++i) {
        const Value& L = v[a.members[i]];
        if (L.constant) continue;
        bool all = true;
        for (std::uint32_t j = 0; j < a.n && all; ++j) all = j == i || dominates(L, v[a.members[j]]);
        if (all) {
          arg = a.members[i];
          return true;
        }
      }
    }
    return false;
  };
  // An affine value whose range over the box lies beyond `sign` * margin
  // (sign -1: below -margin, +1: above margin), the margin far above the
  // rounding of its evaluation.
  const auto strictly = [&](const Value& a, double sign) {
    if (a.form != Affine) return false;
    double lo = a.c, hi = a.c, scale = std::fabs(a.c);
    for (int k = 0; k < 3; ++k) {
      const double p = a.g[k] * box.min[k], q = a.g[k] * box.max[k];
      lo += std::min(p, q);
      hi += std::max(p, q);
      scale += std::max(std::fabs(p), std::fabs(q));
    }
    const double margin = 1e-9 * scale;
    return sign < 0.0 ? hi < -margin : lo > margin;
  };
  const auto is_zero = [](const Value& a) { return a.form == Affine && a.constant && a.c == 0.0; };
  for (std::size_t k = 0; k < code.size(); ++k) {
    const TapeInstruction& ins = code[k];
    const Value &a = v[ins.a], &b = v[ins.b];
    Value& o = v[3 + k];
    o = Value{};
    const double imm = ins.imm;
    const bool aa = a.form == Affine, ab = b.form == Affine;
    std::uint32_t arg = 0;
    switch (ins.op) {
      case TapeOp::Const: o = affine(vec3(0.0), imm, true); break;
      case TapeOp::Neg:
        if (aa) o = affine(-a.g, -a.c, a.constant);
        break;
      case TapeOp::Abs:
        if (aa && a.constant) o = affine(vec3(0.0), std::fabs(a.c), true);
        else if (aa && strictly(a, 1.0)) o = a;
        else if (aa && strictly(a, -1.0)) o = affine(-a.g, -a.c, false);
        break;
      case TapeOp::Add:
      case TapeOp::Sub: {
        const double sb = ins.op == TapeOp::Add ? 1.0 : -1.0;
        if (aa && ab) {
          o = affine(a.g + sb * b.g, a.c + sb * b.c, a.constant && b.constant);
        } else if (ins.op == TapeOp::Add && ((a.form == Pos && b.form == Neg) || (a.form == Neg && b.form == Pos)) &&
                   a.arg == b.arg) {
          o = signed_form(Sign, a.arg);  // positive where L is, negative where L is
        } else if (is_zero(b) && (a.form == Pos || a.form == Neg || a.form == Sign)) {
          o = a;
        } else if (ins.op == TapeOp::Add && is_zero(a) && (b.form == Pos || b.form == Neg || b.form == Sign)) {
          o = b;
        }
        break;
      }
      case TapeOp::Mul:
        if (aa && ab && a.constant) o = affine(b.g * a.c, b.c * a.c, b.constant);
        else if (aa && ab && b.constant) o = affine(a.g * b.c, a.c * b.c, a.constant);
        break;
      case TapeOp::Div:
        if (aa && ab && b.constant && b.c != 0.0) o = affine(a.g / b.c, a.c / b.c, a.constant);
        break;
      case TapeOp::Square:
        if (aa && a.constant) o = affine(vec3(0.0), a.c * a.c, true);
        else if (a.form == Pos) o = a;
        break;
      case TapeOp::Sqrt:
        if (aa && a.constant && a.c >= 0.0) o = affine(vec3(0.0), std::sqrt(a.c), true);
        else if (a.form == Pos) o = a;
        break;
      case TapeOp::Max: {
        // Two affine or Convex operands: their members together. Otherwise
        // max(X, B) has X's sign when X's L dominates every member of B.
        std::uint32_t ma[kMaxMembers], mb[kMaxMembers], na = 0, nb = 0;
        const bool ca = members(ins.a, ma, na), cb = members(ins.b, mb, nb);
        if (ca && cb && na + nb <= kMaxMembers) {
          o.form = Convex;
          o.n = na + nb;
          std::copy(ma, ma + na, o.members);
          std::copy(mb, mb + nb, o.members + na);
          break;
        }
        const auto signed_max = [&](std::uint32_t x, const std::uint32_t* m, std::uint32_t nm) {
          if (!sign_arg(x, arg)) return false;
          for (std::uint32_t i = 0; i < nm; ++i)
            if (!dominates(v[arg], v[m[i]])) return false;
          o = signed_form(Sign, arg);
          return true;
        };
        if (cb && v[ins.a].form == Sign && signed_max(ins.a, mb, nb)) break;
        if (ca && v[ins.b].form == Sign) signed_max(ins.b, ma, na);
        break;
      }
      case TapeOp::Min:
        if (sign_arg(ins.a, arg) && strictly(b, 1.0)) o = signed_form(Sign, arg);
        else if (sign_arg(ins.b, arg) && strictly(a, 1.0)) o = signed_form(Sign, arg);
        break;
      case TapeOp::AddImm:
        if (aa) o = affine(a.g, a.c + imm, a.constant);
        break;
      case TapeOp::MulImm:
        if (aa) o = affine(a.g * imm, a.c * imm, a.constant);
        else if (imm > 0.0 && (a.form == Pos || a.form == Neg || a.form == Sign)) o = a;
        break;
      case TapeOp::ImmSub:
        if (aa) o = affine(-a.g, imm - a.c, a.constant);
        break;
      case TapeOp::DivImm:
        if (aa) o = affine(a.g / imm, a.c / imm, a.constant);
        else if (imm > 0.0 && (a.form == Pos || a.form == Neg || a.form == Sign)) o = a;
        break;
      case TapeOp::MaxImm:
        if (imm == 0.0 && sign_arg(ins.a, arg)) o = signed_form(Pos, arg);
        break;
      case TapeOp::MinImm:
        if (imm == 0.0 && sign_arg(ins.a, arg)) o = signed_form(Neg, arg);
        break;
      default: break;
    }
    // No form takes a value without one, and a simplified tape has no dead
    // instructions: the result would have none either.
    if (o.form == Bad) return false;
  }
  std::uint32_t arg = 0;
  if (!sign_arg(tape.data().result, arg)) return false;
  const Value& r = v[arg];
  g = r.g;
  c = r.c;
  return glm::length(g) > 0.0 && std::isfinite(c) && std::isfinite(g.x) && std::isfinite(g.y) && std::isfinite(g.z);
}

bool plane_block(const Lattice& lat, const std::array<std::int64_t, 3>& base, const std::array<int, 3>& dims,
                 const vec3& g, double c, double max_edge, BlockMesh& m) {
  PlanarScratch& s = scratch();
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  if (nx < 2 || ny < 2 || nz < 2) return false;
  const std::array<std::int64_t, 3> hi{base[0] + nx - 1, base[1] + ny - 1, base[2] + nz - 1};
  // The corner values, with a margin far above their rounding (both here and
  // in the tape's own evaluation, whose signs the neighbouring blocks see):
  // a corner within it of the plane takes the normal path.
  double scale = std::fabs(c);
  for (int k = 0; k < 3; ++k)
    scale += std::fabs(g[k]) * std::max(std::fabs(lat.coord(k, base[static_cast<std::size_t>(k)])),
                                        std::fabs(lat.coord(k, hi[static_cast<std::size_t>(k)])));
  const double margin = 1e-9 * scale;
  const auto at = [&](int i, int j, int k) { return (static_cast<std::size_t>(k) * ny + j) * nx + i; };
  s.values.resize(static_cast<std::size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const vec3 p = lat.point(base[0] + i, base[1] + j, base[2] + k);
        const double v = g.x * p.x + g.y * p.y + g.z * p.z + c;
        if (!(std::fabs(v) > margin)) return false;
        s.values[at(i, j, k)] = v;
      }
  const auto neg = [&](int i, int j, int k) { return s.values[at(i, j, k)] < 0.0; };
  // Crossed lattice edges: along a lattice line the value is monotonic, so a
  // line is crossed once when its ends differ in sign. The fine marching-
  // cubes mesh of the plane is a disc over these vertices with one boundary
  // edge per crossed face cell (the loop below): F = 2 V - B - 2.
  std::size_t crossed = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j) crossed += neg(0, j, k) != neg(nx - 1, j, k);
  for (int k = 0; k < nz; ++k)
    for (int i = 0; i < nx; ++i) crossed += neg(i, 0, k) != neg(i, ny - 1, k);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) crossed += neg(i, j, 0) != neg(i, j, nz - 1);
  // Cells crossed: their lowest and highest corners (along g) differ.
  const int lx = g.x > 0.0 ? 0 : 1, ly = g.y > 0.0 ? 0 : 1, lz = g.z > 0.0 ? 0 : 1;
  std::size_t cells = 0;
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) cells += neg(i + lx, j + ly, k + lz) && !neg(i + 1 - lx, j + 1 - ly, k + 1 - lz);
  // The loop: the crossings of the lattice edges in the block's faces.
  s.keys.clear();
  s.points.clear();
  s.faces_found.clear();
  const int n_of[3] = {nx, ny, nz};
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    for (int u = 0; u < n_of[a1]; ++u)
      for (int w = 0; w < n_of[a2]; ++w) {
        if (u != 0 && u != n_of[a1] - 1 && w != 0 && w != n_of[a2] - 1) continue;  // not in a face
        int idx[3];
        idx[a1] = u;
        idx[a2] = w;
        const auto value = [&](int t) {
          idx[axis] = t;
          return s.values[at(idx[0], idx[1], idx[2])];
        };
        int t = 0;
        while (t + 1 < n_of[axis] && (value(t) < 0.0) == (value(t + 1) < 0.0)) ++t;
        if (t + 1 >= n_of[axis]) continue;
        const double va = value(t), vb = value(t + 1);
        idx[axis] = t;
        const std::int64_t gi = base[0] + idx[0], gj = base[1] + idx[1], gk = base[2] + idx[2];
        const vec3 pa = lat.point(gi, gj, gk);
        vec3 pb = pa;
        pb[axis] = lat.coord(axis, base[static_cast<std::size_t>(axis)] + t + 1);
        const double tc = crossing_parameter(va, vb);
        s.keys.push_back(edge_key(static_cast<std::uint64_t>(gi), static_cast<std::uint64_t>(gj),
                                  static_cast<std::uint64_t>(gk), static_cast<unsigned>(axis)));
        s.points.push_back(pa + tc * (pb - pa));
        s.faces_found.push_back(face_bits(KeyEdge{{static_cast<std::int32_t>(gi), static_cast<std::int32_t>(gj),
                                             static_cast<std::int32_t>(gk)},
                                            static_cast<unsigned>(axis)},
                                    base, hi));
      }
  }
  const std::size_t n = s.keys.size();
  if (n < 3 || 2 * crossed < n + 4) return false;  // fewer than two fine triangles: the normal path
  // Counter-clockwise about the normal (g points out of the solid): by angle
  // about the centroid, the polygon being convex.
  const auto [u, w] = plane_axes(glm::normalize(g));
  vec2 mid(0.0);
  s.q.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.q[i] = {glm::dot(s.points[i], u), glm::dot(s.points[i], w)};
    mid += s.q[i];
  }
  mid /= static_cast<double>(n);
  s.angle.resize(n);
  s.index.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.angle[i] = std::atan2(s.q[i].y - mid.y, s.q[i].x - mid.x);
    s.index[i] = static_cast<std::uint32_t>(i);
  }
  std::sort(s.index.begin(), s.index.end(), [&](std::uint32_t a, std::uint32_t b) { return s.angle[a] < s.angle[b]; });
  // The block's vertices in that order.
  std::vector<std::uint64_t> keys(n);
  std::vector<vec3> positions(n);
  s.faces.resize(n);
  s.loop.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    keys[k] = s.keys[s.index[k]];
    positions[k] = s.points[s.index[k]];
    s.faces[k] = s.faces_found[s.index[k]];
    s.loop[k] = static_cast<std::uint32_t>(k);
  }
  for (std::size_t k = 0; k < n; ++k) s.q[k] = {glm::dot(positions[k], u), glm::dot(positions[k], w)};
  if (!(area2_of(s.q) > 0.0)) return false;
  std::vector<Mesh::Triangle> tris;
  if (!cut_ears(s, max_edge, tris)) return false;
  m = BlockMesh();
  m.keys = std::move(keys);
  m.positions = std::move(positions);
  m.tris = std::move(tris);
  m.comp.assign(n, 0);
  m.feature.assign(n, 0);
  m.num_comps = 1;
  m.base_vertices = n;
  m.surface_cells = cells;
  m.planar = true;
  m.fine_triangles = 2 * crossed - n - 2;
  return true;
}

bool reduce_planar_block(BlockMesh& m, const std::array<std::int64_t, 3>& lo, const std::array<std::int64_t, 3>& hi,
                         double max_edge) {
  const std::size_t nv = m.keys.size(), nt = m.tris.size();
  if (nt < 2 || m.num_comps != 1 || m.positions.size() != nv) return false;
  PlanarScratch& s = scratch();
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
  // In the plane: the loop counter-clockwise.
  const auto [u, w] = plane_axes(nrm);
  const std::size_t n = loop.size();
  auto& q = s.q;
  q.resize(n);
  for (std::size_t i = 0; i < n; ++i) q[i] = {glm::dot(m.positions[loop[i]], u), glm::dot(m.positions[loop[i]], w)};
  if (!(area2_of(q) > 0.0)) return false;
  // Convex, up to rounding along its sides (a crossing kept 2^-32 cells off a
  // lattice corner that lies on the plane can make a vertex reflex by far
  // more: such a brick takes the normal path). The tolerances below are on
  // |e0 x e1| / (|e0| |e1|), compared squared.
  for (std::size_t i = 0; i < n; ++i) {
    const vec2 e0 = q[i] - q[(i + n - 1) % n], e1 = q[(i + 1) % n] - q[i];
    const double cr = cross2(e0, e1);
    if (!(cr >= 0.0) && !(cr * cr <= 1e-24 * len2(e0) * len2(e1))) return false;
  }
  std::vector<Mesh::Triangle> tris;
  if (!cut_ears(s, max_edge, tris)) return false;
  finish_planar(m, s, std::move(tris), fine_tris);
  return true;
}

}  // namespace geom::detail
