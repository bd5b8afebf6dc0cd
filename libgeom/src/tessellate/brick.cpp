#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <unordered_map>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <geom/core/error.hpp>
#include <geom/mesh/check.hpp>

#include "brick_impl.hpp"

namespace geom::detail {

namespace {
// Corner offsets (i & 1, (i >> 1) & 1, (i >> 2) & 1).
constexpr int kCornerOffset[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                     {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};

// Is the true field inside (< 0) at the saddle point of the bilinear
// interpolant of face f of the cell with lowest corner `cell` (corner values
// v)? The face is read in its own axes (the two lattice axes other than its
// normal, ascending), so the cell on either side computes the same point.
bool face_saddle_inside(const Lattice& lat, const std::array<std::int64_t, 3>& cell, int f,
                        const double v[8], PointEvaluator& field) {
  const int n = f / 2, side = f & 1;
  const int u = n == 0 ? 1 : 0, w = n == 2 ? 1 : 2;
  double fv[2][2];
  for (int c = 0; c < 8; ++c)
    if (kCornerOffset[c][n] == side) fv[kCornerOffset[c][u]][kCornerOffset[c][w]] = v[c];
  // Alternating signs: |d| is the sum of the four magnitudes, so the saddle
  // is inside the face (strictly, up to rounding).
  const double d = fv[0][0] - fv[1][0] - fv[0][1] + fv[1][1];
  const double su = (fv[0][0] - fv[0][1]) / d, sw = (fv[0][0] - fv[1][0]) / d;
  const auto at = [&](int axis, double s) {
    // From the nearer end, so that the point stays on the face (in both
    // bricks' closed boxes) when s rounds to 0 or 1.
    const std::int64_t g = cell[static_cast<std::size_t>(axis)];
    const double a = lat.coord(axis, g), b = lat.coord(axis, g + 1);
    s = std::clamp(s, 0.0, 1.0);
    return s <= 0.5 ? a + s * (b - a) : b - (1.0 - s) * (b - a);
  };
  vec3 p;
  p[n] = lat.coord(n, cell[static_cast<std::size_t>(n)] + side);
  p[u] = at(u, su);
  p[w] = at(w, sw);
  return field.eval(p) < 0.0;
}
}  // namespace

namespace {

// A loop's vertex inside its cell, on the segment from the mean of the
// loop's inside edge ends to the mean of its outside ends; it starts at the
// loop centroid's projection (polish moves it).
EdgeVertex center_vertex(const std::vector<EdgeVertex>& verts, const LoopRecord& rec, const std::uint32_t* vid) {
  const int len = rec.length;
  vec3 ci(0.0), co(0.0), centroid(0.0);
  for (int m = 0; m < len; ++m) {
    const EdgeVertex& ev = verts[vid[m]];
    const bool a_in = ev.va < 0.0;
    ci += a_in ? ev.a : ev.b;
    co += a_in ? ev.b : ev.a;
    centroid += ev.a + ev.t * (ev.b - ev.a);
  }
  ci /= double(len);
  co /= double(len);
  centroid /= double(len);
  const vec3 d = co - ci;
  const double dd = glm::dot(d, d);
  EdgeVertex cv;
  cv.key = center_key(rec.cell, rec.index);
  cv.a = ci;
  cv.b = co;
  cv.va = cv.vb = std::numeric_limits<double>::quiet_NaN();
  cv.t = dd > 0.0 ? std::clamp(glm::dot(centroid - ci, d) / dd, 0.0, 1.0) : 0.5;
  return cv;
}

}  // namespace

void mesh_block(const Lattice& lat, const std::array<std::int64_t, 3>& base, int cx, int cy,
                int cz, const double* values, BlockScratch& scratch, BlockMesh& out,
                PointEvaluator* field) {
  const std::size_t ncorner = static_cast<std::size_t>(cx) * cy * cz;
  if (scratch.edge_vertex.size() < 3 * ncorner) scratch.edge_vertex.assign(3 * ncorner, -1);
  const auto corner_index = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(k) * cy + j) * cx + i;
  };
  double v[8];
  std::uint32_t vid[12];
  (void)lat;
  // Inside flags of each row of corners along x (bit i: corner i): a cell
  // has a crossing exactly when its eight corners disagree, so a row of
  // cells is read from the four corner rows around it, and only its mixed
  // cells (a few percent) load their corner values.
  LIBGEOM_ASSERT(cx >= 1 && cx <= 64, "marching cubes: blocks are at most 64 corners wide");
  scratch.rows.resize(static_cast<std::size_t>(cy) * cz);
  for (std::size_t r = 0, q = 0; r < scratch.rows.size(); ++r) {
    std::uint64_t m = 0;
    for (int i = 0; i < cx; ++i, ++q) m |= (values[q] < 0.0 ? std::uint64_t(1) : 0) << i;
    scratch.rows[r] = m;
  }
  const std::uint64_t row_cells = (std::uint64_t(1) << (cx - 1)) - 1;
  for (int k = 0; k + 1 < cz; ++k)
    for (int j = 0; j + 1 < cy; ++j) {
      const std::uint64_t* r = scratch.rows.data();
      const std::size_t r0 = static_cast<std::size_t>(k) * cy + j, r1 = r0 + static_cast<std::size_t>(cy);
      const std::uint64_t any = r[r0] | r[r0 + 1] | r[r1] | r[r1 + 1], all = r[r0] & r[r0 + 1] & r[r1] & r[r1 + 1];
      for (std::uint64_t mixed = row_cells & (any | (any >> 1)) & ~(all & (all >> 1)); mixed; mixed &= mixed - 1) {
        const int i = std::countr_zero(mixed);
        unsigned config = 0;
        for (int c = 0; c < 8; ++c) {
          v[c] = values[corner_index(i + kCornerOffset[c][0], j + kCornerOffset[c][1],
                                     k + kCornerOffset[c][2])];
          config |= (v[c] < 0.0 ? 1u : 0u) << c;
        }
        if (config == 0 || config == 255) continue;
        ++out.surface_cells;
        unsigned connected = 0;
        const unsigned amb = ambiguous_faces(config);
        if (amb) {
          for (int f = 0; f < 6; ++f) {
            if (!((amb >> f) & 1u)) continue;
            if (field) {
              if (face_saddle_inside(lat, {base[0] + i, base[1] + j, base[2] + k}, f, v, *field))
                connected |= 1u << f;
              continue;
            }
            const auto& q = kFaceCorners[static_cast<std::size_t>(f)];
            const double fv[4] = {v[q[0]], v[q[1]], v[q[2]], v[q[3]]};
            if (inside_connected(fv)) connected |= 1u << f;
          }
        }
        const CellLoops& loops = cell_loops(config, connected);
        int pos = 0;
        for (int l = 0; l < loops.num_loops; ++l) {
          const int len = loops.length[l];
          for (int m = 0; m < len; ++m) {
            const int e = loops.edges[pos + m];
            const auto& ec = kEdgeCorners[static_cast<std::size_t>(e)];
            const int c0 = ec[0], c1 = ec[1];
            const unsigned axis = static_cast<unsigned>(e / 4);
            const int li = i + kCornerOffset[c0][0], lj = j + kCornerOffset[c0][1],
                      lk = k + kCornerOffset[c0][2];
            const std::size_t slot = corner_index(li, lj, lk) * 3 + axis;
            std::int32_t id = scratch.edge_vertex[slot];
            if (id < 0) {
              id = static_cast<std::int32_t>(out.verts.size());
              scratch.edge_vertex[slot] = id;
              scratch.touched.push_back(static_cast<std::uint32_t>(slot));
              const std::int64_t gi = base[0] + li, gj = base[1] + lj, gk = base[2] + lk;
              EdgeVertex ev;
              ev.key = edge_key(static_cast<std::uint64_t>(gi), static_cast<std::uint64_t>(gj),
                                static_cast<std::uint64_t>(gk), axis);
              ev.a = lat.point(gi, gj, gk);
              ev.b = ev.a;
              ev.b[static_cast<int>(axis)] = lat.coord(static_cast<int>(axis),
                                                       (axis == 0 ? gi : axis == 1 ? gj : gk) + 1);
              ev.va = v[c0];
              ev.vb = v[c1];
              ev.t = crossing_parameter(ev.va, ev.vb);
              out.verts.push_back(ev);
            }
            vid[m] = static_cast<std::uint32_t>(id);
          }
          // Record the loop; triangulation waits for the final positions.
          LoopRecord rec;
          rec.first = static_cast<std::uint32_t>(out.loop_verts.size());
          rec.length = static_cast<std::uint8_t>(len);
          rec.apex = loops.apex[l];
          rec.apex_ok = loops.apex_ok[l];
          rec.index = static_cast<std::uint8_t>(l);
          rec.cell = {base[0] + i, base[1] + j, base[2] + k};
          out.loop_verts.insert(out.loop_verts.end(), vid, vid + len);
          if (rec.apex == kCenterApex) {
            rec.center = static_cast<std::uint32_t>(out.verts.size());
            out.verts.push_back(center_vertex(out.verts, rec, vid));
          }
          out.loops.push_back(rec);
          pos += len;
        }
      }
    }
  for (std::uint32_t s : scratch.touched) scratch.edge_vertex[s] = -1;
  scratch.touched.clear();
  // Components of the block: the vertices of a loop (and its centre) are
  // joined by its triangles, whatever the triangulation.
  UnionFind& uf = scratch.components;
  uf.reset(out.verts.size());
  for (const LoopRecord& r : out.loops) {
    const std::uint32_t* ids = out.loop_verts.data() + r.first;
    for (int m = 1; m < r.length; ++m) uf.unite(ids[0], ids[m]);
    if (r.center != 0xffffffffu) uf.unite(ids[0], r.center);
  }
  out.comp.resize(out.verts.size());
  std::uint32_t labels = 0;
  // At most four loops per cell: 16-bit labels hold blocks of up to 16384 cells.
  LIBGEOM_ASSERT(out.loops.size() <= 65536, "marching cubes: too many loops in a block for 16-bit components");
  for (std::size_t v = 0; v < out.verts.size(); ++v) {
    const std::uint32_t root = uf.find(static_cast<std::uint32_t>(v));
    out.comp[v] = root == v ? static_cast<std::uint16_t>(labels++) : out.comp[root];
  }
  out.num_comps = labels;
}

namespace {

// Eigen-decomposition of a symmetric 3×3 matrix by cyclic Jacobi rotations:
// a = v diag(w) vᵀ, columns of v are the eigenvectors. An off-diagonal
// entry too small to change the sum of the diagonal's magnitudes (rounding
// noise) is set to zero: without that, rounding kept such entries alive and
// every call ran all 32 sweeps (now about 4).
void symmetric_eigen(double a[3][3], double w[3], double v[3][3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) v[i][j] = i == j ? 1.0 : 0.0;
  const double scale = std::fabs(a[0][0]) + std::fabs(a[1][1]) + std::fabs(a[2][2]);
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = std::fabs(a[0][1]) + std::fabs(a[0][2]) + std::fabs(a[1][2]);
    if (off < 1e-300) break;
    for (int p = 0; p < 2; ++p)
      for (int q = p + 1; q < 3; ++q) {
        if (std::fabs(a[p][q]) < 1e-300 || scale + std::fabs(a[p][q]) == scale) {
          a[p][q] = a[q][p] = 0.0;
          continue;
        }
        const double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
        const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < 3; ++k) {
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = c * akp - s * akq;
          a[k][q] = s * akp + c * akq;
        }
        for (int k = 0; k < 3; ++k) {
          const double apk = a[p][k], aqk = a[q][k];
          a[p][k] = c * apk - s * aqk;
          a[q][k] = s * apk + c * aqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < 3; ++i) w[i] = a[i][i];
}

}  // namespace

GradientEvaluator& thread_gradient_evaluator(const Tape& tape) {
  thread_local std::optional<GradientEvaluator> evaluator;
  thread_local const void* current = nullptr;
  if (!evaluator) evaluator.emplace(tape);
  else if (current != tape.code().data()) evaluator->set_tape(tape);
  current = tape.code().data();
  return *evaluator;
}

namespace {

// Newton steps along the gradient (its fixed_axis component left out, if
// >= 0) for up to two points at once, one evaluation of all per step; a
// point stops when converged (within 1e-12 h; a plane after one step: the
// gradient there is the normal, without another evaluation) or after four
// steps. Each must end on the surface (1e-9 h) within h/2 of its start, with
// a usable gradient; only then are x and normal (the unit gradient) set.
bool project_points(GradientEvaluator& ge, std::span<vec3> x, double h, int fixed_axis, std::span<vec3> normal) {
  constexpr std::size_t kMax = 2;
  const std::size_t n = x.size();
  if (n == 0 || n > kMax || normal.size() != n) return false;
  vec3 pts[kMax], g[kMax];
  double f[kMax];
  bool done[kMax] = {false, false};
  std::size_t left = n;
  for (std::size_t k = 0; k < n; ++k) pts[k] = x[k];
  for (int it = 0; it < 5 && left > 0; ++it) {
    ge.eval(std::span<const vec3>(pts, n), std::span<double>(f, n), std::span<vec3>(g, n));
    for (std::size_t k = 0; k < n; ++k) {
      if (done[k]) continue;
      vec3 step = g[k];
      if (fixed_axis >= 0) step[fixed_axis] = 0.0;
      const double g2 = glm::dot(step, step);
      if (!(g2 > 1e-24) || !std::isfinite(f[k])) return false;
      if ((it > 0 && std::fabs(f[k]) <= 1e-12 * h * std::sqrt(g2)) || it == 4) {
        const double gl = glm::length(g[k]);
        if (!(gl > 1e-12) || !(std::fabs(f[k]) <= 1e-9 * h * gl) || glm::length(pts[k] - x[k]) > 0.5 * h)
          return false;
        done[k] = true;
        --left;
        continue;
      }
      pts[k] -= (f[k] / g2) * step;
    }
  }
  if (left > 0) return false;
  for (std::size_t k = 0; k < n; ++k) {
    normal[k] = g[k] / glm::length(g[k]);
    x[k] = pts[k];
  }
  return true;
}

}  // namespace

bool project_to_surface(GradientEvaluator& ge, vec3& x, double h, int fixed_axis, vec3& normal) {
  return project_points(ge, std::span<vec3>(&x, 1), h, fixed_axis, std::span<vec3>(&normal, 1));
}

namespace {

// The field for the points refine_edge_point evaluates around a loop's
// cell (within a cell of it: the line's point up to a quarter cell out, a
// quarter-cell offset, Newton steps of at most half a cell): the block's
// simplified tape when the cell is not on the block's boundary layer, else
// the field simplified on the block's box grown by a cell (or the whole
// tape). Simplified tapes give the same values on their boxes, so the
// choice changes the cost only.
const Tape& tape_for(const FeatureOptions& f, const LoopRecord& r) {
  if (!f.local_tape) return *f.tape;
  for (std::size_t k = 0; k < 3; ++k)
    if (r.cell[k] < f.local_lo[k] + 1 || r.cell[k] + 1 > f.local_hi[k] - 1)
      return f.tape_near ? (*f.tape_near)(r.cell) : *f.tape;
  return *f.local_tape;
}

// Refine a sharp edge's point p (edge direction d) with the field: on each of
// the two faces (normals na, nb, the loop vertices telling which side is
// which), project a point a distance delta from p onto the surface by Newton
// steps along the gradient, take the tangent plane there, and move p to the
// point of both planes nearest it; twice, with delta = h/4 then h/16. Returns
// false (p unchanged) when a projection fails (degenerate gradient, a jump
// to another surface, a normal that does not match its face).
bool refine_edge_point(const BlockMesh& m, const std::uint32_t* ids, int len, const vec3& na, const vec3& nb,
                       const vec3& d, double h, double cos_angle, const Tape& tape, vec3& p) {
  GradientEvaluator& ge = thread_gradient_evaluator(tape);
  vec3 q = p;
  for (const double delta : {0.25 * h, 0.0625 * h}) {
    vec3 s[2], nrm[2];
    const vec3 faces[2] = {na, nb};
    for (int k = 0; k < 2; ++k) {
      vec3 u = glm::cross(d, faces[k]);
      const double lu = glm::length(u);
      if (!(lu > 1e-12)) return false;
      u /= lu;
      // Towards the loop vertices whose normals belong to this face.
      double side = 0.0;
      for (int i = 0; i < len; ++i) {
        const vec3& n = m.normals[ids[i]];
        if (glm::dot(n, faces[k]) > glm::dot(n, faces[1 - k])) side += glm::dot(m.positions[ids[i]] - q, u);
      }
      if (side < 0.0) u = -u;
      s[k] = q + delta * u;
    }
    if (!project_points(ge, s, h, -1, nrm)) return false;
    for (int k = 0; k < 2; ++k)
      if (glm::dot(nrm[k], faces[k]) < cos_angle) return false;
    // Nearest point to q on both planes: q + la n0 + lb n1.
    const double a00 = 1.0, a01 = glm::dot(nrm[0], nrm[1]), a11 = 1.0;
    const double r0 = glm::dot(nrm[0], s[0] - q), r1 = glm::dot(nrm[1], s[1] - q);
    const double det = a00 * a11 - a01 * a01;
    if (!(det > 1e-6)) return false;  // nearly parallel faces: no edge to find
    const double la = (r0 * a11 - r1 * a01) / det, lb = (r1 * a00 - r0 * a01) / det;
    q += la * nrm[0] + lb * nrm[1];
  }
  if (!(glm::length(q - p) <= 0.5 * h)) return false;
  p = q;
  return true;
}

// Feature point of a loop, or false when the loop is smooth or the point is
// not usable (outside the cell, or the fan around it would fold).
// A sharp edge found in a cell: a point on it, its direction, and the
// normals of its two faces (for extending chains into neighbouring cells).
struct EdgeLine {
  vec3 p{0.0}, d{0.0}, na{0.0}, nb{0.0};
  bool valid = false;
};

// The fan around p must not fold: each triangle faces the way its loop edge's
// normals do, and has a non-vanishing area.
bool fan_ok(const BlockMesh& m, const std::uint32_t* ids, int len, const vec3& p, double h) {
  const double h2 = h * h;
  for (int i = 0; i < len; ++i) {
    const vec3& a = m.positions[ids[i]];
    const vec3& b = m.positions[ids[(i + 1) % len]];
    const vec3 tn = glm::cross(a - p, b - p);
    const double area2 = glm::length(tn);
    if (!(area2 > 1e-12 * h2)) return false;
    if (!(glm::dot(tn, m.normals[ids[i]] + m.normals[ids[(i + 1) % len]]) > 0.0)) return false;
  }
  return true;
}

bool feature_point(const BlockMesh& m, const LoopRecord& r, const Lattice& lat,
                   const FeatureOptions& f, vec3& out, EdgeLine* line = nullptr) {
  const std::uint32_t* ids = m.loop_verts.data() + r.first;
  const int len = r.length;
  double min_dot = 1.0;
  for (int i = 0; i < len; ++i)
    for (int j = i + 1; j < len; ++j)
      min_dot = std::min(min_dot, glm::dot(m.normals[ids[i]], m.normals[ids[j]]));
  if (min_dot >= f.cos_angle) return false;
  vec3 c(0.0);
  for (int i = 0; i < len; ++i) c += m.positions[ids[i]];
  c /= double(len);
  double ata[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  vec3 atb(0.0);
  for (int i = 0; i < len; ++i) {
    const vec3& n = m.normals[ids[i]];
    const double d = glm::dot(n, m.positions[ids[i]] - c);
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) ata[a][b] += n[a] * n[b];
      atb[a] += n[a] * d;
    }
  }
  double w[3], v[3][3];
  symmetric_eigen(ata, w, v);
  const double wmax = std::max({std::fabs(w[0]), std::fabs(w[1]), std::fabs(w[2])});
  if (!(wmax > 0.0)) return false;
  vec3 y(0.0);
  int rank = 0, null_axis = -1;
  for (int e = 0; e < 3; ++e) {
    if (std::fabs(w[e]) < f.rank_threshold * wmax) {  // rank-revealing truncation
      null_axis = e;
      continue;
    }
    ++rank;
    double proj = 0.0;
    for (int a = 0; a < 3; ++a) proj += v[a][e] * atb[a];
    for (int a = 0; a < 3; ++a) y[a] += v[a][e] * proj / w[e];
  }
  vec3 p = c + y;
  vec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = lat.coord(a, r.cell[static_cast<std::size_t>(a)]);
    hi[a] = lat.coord(a, r.cell[static_cast<std::size_t>(a)] + 1);
  }
  if (rank == 2) {
    // A sharp edge: the solutions form a line through p along the null
    // direction; take its point nearest the centroid within the cell.
    const vec3 d(v[0][null_axis], v[1][null_axis], v[2][null_axis]);
    double smin = -1e300, smax = 1e300;
    for (int a = 0; a < 3; ++a) {
      if (std::fabs(d[a]) < 1e-300) {
        if (p[a] < lo[a] || p[a] > hi[a]) return false;
        continue;
      }
      double s0 = (lo[a] - p[a]) / d[a], s1 = (hi[a] - p[a]) / d[a];
      if (s0 > s1) std::swap(s0, s1);
      smin = std::max(smin, s0);
      smax = std::min(smax, s1);
    }
    if (!(smin <= smax)) return false;
    p += std::clamp(0.0, smin, smax) * d;
    if (f.tape) {
      // The two faces: the pair of loop normals furthest apart.
      int ia = 0, ib = 1;
      double best = 2.0;
      for (int i = 0; i < len; ++i)
        for (int j = i + 1; j < len; ++j) {
          const double dd = glm::dot(m.normals[ids[i]], m.normals[ids[j]]);
          if (dd < best) best = dd, ia = i, ib = j;
        }
      const auto inside = [&](const vec3& x) {
        for (int a = 0; a < 3; ++a)
          if (!(x[a] >= lo[a] && x[a] <= hi[a])) return false;
        return true;
      };
      vec3 q = p;
      bool refined = false;
      if (refine_edge_point(m, ids, len, m.normals[ids[ia]], m.normals[ids[ib]], d, lat.h.x, f.cos_angle, tape_for(f, r), q)) {
        if (inside(q)) {
          p = q;
          refined = true;
        } else {
          // The edge crosses only a corner of the cell: slide along it into
          // the cell and re-linearize there once more.
          double t0 = -1e300, t1 = 1e300;
          for (int a = 0; a < 3 && t0 <= t1; ++a) {
            if (std::fabs(d[a]) < 1e-300) {
              if (q[a] < lo[a] || q[a] > hi[a]) t0 = 1e300;
              continue;
            }
            double s0 = (lo[a] - q[a]) / d[a], s1 = (hi[a] - q[a]) / d[a];
            if (s0 > s1) std::swap(s0, s1);
            t0 = std::max(t0, s0);
            t1 = std::min(t1, s1);
          }
          if (t0 <= t1) {
            vec3 q2 = q + std::clamp(0.0, t0, t1) * d;
            for (int a = 0; a < 3; ++a) q2[a] = std::clamp(q2[a], lo[a], hi[a]);
            if (refine_edge_point(m, ids, len, m.normals[ids[ia]], m.normals[ids[ib]], d, lat.h.x, f.cos_angle,
                                  tape_for(f, r), q2) && inside(q2)) {
              p = q2;
              refined = true;
            }
          }
          // (Else the edge passes the cell by: the refined point, brought
          // into the cell, is the nearest start for the fallback below.)
          if (!refined)
            for (int a = 0; a < 3; ++a) q[a] = std::clamp(q[a], lo[a], hi[a]);
        }
      }
      if (!refined) {
        // The sharp edge is not found inside the cell (it runs past one of
        // the cell's faces or corners, or its faces' tangent planes could
        // not be taken). The point of the planes' line would sit off the
        // surface by up to a few hundredths of a cell on a curved edge: it
        // is put on the surface instead, projected from the refined point
        // brought into the cell or else from its own place, freely or within
        // a face of the cell it lies on, the first that stays in the cell
        // without folding the fan.
        bool placed = false;
        for (int which = 0; which < 2 && !placed; ++which) {
          const vec3 start = which == 0 ? q : p;
          if (which == 1 && p == q) break;  // (the refinement failed: the same start)
          for (int a = -1; a < 3 && !placed; ++a) {
            if (a >= 0 && start[a] != lo[a] && start[a] != hi[a]) continue;
            vec3 x = start, nrm;
            if (project_to_surface(thread_gradient_evaluator(tape_for(f, r)), x, lat.h.x, a, nrm) && inside(x) &&
                fan_ok(m, ids, len, x, lat.h.x)) {
              p = x;
              placed = true;
            }
          }
        }
      }
      if (line) *line = {p, d, m.normals[ids[ia]], m.normals[ids[ib]], true};
    }
  }
  if (!fan_ok(m, ids, len, p, lat.h.x)) {
    if (line) line->valid = false;
    return false;
  }
  out = p;
  return true;
}

// A point of a sharp edge found in a neighbouring cell (its line through
// this cell, then re-linearized with the field on the edge's two faces) for
// a loop whose own crossings all lie on one face: the chain of feature
// vertices along a curved or unaligned edge then has no gap there.
bool extended_point(const BlockMesh& m, const LoopRecord& r, const Lattice& lat, const FeatureOptions& f,
                    const EdgeLine& e, const LoopRecord& source, vec3& out) {
  const std::uint32_t* ids = m.loop_verts.data() + r.first;
  const int len = r.length;
  const double h = lat.h.x;
  vec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = lat.coord(a, r.cell[static_cast<std::size_t>(a)]);
    hi[a] = lat.coord(a, r.cell[static_cast<std::size_t>(a)] + 1);
  }
  // The part of the line inside the cell grown by a quarter cell (the edge
  // curves away from its tangent line).
  double smin = -1e300, smax = 1e300;
  for (int a = 0; a < 3; ++a) {
    const double l = lo[a] - 0.25 * h, u = hi[a] + 0.25 * h;
    if (std::fabs(e.d[a]) < 1e-300) {
      if (e.p[a] < l || e.p[a] > u) return false;
      continue;
    }
    double s0 = (l - e.p[a]) / e.d[a], s1 = (u - e.p[a]) / e.d[a];
    if (s0 > s1) std::swap(s0, s1);
    smin = std::max(smin, s0);
    smax = std::min(smax, s1);
  }
  if (!(smin <= smax)) return false;
  vec3 p = e.p + 0.5 * (smin + smax) * e.d;
  for (int a = 0; a < 3; ++a) p[a] = std::clamp(p[a], lo[a], hi[a]);
  // The loop's vertices all face one way: the side of each of the edge's
  // faces is taken from the loop that found the edge.
  if (!refine_edge_point(m, m.loop_verts.data() + source.first, source.length, e.na, e.nb, e.d, h,
                         f.cos_angle, tape_for(f, r), p))
    return false;
  for (int a = 0; a < 3; ++a)
    if (!(p[a] >= lo[a] && p[a] <= hi[a])) return false;
  // The point must be on the surface the loop sees: close to the plane of
  // the loop's own crossings (a cell's crossings approximate its surface
  // to a fraction of a cell).
  vec3 c(0.0), n(0.0);
  for (int i = 0; i < len; ++i) {
    c += m.positions[ids[i]];
    n += m.normals[ids[i]];
  }
  c /= double(len);
  const double nl = glm::length(n);
  if (!(nl > 0.0) || !(std::fabs(glm::dot(p - c, n / nl)) <= 0.5 * h)) return false;
  if (!fan_ok(m, ids, len, p, h)) return false;
  out = p;
  return true;
}

}  // namespace

void triangulate_block(BlockMesh& m, const Lattice& lat, const FeatureOptions* features) {
  if (m.base_vertices == static_cast<std::size_t>(-1)) {
    m.keys.resize(m.verts.size());
    for (std::size_t i = 0; i < m.verts.size(); ++i) m.keys[i] = m.verts[i].key;
    release(m.verts);
    m.base_vertices = m.keys.size();
    if (features) {  // centre vertices may be moved to feature points: remember them
      m.saved_centers.clear();
      for (const auto& r : m.loops)
        if (r.center != 0xffffffffu) m.saved_centers.push_back(m.positions[r.center]);
    }
  } else {  // again: drop the feature vertices and triangles of the last run
    m.keys.resize(m.base_vertices);
    m.comp.resize(m.base_vertices);
    m.positions.resize(m.base_vertices);
    if (!m.normals.empty()) m.normals.resize(m.base_vertices);
    m.tris.clear();
    std::size_t q = 0;
    for (const auto& r : m.loops)
      if (r.center != 0xffffffffu) m.positions[r.center] = m.saved_centers[q++];
  }
  m.feature.assign(m.keys.size(), 0);
  // Feature points: from each loop's own crossings, then (with the field) in
  // loops next to a sharp edge found in a face-adjacent cell of the block.
  const std::size_t nloops = m.loops.size();
  std::vector<char> has_fp(features ? nloops : 0, 0);
  std::vector<vec3> fps(features ? nloops : 0);
  if (features) {
    std::vector<EdgeLine> lines(nloops);
    std::vector<char> allowed(nloops, 0);
    for (std::size_t li = 0; li < nloops; ++li) {
      const LoopRecord& r = m.loops[li];
      allowed[li] = (!features->disabled ||
                     !std::binary_search(features->disabled->begin(), features->disabled->end(),
                                         center_key(r.cell, r.index))) ? 1 : 0;
      if (allowed[li] && r.length >= 3) has_fp[li] = feature_point(m, r, lat, *features, fps[li], &lines[li]) ? 1 : 0;
    }
    if (features->tape) {
      std::vector<std::pair<std::array<std::int64_t, 3>, std::uint32_t>> by_cell;
      for (std::size_t li = 0; li < nloops; ++li)
        if (has_fp[li] && lines[li].valid) by_cell.emplace_back(m.loops[li].cell, static_cast<std::uint32_t>(li));
      std::sort(by_cell.begin(), by_cell.end());
      if (!by_cell.empty())
        for (std::size_t li = 0; li < nloops; ++li) {
          const LoopRecord& r = m.loops[li];
          if (has_fp[li] || !allowed[li] || r.length < 3 || r.apex == kCenterApex) continue;
          for (int nb = 0; nb < 6 && !has_fp[li]; ++nb) {
            std::array<std::int64_t, 3> c = r.cell;
            c[static_cast<std::size_t>(nb / 2)] += nb % 2 ? 1 : -1;
            auto it = std::lower_bound(by_cell.begin(), by_cell.end(), std::make_pair(c, std::uint32_t(0)));
            for (; it != by_cell.end() && it->first == c && !has_fp[li]; ++it)
              if (extended_point(m, r, lat, *features, lines[it->second], m.loops[it->second], fps[li])) has_fp[li] = 1;
          }
        }
    }
  }
  for (std::size_t li = 0; li < nloops; ++li) {
    LoopRecord& r = m.loops[li];
    const std::uint32_t* vid = m.loop_verts.data() + r.first;
    const int len = r.length;
    if (features && has_fp[li]) {
      const vec3 fp = fps[li];
      std::uint32_t c = r.center;
      if (c == 0xffffffffu) {
        // A new vertex inside the cell; its key follows the centre scheme.
        c = static_cast<std::uint32_t>(m.keys.size());
        m.keys.push_back(center_key(r.cell, r.index));
        m.comp.push_back(m.comp[vid[0]]);
        m.positions.push_back(fp);
        vec3 n(0.0);
        for (int i = 0; i < len; ++i) n += m.normals[vid[i]];
        const double nl = glm::length(n);
        m.normals.push_back(nl > 0 ? n / nl : vec3(0.0));
        m.feature.push_back(1);

      } else {
        m.positions[c] = fp;
        m.feature[c] = 1;
      }
      for (int i = 0; i < len; ++i) m.tris.push_back({c, vid[i], vid[(i + 1) % len]});
      continue;
    }
    plain_loop_triangles(r, vid, m.positions, m.tris);
  }
}

namespace {

// Certainly disjoint (up to `margin`): some axis among the two normals, the
// edge cross products and the in-plane edge normals separates the two
// triangles' projections by more than the margin (the separating axis
// theorem). False: they may meet.
bool triangles_apart(const vec3 (&a)[3], const vec3 (&b)[3], double margin) {
  const vec3 na = glm::cross(a[1] - a[0], a[2] - a[0]), nb = glm::cross(b[1] - b[0], b[2] - b[0]);
  const auto separates = [&](const vec3& axis) {
    const double len = glm::length(axis);
    if (!(len > 0.0)) return false;
    double alo = glm::dot(a[0], axis), ahi = alo, blo = glm::dot(b[0], axis), bhi = blo;
    for (int k = 1; k < 3; ++k) {
      const double x = glm::dot(a[k], axis), y = glm::dot(b[k], axis);
      alo = std::min(alo, x), ahi = std::max(ahi, x), blo = std::min(blo, y), bhi = std::max(bhi, y);
    }
    return alo > bhi + margin * len || blo > ahi + margin * len;
  };
  if (separates(na) || separates(nb)) return true;
  for (int i = 0; i < 3; ++i) {
    const vec3 ea = a[(i + 1) % 3] - a[i], eb = b[(i + 1) % 3] - b[i];
    if (separates(glm::cross(na, ea)) || separates(glm::cross(nb, eb))) return true;
    for (int j = 0; j < 3; ++j)
      if (separates(glm::cross(ea, b[(j + 1) % 3] - b[j]))) return true;
  }
  return false;
}

}  // namespace

void plain_loop_triangles(const LoopRecord& r, const std::uint32_t* vid, const std::vector<vec3>& P,
                          std::vector<Mesh::Triangle>& tris) {
  const int len = r.length;
  if (len == 3) {
    tris.push_back({vid[0], vid[1], vid[2]});
  } else if (r.apex == kCenterApex) {
    const std::uint32_t c = r.center;
    for (int i = 0; i < len; ++i) tris.push_back({c, vid[i], vid[(i + 1) % len]});
  } else if (len == 4 && r.apex_ok == 0xF) {
    // Both diagonals are valid: split along the shorter one.
    const double d02 = glm::length(P[vid[0]] - P[vid[2]]), d13 = glm::length(P[vid[1]] - P[vid[3]]);
    if (d02 <= d13) {
      tris.push_back({vid[0], vid[1], vid[2]});
      tris.push_back({vid[0], vid[2], vid[3]});
    } else {
      tris.push_back({vid[1], vid[2], vid[3]});
      tris.push_back({vid[1], vid[3], vid[0]});
    }
  } else {
    const int apex = r.apex;
    for (int i = 1; i + 1 < len; ++i) tris.push_back({vid[apex], vid[(apex + i) % len], vid[(apex + i + 1) % len]});
  }
}

std::size_t center_crossing_loops(BlockMesh& m, double cell) {
  std::size_t changed = 0;
  std::vector<Mesh::Triangle> ta, tb;
  const double margin = 1e-9 * cell;
  const auto& P = m.positions;
  // (A cell's loops are recorded one after the other.)
  for (std::size_t first = 0, end = 0; first < m.loops.size(); first = end) {
    end = first + 1;
    while (end < m.loops.size() && m.loops[end].cell == m.loops[first].cell) ++end;
    if (end - first < 2) continue;
    bool crossing = false;
    for (std::size_t p = first; p < end && !crossing; ++p)
      for (std::size_t q = p + 1; q < end && !crossing; ++q) {
        ta.clear();
        tb.clear();
        plain_loop_triangles(m.loops[p], m.loop_verts.data() + m.loops[p].first, P, ta);
        plain_loop_triangles(m.loops[q], m.loop_verts.data() + m.loops[q].first, P, tb);
        for (const auto& x : ta)
          for (const auto& y : tb) {
            const vec3 a[3] = {P[x[0]], P[x[1]], P[x[2]]}, b[3] = {P[y[0]], P[y[1]], P[y[2]]};
            if (!triangles_apart(a, b, margin)) crossing = true;
          }
      }
    if (!crossing) continue;
    // Centre vertices for the cell's loops of four or more that have none.
    for (std::size_t l = first; l < end; ++l) {
      LoopRecord& r = m.loops[l];
      if (r.length < 4 || r.apex == kCenterApex) continue;
      r.apex = kCenterApex;
      r.center = static_cast<std::uint32_t>(m.verts.size());
      m.verts.push_back(center_vertex(m.verts, r, m.loop_verts.data() + r.first));
      m.comp.push_back(m.comp[m.loop_verts[r.first]]);
      ++changed;
    }
  }
  return changed;
}

void flip_feature_edges(Mesh& mesh, const std::vector<std::uint8_t>& feature) {
  // Fan triangles around feature vertices are (F, A, B) with F first. Map
  // each fan's outer edge A→B to its triangle; the triangle across is the
  // one holding B→A.
  struct EdgeHash {
    std::size_t operator()(std::uint64_t k) const noexcept { return std::hash<std::uint64_t>()(k * 0x9E3779B97F4A7C15ull); }
  };
  const auto key = [](index_t a, index_t b) { return (std::uint64_t(a) << 32) | b; };
  std::unordered_map<std::uint64_t, std::uint32_t, EdgeHash> outer;
  auto& T = mesh.triangles;
  // The fans, and the triangles with two feature vertices (in order; both
  // from one pass over the mesh for the triangles with any).
  const std::vector<std::uint32_t> with_feature =
      parallel_filter(T.size(), [&](std::size_t t) { return (feature[T[t][0]] | feature[T[t][1]] | feature[T[t][2]]) != 0; });
  std::vector<std::uint32_t> fans, pairs;
  for (const std::uint32_t t : with_feature) {
    if (feature[T[t][0]]) fans.push_back(t);
    if ((feature[T[t][0]] ? 1 : 0) + (feature[T[t][1]] ? 1 : 0) + (feature[T[t][2]] ? 1 : 0) >= 2) pairs.push_back(t);
  }
  outer.reserve(fans.size());
  for (std::uint32_t t : fans) outer.emplace(key(T[t][1], T[t][2]), t);
  std::vector<std::uint8_t> used(T.size(), 0);
  std::unordered_map<std::uint64_t, char, EdgeHash> joined;  // feature pairs already linked
  joined.reserve(2 * pairs.size());
  // (including by an edge that is already there: a flip must not double it)
  for (std::uint32_t t : pairs)
    for (int k = 0; k < 3; ++k) {
      const index_t a = T[t][k], b = T[t][(k + 1) % 3];
      if (feature[a] && feature[b]) joined.emplace(key(std::min(a, b), std::max(a, b)), 1);
    }
  const auto& P = mesh.positions;
  for (const std::uint32_t t1 : fans) {
    if (used[t1] || !feature[T[t1][0]]) continue;
    const index_t F = T[t1][0], A = T[t1][1], B = T[t1][2];
    const auto it = outer.find(key(B, A));
    if (it == outer.end()) continue;
    const std::uint32_t t2 = it->second;
    if (used[t2]) continue;
    const index_t G = T[t2][0];
    if (G == F) continue;
    // A or B on the chain (a gap vertex): the new triangles would be
    // slivers along it.
    if (feature[A] || feature[B]) continue;
    const std::uint64_t pair = key(std::min(F, G), std::max(F, G));
    if (joined.count(pair)) continue;
    const vec3 n1 = glm::cross(P[A] - P[F], P[B] - P[F]);
    const vec3 n2 = glm::cross(P[B] - P[G], P[A] - P[G]);
    const vec3 m1 = glm::cross(P[A] - P[F], P[G] - P[F]);  // (F, A, G)
    const vec3 m2 = glm::cross(P[B] - P[G], P[F] - P[G]);  // (G, B, F)
    const vec3 ref = n1 + n2;
    const double scale = glm::dot(P[A] - P[B], P[A] - P[B]);
    if (!(glm::length(m1) > 1e-12 * scale && glm::length(m2) > 1e-12 * scale)) continue;
    if (!(glm::dot(m1, ref) > 0.0 && glm::dot(m2, ref) > 0.0)) continue;
    // No fold at the new edge (a sharp edge bends by less than ~155°).
    if (!(glm::dot(m1, m2) > -0.9 * glm::length(m1) * glm::length(m2))) continue;
    T[t1] = {F, A, G};
    T[t2] = {G, B, F};
    used[t1] = used[t2] = 1;
    joined.emplace(pair, 1);
  }
}

namespace {

// A set of lattice cells (integer coordinates, any sign), stored as bit
// blocks of 8 x 8 x 8 cells found through an open-addressing table of their
// block coordinates: a lookup is a hash probe and a bit test.
class CellSet {
 public:
  // The cells of the boxes [lo, hi] (inclusive) that for_each_box(fn)
  // passes to fn, each once or more.
  template <class ForEachBox>
  explicit CellSet(ForEachBox&& for_each_box) {
    std::vector<std::uint64_t> blocks;
    for_each_box([&](const std::int64_t lo[3], const std::int64_t hi[3]) {
      for (std::int64_t i = lo[0] >> 3; i <= hi[0] >> 3; ++i)
        for (std::int64_t j = lo[1] >> 3; j <= hi[1] >> 3; ++j)
          for (std::int64_t k = lo[2] >> 3; k <= hi[2] >> 3; ++k) blocks.push_back(pack(i, j, k));
    });
    std::sort(blocks.begin(), blocks.end());
    blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
    std::size_t cap = 16;
    while (cap < 2 * blocks.size()) cap *= 2;
    keys_.assign(cap, kEmpty);
    at_.assign(cap, 0);
    bits_.assign(blocks.size() * 8, 0);
    for (std::size_t b = 0; b < blocks.size(); ++b) {
      const std::size_t q = slot(blocks[b]);
      keys_[q] = blocks[b];
      at_[q] = static_cast<std::uint32_t>(b);
    }
    for_each_box([&](const std::int64_t lo[3], const std::int64_t hi[3]) {
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
        for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
          for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
            const std::size_t q = slot(pack(i >> 3, j >> 3, k >> 3));
            const unsigned bit = static_cast<unsigned>(((i & 7) << 6) | ((j & 7) << 3) | (k & 7));
            bits_[8 * at_[q] + (bit >> 6)] |= std::uint64_t(1) << (bit & 63);
          }
    });
  }

  // Some cell of the box [lo, hi] is in the set.
  bool any(const std::int64_t lo[3], const std::int64_t hi[3]) const {
    // Block by block (a box of a few cells: mostly one probe).
    for (std::int64_t bi = lo[0] >> 3; bi <= hi[0] >> 3; ++bi)
      for (std::int64_t bj = lo[1] >> 3; bj <= hi[1] >> 3; ++bj)
        for (std::int64_t bk = lo[2] >> 3; bk <= hi[2] >> 3; ++bk) {
          const std::size_t q = slot(pack(bi, bj, bk));
          if (keys_[q] == kEmpty) continue;
          const std::uint64_t* bits = &bits_[8 * at_[q]];
          for (std::int64_t i = std::max(lo[0], 8 * bi); i <= std::min(hi[0], 8 * bi + 7); ++i)
            for (std::int64_t j = std::max(lo[1], 8 * bj); j <= std::min(hi[1], 8 * bj + 7); ++j)
              for (std::int64_t k = std::max(lo[2], 8 * bk); k <= std::min(hi[2], 8 * bk + 7); ++k) {
                const unsigned bit = static_cast<unsigned>(((i & 7) << 6) | ((j & 7) << 3) | (k & 7));
                if ((bits[bit >> 6] >> (bit & 63)) & 1u) return true;
              }
        }
    return false;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);
  static std::uint64_t pack(std::int64_t i, std::int64_t j, std::int64_t k) {
    return (static_cast<std::uint64_t>(i & 0x1FFFFF) << 42) | (static_cast<std::uint64_t>(j & 0x1FFFFF) << 21) |
           static_cast<std::uint64_t>(k & 0x1FFFFF);
  }
  std::size_t slot(std::uint64_t key) const {
    const std::size_t mask = keys_.size() - 1;
    std::size_t q = static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 32) & mask;
    while (keys_[q] != kEmpty && keys_[q] != key) q = (q + 1) & mask;
    return q;
  }
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> at_;
  std::vector<std::uint64_t> bits_;
};

}  // namespace

std::vector<std::array<index_t, 2>> feature_intersections(const Mesh& mesh,
                                                         const std::vector<std::uint8_t>& feature,
                                                         double h) {
  const auto& T = mesh.triangles;
  const auto& P = mesh.positions;
  // The grid cells (cell h) a triangle's box touches (any grid will do: two
  // triangles that meet have overlapping boxes, which share a cell).
  const double inv_h = 1.0 / h;
  const auto cells_of = [&](std::size_t t, std::int64_t lo[3], std::int64_t hi[3]) {
    vec3 a = P[T[t][0]], b = a;
    for (int k = 1; k < 3; ++k) {
      a = glm::min(a, P[T[t][k]]);
      b = glm::max(b, P[T[t][k]]);
    }
    for (int d = 0; d < 3; ++d) {
      lo[d] = static_cast<std::int64_t>(std::floor(a[d] * inv_h));
      hi[d] = static_cast<std::int64_t>(std::floor(b[d] * inv_h));
    }
  };
  const auto is_seed = [&](std::size_t t) { return feature[T[t][0]] || feature[T[t][1]] || feature[T[t][2]]; };
  // Seeds: triangles with a feature vertex; the cells they touch.
  const std::vector<std::uint32_t> seeds = parallel_filter(T.size(), is_seed);
  if (seeds.empty()) return {};
  const CellSet cells([&](auto&& fn) {
    for (std::uint32_t t : seeds) {
      std::int64_t lo[3], hi[3];
      cells_of(t, lo, hi);
      fn(lo, hi);
    }
  });
  // The triangles that touch those cells: the seeds and their neighbours
  // in space (the only ones a seed can meet; plain triangles never meet).
  const std::vector<std::uint32_t> taken = parallel_filter(T.size(), [&](std::size_t t) {
    if (is_seed(t)) return true;
    std::int64_t lo[3], hi[3];
    cells_of(t, lo, hi);
    return cells.any(lo, hi);
  });
  // Sub-mesh of the taken triangles, checked with exact predicates.
  Mesh sub;
  std::vector<char> seed;
  std::vector<index_t> vmap(P.size(), static_cast<index_t>(-1));
  sub.triangles.reserve(taken.size());
  seed.reserve(taken.size());
  for (std::uint32_t t : taken) {
    seed.push_back(is_seed(t) ? 1 : 0);
    Mesh::Triangle nt;
    for (int k = 0; k < 3; ++k) {
      index_t& m = vmap[T[t][k]];
      if (m == static_cast<index_t>(-1)) {
        m = static_cast<index_t>(sub.positions.size());
        sub.positions.push_back(P[T[t][k]]);
      }
      nt[k] = m;
    }
    sub.triangles.push_back(nt);
  }
  std::vector<std::array<index_t, 2>> out;
  for (const auto& p : intersecting_triangles(sub, &seed, h)) out.push_back({taken[p[0]], taken[p[1]]});
  return out;
}

void compact_block(BlockMesh& m) {
  release(m.loops);
  release(m.loop_verts);
  release(m.saved_centers);
}

Mesh merge_blocks(std::vector<BlockMesh>& blocks, bool normals,
                  std::vector<std::uint8_t>* feature_flags, std::vector<std::uint64_t>* keys,
                  std::vector<std::uint32_t>* comps, const ComponentFilter* filter) {
  Mesh mesh;
  std::vector<std::uint64_t> own_keys;
  std::vector<std::uint32_t> own_comps;
  if (filter && *filter) {
    if (!keys) keys = &own_keys;
    if (!comps) comps = &own_comps;
  }
    std::vector<std::size_t> offset(blocks.size() + 1, 0);
    for (std::size_t b = 0; b < blocks.size(); ++b) offset[b + 1] = offset[b] + blocks[b].keys.size();
    const std::size_t nv = offset.back();
    std::vector<std::pair<std::uint64_t, std::uint64_t>> keyed(nv);
    tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t b) {
      for (std::size_t i = 0; i < blocks[b].keys.size(); ++i) keyed[offset[b] + i] = {blocks[b].keys[i], offset[b] + i};
    });
    tbb::parallel_sort(keyed.begin(), keyed.end());
    std::vector<std::uint32_t> remap(nv);
    if (keys) keys->clear();
    std::vector<std::uint32_t> block_of(nv);
    for (std::size_t b = 0; b < blocks.size(); ++b)
      std::fill(block_of.begin() + static_cast<std::ptrdiff_t>(offset[b]),
                block_of.begin() + static_cast<std::ptrdiff_t>(offset[b + 1]), static_cast<std::uint32_t>(b));
    // Components: the blocks' own, joined where blocks share a vertex.
    std::vector<std::uint32_t> node_of;  // per sequence number: (block, component) node
    UnionFind nodes;
    if (comps) {
      std::vector<std::uint32_t> node_offset(blocks.size() + 1, 0);
      for (std::size_t b = 0; b < blocks.size(); ++b) node_offset[b + 1] = node_offset[b] + blocks[b].num_comps;
      nodes.reset(node_offset.back());
      node_of.resize(nv);
      tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t b) {
        for (std::size_t i = 0; i < blocks[b].keys.size(); ++i) node_of[offset[b] + i] = node_offset[b] + blocks[b].comp[i];
      });
    }
    std::vector<std::uint64_t> first;  // sequence number of each unique vertex
    first.reserve(nv / 2 + 1);
    for (std::size_t i = 0; i < nv; ++i) {
      if (i == 0 || keyed[i].first != keyed[i - 1].first) {
        first.push_back(keyed[i].second);
        if (keys) keys->push_back(keyed[i].first);
      } else if (comps) {
        nodes.unite(node_of[keyed[i - 1].second], node_of[keyed[i].second]);
      }
      remap[keyed[i].second] = static_cast<std::uint32_t>(first.size() - 1);
    }
    if (first.size() > 0xffffffffull)
      throw Error(ErrorCode::Unsupported, "tessellate: more than 2^32 vertices");
    std::size_t num_comps = 0;
    if (comps) {
      // Numbered in the order of their root nodes (block order, then the
      // block's own order: independent of the threads).
      auto& parent = nodes.parent;
      for (std::size_t c = 0; c < parent.size(); ++c) parent[c] = parent[parent[c]];  // roots (parents precede)
      std::vector<std::uint32_t> label(parent.size(), 0);
      std::uint32_t next = 0;
      for (std::size_t c = 0; c < parent.size(); ++c) label[c] = parent[c] == c ? next++ : label[parent[c]];
      num_comps = next;
      comps->resize(first.size());
      tbb::parallel_for(std::size_t(0), first.size(), [&](std::size_t u) { (*comps)[u] = label[node_of[first[u]]]; });
    }
    // Components left out: their vertices go (the rest shift down), their
    // triangles too (a triangle's vertices are in one component).
    std::vector<char> drop;
    if (filter && *filter) drop = (*filter)(*keys, *comps, num_comps);
    const bool dropping = std::find(drop.begin(), drop.end(), 1) != drop.end();
    if (dropping) {
      const std::vector<std::uint32_t> kept = parallel_filter(first.size(), [&](std::size_t u) { return !drop[(*comps)[u]]; });
      std::vector<std::uint32_t> new_index(first.size(), 0xffffffffu);
      tbb::parallel_for(std::size_t(0), kept.size(), [&](std::size_t q) { new_index[kept[q]] = static_cast<std::uint32_t>(q); });
      tbb::parallel_for(std::size_t(0), nv, [&](std::size_t seq) { remap[seq] = new_index[remap[seq]]; });
      const auto squeeze = [&](auto& v) {
        std::remove_reference_t<decltype(v)> out(kept.size());
        tbb::parallel_for(std::size_t(0), kept.size(), [&](std::size_t q) { out[q] = v[kept[q]]; });
        v.swap(out);
      };
      squeeze(first);
      if (keys != &own_keys) squeeze(*keys);
      if (comps != &own_comps) squeeze(*comps);
    }
    if (feature_flags) {  // room for the gap vertices (close_feature_gaps) without a reallocation
      const std::size_t room = first.size() + first.size() / 32 + 16;
      mesh.positions.reserve(room);
      if (normals) mesh.normals.reserve(room);
      if (keys) keys->reserve(room);
      feature_flags->reserve(room);
    }
    mesh.positions.resize(first.size());
    if (normals) mesh.normals.resize(first.size());
    tbb::parallel_for(std::size_t(0), first.size(), [&](std::size_t u) {
      const std::size_t seq = first[u];
      const std::size_t b = block_of[seq];
      mesh.positions[u] = blocks[b].positions[seq - offset[b]];
      if (normals) mesh.normals[u] = blocks[b].normals[seq - offset[b]];
    });
    if (feature_flags) {
      feature_flags->assign(first.size(), 0);
      for (std::size_t u = 0; u < first.size(); ++u) {
        const std::size_t seq = first[u];
        const std::size_t b = block_of[seq];
        const auto& f = blocks[b].feature;
        (*feature_flags)[u] = seq - offset[b] < f.size() ? f[seq - offset[b]] : 0;
      }
    }
    std::vector<std::size_t> toff(blocks.size() + 1, 0);
    std::vector<std::size_t> count(blocks.size());
    tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t b) {
      count[b] = blocks[b].tris.size();
      if (dropping)
        count[b] = static_cast<std::size_t>(std::count_if(blocks[b].tris.begin(), blocks[b].tris.end(), [&](const auto& tri) {
          return remap[offset[b] + tri[0]] != 0xffffffffu;
        }));
    });
    for (std::size_t b = 0; b < blocks.size(); ++b) toff[b + 1] = toff[b] + count[b];
    if (feature_flags) mesh.triangles.reserve(toff.back() + toff.back() / 32 + 16);
    mesh.triangles.resize(toff.back());
    tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t b) {
      std::size_t out = toff[b];
      for (const auto& tri : blocks[b].tris) {
        const std::uint32_t a = remap[offset[b] + tri[0]];
        if (a == 0xffffffffu) continue;
        mesh.triangles[out++] = {a, remap[offset[b] + tri[1]], remap[offset[b] + tri[2]]};
      }
    });
  return mesh;
}

}  // namespace geom::detail
