// tessellate(): interval-pruned octree over bricks of 8×8×8 cells, marching
// cubes on the leaf bricks with per-brick simplified tapes, root polishing,
// gradient normals, and a deterministic merge of the bricks by edge key.
#include <geom/tessellate/tessellate.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <numeric>
#include <string>

#include <tbb/concurrent_vector.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>
#include <tbb/task_arena.h>

#include <geom/core/error.hpp>
#include <geom/implicit/query.hpp>
#include <geom/implicit/tape.hpp>

#include "brick_impl.hpp"
#include "coarsen_impl.hpp"
#include "flatten_impl.hpp"
#include "core/format_impl.hpp"
#include "core/threads_impl.hpp"

namespace geom {

namespace {

using detail::BlockMesh;
using detail::BlockScratch;
using detail::Lattice;
using Clock = std::chrono::steady_clock;

constexpr int kBrick = 8;  // cells per brick side

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

using detail::num;

struct Leaf {
  std::int64_t order;             // linear brick index (z-major)
  std::array<std::int64_t, 3> brick;
  Tape tape;
};

struct Octree {
  const Lattice& lat;
  std::array<std::int64_t, 3> cells;   // lattice cells per axis
  std::array<std::int64_t, 3> bricks;  // bricks per axis
  tbb::enumerable_thread_specific<IntervalEvaluator>& evaluators;
  tbb::concurrent_vector<Leaf>& leaves;
  std::atomic<std::size_t> visited{0}, culled{0};
  const CancelToken& cancel;

  Box3 node_box(const std::array<std::int64_t, 3>& lo, std::int64_t size) const {
    vec3 a, b;
    for (int k = 0; k < 3; ++k) {
      a[k] = lat.coord(k, lo[static_cast<std::size_t>(k)] * kBrick);
      b[k] = lat.coord(k, std::min((lo[static_cast<std::size_t>(k)] + size) * kBrick,
                                   cells[static_cast<std::size_t>(k)]));
    }
    return {a, b};
  }

  void visit(const std::array<std::int64_t, 3>& lo, std::int64_t size, const Tape& tape) {
    for (int k = 0; k < 3; ++k)
      if (lo[static_cast<std::size_t>(k)] >= bricks[static_cast<std::size_t>(k)]) return;
    if (cancel.cancelled()) return;
    IntervalEvaluator& ev = evaluators.local();
    ev.set_tape(tape);
    const Interval v = ev.eval(node_box(lo, size));
    visited.fetch_add(1, std::memory_order_relaxed);
    // Zero counts as outside: a node with f >= 0 everywhere has no inside
    // corner, one with f < 0 everywhere no outside corner.
    if (v.lo >= 0.0 || v.hi < 0.0) {
      culled.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    Tape sub = ev.simplify();
    if (size == 1) {
      const std::int64_t order = (lo[2] * bricks[1] + lo[1]) * bricks[0] + lo[0];
      leaves.push_back({order, lo, std::move(sub)});
      return;
    }
    const std::int64_t half = size / 2;
    const auto child = [&](int c) {
      return std::array<std::int64_t, 3>{lo[0] + ((c & 1) ? half : 0), lo[1] + ((c & 2) ? half : 0),
                                         lo[2] + ((c & 4) ? half : 0)};
    };
    if (size >= 4) {
      tbb::parallel_for(0, 8, [&](int c) { visit(child(c), half, sub); });
    } else {
      for (int c = 0; c < 8; ++c) visit(child(c), half, sub);
    }
  }
};

// Per-thread scratch for meshing bricks.
struct Worker {
  std::unique_ptr<PointEvaluator> point;
  std::unique_ptr<GradientEvaluator> gradient;
  BlockScratch scratch;
  std::vector<double> xs, ys, zs, values;
  std::vector<vec3> pts;
  std::vector<double> pv;
  std::vector<std::uint32_t> active;
};

// Safeguarded secant (regula falsi with the Anderson–Björck modification)
// on every crossing of a block at once: each round evaluates all
// unconverged vertices in one batch (from: only the vertices from that index
// on, e.g. centres added later).
void polish(BlockMesh& m, PointEvaluator& ev, Worker& w, std::size_t from = 0) {
  const std::size_t n = m.verts.size();
  // Centre vertices: evaluate their segment's ends; without a sign change
  // they keep their starting point (the loop centroid's projection).
  w.active.clear();
  for (std::size_t i = from; i < n; ++i)
    if (m.verts[i].is_center()) w.active.push_back(static_cast<std::uint32_t>(i));
  if (!w.active.empty()) {
    w.pts.resize(2 * w.active.size());
    w.pv.resize(w.pts.size());
    for (std::size_t q = 0; q < w.active.size(); ++q) {
      w.pts[2 * q] = m.verts[w.active[q]].a;
      w.pts[2 * q + 1] = m.verts[w.active[q]].b;
    }
    ev.eval(w.pts, w.pv);
    for (std::size_t q = 0; q < w.active.size(); ++q) {
      detail::EdgeVertex& v = m.verts[w.active[q]];
      if ((w.pv[2 * q] < 0.0) != (w.pv[2 * q + 1] < 0.0)) {
        v.va = w.pv[2 * q];
        v.vb = w.pv[2 * q + 1];
        v.t = detail::crossing_parameter(v.va, v.vb);
      }
    }
  }
  std::vector<double> lo(n, 0.0), hi(n, 1.0), flo(n), fhi(n);
  std::vector<int> side(n, 0);
  w.active.clear();
  for (std::size_t i = from; i < n; ++i) {
    flo[i] = m.verts[i].va;
    fhi[i] = m.verts[i].vb;
    if (!std::isnan(flo[i])) w.active.push_back(static_cast<std::uint32_t>(i));
  }
  constexpr double kTol = 1e-10;
  for (int iter = 0; iter < 48 && !w.active.empty(); ++iter) {
    const std::size_t na = w.active.size();
    w.pts.resize(na);
    w.pv.resize(na);
    for (std::size_t q = 0; q < na; ++q) {
      detail::EdgeVertex& v = m.verts[w.active[q]];
      w.pts[q] = v.a + v.t * (v.b - v.a);
    }
    ev.eval(w.pts, w.pv);
    std::size_t keep = 0;
    for (std::size_t q = 0; q < na; ++q) {
      const std::uint32_t i = w.active[q];
      detail::EdgeVertex& v = m.verts[i];
      const double f = w.pv[q];
      if (f == 0.0 || std::isnan(f)) continue;  // exact root (or give up)
      // The lower end's sign is the reference: same sign → move lo.
      // Anderson–Björck: when the same end moves twice in a row, the other
      // end's value is scaled by 1 − f_new / f_old (0.5 if that is not
      // positive; Illinois always takes 0.5), so the next step crosses.
      const auto scale = [](double f_new, double f_old) {
        const double g = 1.0 - f_new / f_old;
        return g > 0.0 ? g : 0.5;
      };
      if ((f < 0.0) == (m.verts[i].va < 0.0)) {
        if (side[i] == -1) fhi[i] *= scale(f, flo[i]);
        lo[i] = v.t;
        flo[i] = f;
        side[i] = -1;
      } else {
        if (side[i] == 1) flo[i] *= scale(f, fhi[i]);
        hi[i] = v.t;
        fhi[i] = f;
        side[i] = 1;
      }
      const double width = hi[i] - lo[i];
      double t = lo[i] - flo[i] * width / (fhi[i] - flo[i]);
      if (!(t > lo[i] && t < hi[i])) t = 0.5 * (lo[i] + hi[i]);
      v.t = std::clamp(t, detail::kMinEdgeFraction, 1.0 - detail::kMinEdgeFraction);
      if (width <= kTol) continue;
      w.active[keep++] = i;
    }
    w.active.resize(keep);
  }
}

// Unit gradients at a block's vertices (zero where the gradient vanishes).
void set_normals(BlockMesh& m, GradientEvaluator& ge) {
  m.normals.resize(m.positions.size());
  ge.eval(m.positions, {}, m.normals);
  for (auto& nrm : m.normals) {
    const double len = glm::length(nrm);
    nrm = len > 0.0 ? nrm / len : vec3(0.0);
  }
}

void finish_positions(BlockMesh& m) {
  m.positions.resize(m.verts.size());
  for (std::size_t i = 0; i < m.verts.size(); ++i) {
    const auto& v = m.verts[i];
    m.positions[i] = v.a + v.t * (v.b - v.a);
  }
}

// The meshed region as a field: max over the six planes of the bounds.
Expr bounds_field(const Box3& b) {
  const Expr X = x(), Y = y(), Z = z();
  const Expr terms[6] = {Expr(b.min.x) - X, X - Expr(b.max.x), Expr(b.min.y) - Y,
                         Y - Expr(b.max.y), Expr(b.min.z) - Z, Z - Expr(b.max.z)};
  return max(std::span<const Expr>(terms, 6));
}

}  // namespace

std::string TessellateStats::summary() const {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%dx%dx%d cells of %.6g, %zu octree nodes (%zu culled), %zu bricks, %zu surface "
                "cells, tape %zu -> %.1f instructions, %.3f s (bounds %.3f, octree %.3f, cells "
                "%.3f, merge %.3f)%s",
                nx, ny, nz, cell, nodes_visited, nodes_culled, bricks, surface_cells, tape_length,
                mean_leaf_tape_length, time_total, time_bounds, time_octree, time_cells, time_merge,
                clipped ? ", clipped by the bounds" : "");
  std::string out = buf;
  if (fragments_removed > 0) out += "; " + std::to_string(fragments_removed) + " fragments of thin parts removed";
  if (triangles_before_coarsening > 0) {
    std::snprintf(buf, sizeof buf,
                  "; coarsened %zu triangles (%zu planar bricks, %zu flat nodes re-triangulated in %d rounds, %zu collapses) "
                  "in %.3f s",
                  triangles_before_coarsening, planar_bricks, flat_nodes, flatten_rounds, collapses, time_coarsen);
    out += buf;
  }
  return out;
}

Mesh tessellate(const Solid& solid, const TessellateSettings& s, TessellateStats* stats_out) {
  const auto t_start = Clock::now();
  TessellateStats st;
  if (s.cell != 0.0 && s.resolution != 0)
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: give either cell or resolution, not both (cell=" + num(s.cell) +
                    ", resolution=" + std::to_string(s.resolution) + ")");
  if (s.cell < 0.0 || !std::isfinite(s.cell))
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: cell must be a positive number, got " + num(s.cell));
  if (s.resolution < 0 || (s.resolution > 0 && s.resolution < 4))
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: resolution must be at least 4, got " + std::to_string(s.resolution));
  if (s.threads < 0)
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: threads must be >= 0, got " + std::to_string(s.threads));
  ProgressReporter progress(s.progress, s.cancel);

  // Bounds and lattice.
  progress.phase("bounds", 0.0, 0.05);
  const int resolution = s.cell > 0 ? 0 : (s.resolution > 0 ? s.resolution : 128);
  Box3 region = s.bounds;
  double h = s.cell;
  // Not given: the default (empty) box; any other empty box (lo above hi on
  // some axis, or NaN) is a mistake, not a request for the solid's bounds.
  const Box3 unset;
  const bool given = !(region.min == unset.min && region.max == unset.max);
  if (given && region.is_empty())
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: bounds must have lo <= hi on every axis and no NaN, got (" + num(region.min.x) +
                    ", " + num(region.min.y) + ", " + num(region.min.z) + ") - (" + num(region.max.x) + ", " +
                    num(region.max.y) + ", " + num(region.max.z) + ")");
  if (!given) {
    const SolidBounds sb = solid_bounds(solid);
    if (!sb.bounded)
      throw Error(ErrorCode::InvalidArgument,
                  "tessellate: the solid is unbounded (it reaches " + num(1e6) +
                      " in some direction); give bounds to mesh a part of it");
    if (sb.box.is_empty()) {
      if (stats_out) *stats_out = st;
      return {};
    }
    const double L = sb.box.size()[sb.box.longest_axis()];
    if (h == 0.0) h = (L > 0 ? L : 1.0) / (resolution - 2);
    region = sb.box.padded(h);
  } else {
    if (!region.is_finite())
      throw Error(ErrorCode::InvalidArgument, "tessellate: bounds must be finite");
    const vec3 sz = region.size();
    if (!(sz.x > 0 && sz.y > 0 && sz.z > 0))
      throw Error(ErrorCode::InvalidArgument, "tessellate: bounds must have a positive size");
    if (h == 0.0) h = sz[region.longest_axis()] / resolution;
  }
  st.time_bounds = seconds_since(t_start);
  Lattice lat;
  lat.h = vec3(h);
  lat.origin = region.min - vec3(0.5 * h);
  std::array<std::int64_t, 3> cells{};
  for (int k = 0; k < 3; ++k) {
    const double n = std::ceil(region.size()[k] / h) + 1.0;
    if (!(n <= static_cast<double>(detail::kMaxLattice - 2)))
      throw Error(ErrorCode::InvalidArgument,
                  "tessellate: the lattice would have " + num(n) + " cells along axis " +
                      std::to_string(k) + " (at most " + std::to_string(detail::kMaxLattice - 2) +
                      "); use a larger cell");
    cells[static_cast<std::size_t>(k)] = static_cast<std::int64_t>(n);
  }
  const double total_cells = double(cells[0]) * double(cells[1]) * double(cells[2]);
  if (total_cells > static_cast<double>(s.max_cells))
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: " + num(total_cells) + " lattice cells exceed max_cells=" +
                    std::to_string(s.max_cells));
  st.nx = static_cast<int>(cells[0]);
  st.ny = static_cast<int>(cells[1]);
  st.nz = static_cast<int>(cells[2]);
  st.cell = h;
  st.bounds = region;

  if (!(s.max_error >= 0.0) || !std::isfinite(s.max_error))
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: max_error must be a number >= 0 (0: no coarsening), got " + num(s.max_error));
  if (!(s.max_cell >= 0.0) || !std::isfinite(s.max_cell))
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: max_cell must be a number >= 0 (0: unlimited), got " + num(s.max_cell));
  if (s.max_cell > 0.0 && !(s.max_error > 0.0))
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: max_cell (" + num(s.max_cell) +
                    ") limits the adaptive mode's triangles: it needs max_error > 0 (without it every edge is "
                    "within a cell anyway)");
  if (s.max_cell > 0.0 && s.max_cell < h)
    throw Error(ErrorCode::InvalidArgument, "tessellate: max_cell (" + num(s.max_cell) +
                                                ") must not be smaller than the cell (" + num(h) + ")");
  if (!(s.feature_angle > 0.0 && s.feature_angle < 3.14159))
    throw Error(ErrorCode::InvalidArgument,
                "tessellate: feature_angle must be in (0, pi) radians, got " + num(s.feature_angle));
  detail::FeatureOptions features;
  features.cos_angle = std::cos(s.feature_angle);
  const Tape tape = compile(max(solid.field(), bounds_field(region)));
  st.tape_length = tape.size();
  features.tape = &tape;

  tbb::task_arena arena(detail::arena_threads(s.threads));
  Mesh mesh;
  arena.execute([&] {
    // 1. Octree culling.
    progress.phase("octree", 0.05, 0.15);
    const auto t_oct = Clock::now();
    std::array<std::int64_t, 3> bricks{};
    std::int64_t top = 1;
    for (int k = 0; k < 3; ++k) {
      bricks[static_cast<std::size_t>(k)] = (cells[static_cast<std::size_t>(k)] + kBrick - 1) / kBrick;
      while (top < bricks[static_cast<std::size_t>(k)]) top *= 2;
    }
    tbb::enumerable_thread_specific<IntervalEvaluator> ievs([&] { return IntervalEvaluator(tape); });
    tbb::concurrent_vector<Leaf> leaves;
    Octree oct{lat, cells, bricks, ievs, leaves, {}, {}, progress.token()};
    oct.visit({0, 0, 0}, top, tape);
    progress.check();
    std::vector<Leaf> order(leaves.begin(), leaves.end());
    std::sort(order.begin(), order.end(), [](const Leaf& a, const Leaf& b) { return a.order < b.order; });
    st.nodes_visited = oct.visited;
    st.nodes_culled = oct.culled;
    st.bricks = order.size();
    double tape_sum = 0;
    for (const auto& l : order) tape_sum += static_cast<double>(l.tape.size());
    st.mean_leaf_tape_length = order.empty() ? 0.0 : tape_sum / static_cast<double>(order.size());
    st.time_octree = seconds_since(t_oct);

    // 2. Marching cubes on the leaf bricks.
    progress.phase("marching cubes", 0.15, 0.9);
    const auto t_cells = Clock::now();
    std::vector<BlockMesh> blocks(order.size());
    // Feature mode: the field near a cell, simplified on its brick's box
    // grown by a cell (made on first use), for the evaluations around the
    // cells of a brick's boundary layer, which reach out of the brick.
    const std::size_t n_bricks = static_cast<std::size_t>(bricks[0] * bricks[1] * bricks[2]);
    std::vector<std::uint32_t> leaf_of(s.features ? n_bricks : 0, 0xffffffffu);  // linear brick -> leaf
    for (std::size_t li = 0; li < order.size() && s.features; ++li)
      leaf_of[static_cast<std::size_t>(order[li].order)] = static_cast<std::uint32_t>(li);
    std::vector<Tape> near_tapes(s.features ? order.size() : 0);
    std::unique_ptr<std::once_flag[]> near_made(s.features ? new std::once_flag[order.size()] : nullptr);
    const detail::TapeNear near_tape = [&](const std::array<std::int64_t, 3>& cell) -> const Tape& {
      std::int64_t b[3];
      for (std::size_t k = 0; k < 3; ++k) {
        b[k] = cell[k] / kBrick;
        if (cell[k] < 0 || b[k] >= bricks[k]) return tape;
      }
      const std::uint32_t li = leaf_of[static_cast<std::size_t>((b[2] * bricks[1] + b[1]) * bricks[0] + b[0])];
      if (li == 0xffffffffu) return tape;
      std::call_once(near_made[li], [&] {
        std::array<std::int64_t, 3> lo{}, hi{};
        for (std::size_t k = 0; k < 3; ++k) {
          lo[k] = b[k] * kBrick - 1;
          hi[k] = std::min((b[k] + 1) * kBrick, cells[k]) + 1;
        }
        IntervalEvaluator& ev = ievs.local();
        ev.set_tape(tape);
        (void)ev.eval(Box3(lat.point(lo[0], lo[1], lo[2]), lat.point(hi[0], hi[1], hi[2])));  // (records the choices)
        near_tapes[li] = ev.simplify();
      });
      return near_tapes[li];
    };
    if (s.features) features.tape_near = &near_tape;
    // The feature options of block `li`: its own simplified tape for the
    // field evaluations well inside it.
    const auto block_features = [&](std::size_t li) {
      detail::FeatureOptions f = features;
      f.local_tape = &order[li].tape;
      for (std::size_t k = 0; k < 3; ++k) {
        f.local_lo[k] = order[li].brick[k] * kBrick;
        f.local_hi[k] = std::min(f.local_lo[k] + kBrick, cells[k]);
      }
      return f;
    };
    tbb::enumerable_thread_specific<Worker> workers;
    std::atomic<std::size_t> corner_evals{0}, planar_bricks{0};
    // Planarity tolerance of the adaptive mode's planar bricks (0: off): far
    // below the cell and the error bound.
    const double planar_tol = s.max_error > 0.0 ? std::min(1e-9 * h, 0.1 * s.max_error) : 0.0;
    const std::size_t chunk = std::max<std::size_t>(64, order.size() / 50 + 1);
    for (std::size_t begin = 0; begin < order.size(); begin += chunk) {
      const std::size_t end = std::min(order.size(), begin + chunk);
      tbb::parallel_for(tbb::blocked_range<std::size_t>(begin, end, 1), [&](const auto& r) {
        Worker& w = workers.local();
        for (std::size_t li = r.begin(); li < r.end(); ++li) {
          if (progress.cancelled()) return;
          const Leaf& leaf = order[li];
          if (!w.point) {
            w.point = std::make_unique<PointEvaluator>(leaf.tape);
            w.gradient = std::make_unique<GradientEvaluator>(leaf.tape);
          } else {
            w.point->set_tape(leaf.tape);
            w.gradient->set_tape(leaf.tape);
          }
          std::array<std::int64_t, 3> base{};
          int dims[3];
          for (int k = 0; k < 3; ++k) {
            base[static_cast<std::size_t>(k)] = leaf.brick[static_cast<std::size_t>(k)] * kBrick;
            dims[k] = static_cast<int>(std::min<std::int64_t>(kBrick, cells[static_cast<std::size_t>(k)] -
                                                                          base[static_cast<std::size_t>(k)])) + 1;
          }
          BlockMesh& bm = blocks[li];
          // A planar brick's last step (its normals are the plane's).
          const auto planar_done = [&] {
            if (s.normals || s.features) set_normals(bm, *w.gradient);
            planar_bricks.fetch_add(1, std::memory_order_relaxed);
          };
          // Adaptive mode: a brick whose field has the sign of an affine
          // function holds a piece of a plane, built straight from it (see
          // planar.cpp).
          if (planar_tol > 0.0) {
            vec3 g;
            double c;
            const Box3 brick_box(lat.point(base[0], base[1], base[2]),
                                 lat.point(base[0] + dims[0] - 1, base[1] + dims[1] - 1, base[2] + dims[2] - 1));
            if (detail::planar_field(leaf.tape, brick_box, g, c) &&
                detail::plane_block(lat, base, {dims[0], dims[1], dims[2]}, g, c, s.max_cell, bm)) {
              planar_done();
              continue;
            }
          }
          const std::size_t nc = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
          w.xs.resize(nc);
          w.ys.resize(nc);
          w.zs.resize(nc);
          w.values.resize(nc);
          std::size_t q = 0;
          for (int k = 0; k < dims[2]; ++k)
            for (int j = 0; j < dims[1]; ++j)
              for (int i = 0; i < dims[0]; ++i, ++q) {
                w.xs[q] = lat.coord(0, base[0] + i);
                w.ys[q] = lat.coord(1, base[1] + j);
                w.zs[q] = lat.coord(2, base[2] + k);
              }
          w.point->eval(w.xs.data(), w.ys.data(), w.zs.data(), w.values.data(), nc);
          corner_evals.fetch_add(nc, std::memory_order_relaxed);
          detail::mesh_block(lat, base, dims[0], dims[1], dims[2], w.values.data(), w.scratch, bm, w.point.get());
          if (s.polish) polish(bm, *w.point, w);
          finish_positions(bm);
          // Loops of one cell whose fans could meet get centre vertices
          // instead (see center_crossing_loops), polished in turn.
          if (const std::size_t before = bm.verts.size(); detail::center_crossing_loops(bm, h) > 0) {
            if (s.polish) polish(bm, *w.point, w, before);
            finish_positions(bm);
          }
          // Adaptive mode: a brick whose surface is a plane keeps only the
          // polygon's vertices on its faces (see planar.cpp).
          if (planar_tol > 0.0 && detail::planar_candidate(bm, planar_tol)) {
            detail::triangulate_block(bm, lat, nullptr);
            std::array<std::int64_t, 3> hi{};
            for (int k = 0; k < 3; ++k)
              hi[static_cast<std::size_t>(k)] = base[static_cast<std::size_t>(k)] + dims[k] - 1;
            if (detail::reduce_planar_block(bm, base, hi, s.max_cell)) {
              planar_done();
              continue;
            }
            // Not one flat disc after all: the normal path (the plain
            // triangulation is redone, with features if asked for).
          }
          if (s.normals || s.features) {
            set_normals(bm, *w.gradient);
          }
          const detail::FeatureOptions local = block_features(li);
          detail::triangulate_block(bm, lat, s.features ? &local : nullptr);
          if (!s.features) detail::compact_block(bm);  // crossings and loops are kept only for feature re-runs
        }
      });
      progress.update(static_cast<double>(end) / static_cast<double>(order.size()));
    }
    progress.check();
    st.corner_evaluations = corner_evals;
    st.planar_bricks = planar_bricks;
    for (const auto& b : blocks) st.surface_cells += b.surface_cells;
    st.time_cells = seconds_since(t_cells);

    // 3. Merge: sort every (key, sequence) pair; equal keys are the same
    // vertex seen from neighbouring bricks. Vertex order = key order, so the
    // result does not depend on the number of threads.
    progress.phase("merge", 0.9, 1.0);
    const auto t_merge = Clock::now();
    std::vector<std::uint8_t> flags;
    std::vector<std::uint64_t> keys, disabled;
    // Pieces of parts thinner than a cell, left out of the merged mesh.
    const detail::ComponentFilter fragments = [&](const std::vector<std::uint64_t>& k,
                                                  const std::vector<std::uint32_t>& c, std::size_t n) {
      return detail::fragment_components(k, c, n, lat, tape, &st.fragments_removed);
    };
    // The feature rounds; without `check` only the first (no intersection
    // test): with max_error the coarse result is checked anyway, and the
    // checked rounds run only if that check has to fall back to this mesh.
    const auto merge_rounds = [&](bool check) {
      for (int round = 0;; ++round) {
        if (round > 0) {
          features.disabled = &disabled;
          tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t b) {
            if (blocks[b].planar) return;
            const detail::FeatureOptions local = block_features(b);
            detail::triangulate_block(blocks[b], lat, &local);
          });
        }
        mesh = detail::merge_blocks(blocks, s.normals || s.features, s.features ? &flags : nullptr,
                                    s.features || s.max_error > 0.0 ? &keys : nullptr, nullptr,
                                    s.remove_fragments ? &fragments : nullptr);
        if (!s.features) break;
        detail::flip_feature_edges(mesh, flags);
        st.feature_gap_vertices = detail::close_feature_gaps(mesh, flags, keys, lat, features);
        if (st.feature_gap_vertices > 0) detail::flip_feature_edges(mesh, flags);  // links to the new fans
        if (!check) break;
        // The guarantee: features never make the mesh self-intersect. Loops
        // whose feature vertex takes part in an intersection are triangulated
        // plainly in the next round.
        const auto pairs = detail::feature_intersections(mesh, flags, h);
        if (round == 4) {
          // Still intersecting after four rounds (not seen in the tests): plain
          // marching cubes, which never self-intersects, without features.
          if (!pairs.empty()) {
            tbb::parallel_for(std::size_t(0), blocks.size(),
                              [&](std::size_t b) {
                                if (!blocks[b].planar) detail::triangulate_block(blocks[b], lat, nullptr);
                              });
            mesh = detail::merge_blocks(blocks, true, &flags, &keys, nullptr, s.remove_fragments ? &fragments : nullptr);
            st.feature_gap_vertices = 0;
          }
          st.feature_rounds = round + 1;
          break;
        }
        const std::size_t before = disabled.size();
        for (const auto& pr : pairs)
          for (index_t t : pr)
            for (index_t v : mesh.triangles[t])
              if (flags[v]) disabled.push_back(keys[v]);
        std::sort(disabled.begin(), disabled.end());
        disabled.erase(std::unique(disabled.begin(), disabled.end()), disabled.end());
        st.feature_rounds = round + 1;
        if (disabled.size() == before) break;
      }
    };
    const bool checked_rounds = !s.features || !(s.max_error > 0.0);
    const auto feature_rounds = [&](bool check) {
      merge_rounds(check);
      st.feature_vertices = 0;
      for (auto f : flags) st.feature_vertices += f;
      if (!s.normals) detail::release(mesh.normals);  // the feature mode needed them
    };
    feature_rounds(checked_rounds);
    // Clipped: some vertex lies on a plane of the bounds.
    const double eps = 1e-7 * h;
    for (const vec3& p : mesh.positions) {
      for (int k = 0; k < 3 && !st.clipped; ++k)
        st.clipped = std::fabs(p[k] - region.min[k]) <= eps || std::fabs(p[k] - region.max[k]) <= eps;
      if (st.clipped) break;
    }
    st.time_merge = seconds_since(t_merge);
    if (s.max_error > 0.0 && !mesh.triangles.empty()) {
      const auto t_coarsen = Clock::now();
      progress.phase("coarsen", 0.9, 1.0);
      detail::CoarsenOptions co;
      co.max_error = s.max_error;
      co.max_edge = s.max_cell;
      co.cos_feature = std::cos(s.feature_angle);
      co.cell = h;
      detail::CoarsenStats cs;
      // (The fine mesh's count: planar bricks were reduced in step 2.)
      const auto fine_count = [&] {
        std::size_t n = mesh.triangles.size();
        for (const auto& b : blocks)
          if (b.planar) n += b.fine_triangles - b.tris.size();
        return n;
      };
      st.triangles_before_coarsening = fine_count();
      // Flat bricks first (cheap, on whole bricks), then collapses on what
      // is left; the fine mesh is the fallback of the self-intersection check.
      detail::FlattenOptions fo;
      fo.max_error = s.max_error;
      fo.max_edge = s.max_cell;
      fo.brick = kBrick;
      fo.bricks = bricks;
      std::vector<std::int64_t> planar_ids;  // (in order: `order` is sorted)
      for (std::size_t li = 0; li < blocks.size(); ++li)
        if (blocks[li].planar) planar_ids.push_back(order[li].order);
      fo.planar = &planar_ids;
      if (s.features) {
        fo.flags = &flags;
        fo.cos_sharp = std::cos(s.feature_angle);
        fo.tape_near = features.tape_near;
      }
      const auto tape_of = [&](std::int64_t id) -> const Tape* {
        auto it = std::lower_bound(order.begin(), order.end(), id,
                                   [](const Leaf& l, std::int64_t v) { return l.order < v; });
        return it != order.end() && it->order == id ? &it->tape : &tape;
      };
      detail::FlattenStats fs;
      // Flat nodes, then planar regions re-triangulated whole (box faces:
      // no error test needed, see merge_planar_regions).
      detail::Carried carried;  // the fine vertices each flattened triangle answers for
      const auto flatten = [&] {
        Mesh f = detail::flatten_bricks(mesh, keys, lat, fo, tape_of, progress, &fs, &carried);
        st.flat_nodes = fs.flat;
        st.flatten_rounds = fs.rounds;
        f = detail::merge_planar_regions(f, s.max_cell, &st.planar_regions, &carried);
        st.triangles_after_flattening = f.triangles.size();
        return f;
      };
      Mesh flat = flatten();
      st.time_flatten = seconds_since(t_coarsen);
      bool fell_back = false;
      Mesh coarse = detail::coarsen_checked(flat, tape, co, h, progress, &cs, &mesh, &fell_back, &carried);
      if (fell_back && !checked_rounds) {
        // The fine mesh is the answer now: make sure of it (the feature
        // rounds with their intersection test), then coarsen that.
        feature_rounds(true);
        st.triangles_before_coarsening = fine_count();
        flat = flatten();
        coarse = detail::coarsen_checked(flat, tape, co, h, progress, &cs, &mesh, nullptr, &carried);
      }
      mesh = std::move(coarse);
      st.collapses = cs.collapses;
      if (s.normals) {
        GradientEvaluator ge(tape);
        mesh.normals.resize(mesh.positions.size());
        ge.eval(mesh.positions, {}, mesh.normals);
        for (auto& nrm : mesh.normals) {
          const double l = glm::length(nrm);
          nrm = l > 0.0 && std::isfinite(l) ? nrm / l : vec3(0.0, 0.0, 1.0);
        }
      }
      st.time_coarsen = seconds_since(t_coarsen);
    }
    features.tape_near = nullptr;  // (near_tape is this scope's)
  });
  progress.finish();
  st.time_total = seconds_since(t_start);
  if (stats_out) *stats_out = st;
  return mesh;
}

}  // namespace geom
