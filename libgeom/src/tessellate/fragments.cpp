// Pieces of one body that marching cubes cut apart (see remove_fragments in
// brick_impl.hpp).
#include <algorithm>
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <geom/implicit/tape.hpp>

#include "brick_impl.hpp"

namespace geom::detail {

namespace {

constexpr int kSub = 8;         // fine samples per cell
constexpr int kMaxSub = 16;     // and again at up to this many where they join nothing
constexpr int kMaxExtent = 4;   // candidates span at most this many cells per axis
constexpr std::int32_t kNone = -1;

struct Component {
  std::size_t size = 0;  // its vertices (the size that picks the piece kept)
  std::array<std::int64_t, 3> lo{INT64_MAX, INT64_MAX, INT64_MAX}, hi{INT64_MIN, INT64_MIN, INT64_MIN};
};

// Per-thread evaluators of the fine windows.
struct WindowEval {
  std::optional<IntervalEvaluator> interval;
  std::optional<PointEvaluator> point;
  std::vector<double> xs, ys, zs, f, buffer;
  std::vector<std::uint8_t> mark, near;
};

}  // namespace

std::vector<char> fragment_components(const std::vector<std::uint64_t>& keys, const std::vector<std::uint32_t>& comp_ids,
                                      std::size_t nc, const Lattice& lat, const Tape& tape, std::size_t* removed) {
  if (removed) *removed = 0;
  const std::size_t nv = keys.size();
  if (comp_ids.size() != nv || nc < 2) return {};
  // Per component: vertices; lattice boxes only where the count allows a
  // small component (a box of kMaxExtent cells has fewer lattice edges, and
  // at most four vertices inside each cell).
  std::vector<std::size_t> count(nc, 0);
  {
    std::unique_ptr<std::atomic<std::uint32_t>[]> n(new std::atomic<std::uint32_t>[nc]);
    for (std::size_t c = 0; c < nc; ++c) n[c].store(0, std::memory_order_relaxed);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nv, 65536), [&](const auto& r) {
      for (std::size_t v = r.begin(); v < r.end(); ++v) n[comp_ids[v]].fetch_add(1, std::memory_order_relaxed);
    });
    for (std::size_t c = 0; c < nc; ++c) count[c] = n[c].load(std::memory_order_relaxed);
  }
  constexpr std::size_t kMaxVertices =
      3 * (kMaxExtent + 1) * (kMaxExtent + 1) * kMaxExtent + 4 * kMaxExtent * kMaxExtent * kMaxExtent;
  std::vector<Component> comps(nc);
  for (std::size_t c = 0; c < nc; ++c) comps[c].size = count[c];  // vertices: the size that decides
  for (std::uint32_t v : parallel_filter(nv, [&](std::size_t v) { return count[comp_ids[v]] <= kMaxVertices; })) {
    Component& c = comps[comp_ids[v]];
    const KeyEdge e = decode_key(keys[v]);
    if (e.axis >= 3) continue;  // centre, feature or gap vertex: inside a cell the edges bound
    for (std::size_t k = 0; k < 3; ++k) {
      c.lo[k] = std::min<std::int64_t>(c.lo[k], e.c[k]);
      c.hi[k] = std::max<std::int64_t>(c.hi[k], e.c[k] + (e.axis == k ? 1 : 0));
    }
  }
  // 2. Candidates: small.
  std::vector<std::uint32_t> cand;
  for (std::size_t c = 0; c < nc; ++c) {
    const Component& k = comps[c];
    if (k.lo[0] > k.hi[0]) continue;
    bool small = true;
    for (std::size_t a = 0; a < 3; ++a) small = small && k.hi[a] - k.lo[a] <= kMaxExtent;
    if (small) cand.push_back(static_cast<std::uint32_t>(c));
  }
  if (cand.empty()) return {};
  std::vector<std::int32_t> cand_index(nc, kNone);
  for (std::size_t i = 0; i < cand.size(); ++i) cand_index[cand[i]] = static_cast<std::int32_t>(i);
  std::vector<std::vector<std::uint32_t>> cand_verts(cand.size());
  for (std::uint32_t v : parallel_filter(nv, [&](std::size_t v) { return cand_index[comp_ids[v]] != kNone; }))
    cand_verts[static_cast<std::size_t>(cand_index[comp_ids[v]])].push_back(v);
  // Vertex on a lattice edge, by binary search of the keys (merge_blocks
  // lists the vertices in key order).
  const auto sorted_end = keys.end();
  const auto vertex_on = [&](std::int64_t i, std::int64_t j, std::int64_t k, unsigned axis) -> std::int32_t {
    if (i < 0 || j < 0 || k < 0) return kNone;
    const std::uint64_t key = edge_key(static_cast<std::uint64_t>(i), static_cast<std::uint64_t>(j),
                                       static_cast<std::uint64_t>(k), axis);
    const auto it = std::lower_bound(keys.begin(), sorted_end, key);
    return it != sorted_end && *it == key ? static_cast<std::int32_t>(it - keys.begin()) : kNone;
  };
  // fn(component) for each crossing on the six lattice edges at corner g;
  // stops when fn returns false.
  const auto crossings_at = [&](const std::int64_t g[3], auto&& fn) {
    for (unsigned a = 0; a < 3; ++a)
      for (int back = 0; back < 2; ++back) {
        const std::int32_t v = vertex_on(g[0] - (back && a == 0), g[1] - (back && a == 1), g[2] - (back && a == 2), a);
        if (v != kNone && !fn(static_cast<std::int32_t>(comp_ids[static_cast<std::size_t>(v)]))) return;
      }
  };

  // 3. Per candidate: the other components bounding its inside region
  // (`mates`: a hollow body's cavity, say), whether that region stays
  // within the window (`bounded`), and the components of other regions the
  // true solid joins it to (`joined`: the small ones met before the first
  // large one, and that one).
  struct Probe {
    bool bounded = false;
    bool shallow = false;  // all its crossings within a quarter cell of its corners
    std::vector<std::int32_t> mates, joined;
  };
  std::vector<Probe> result(cand.size());
  tbb::enumerable_thread_specific<WindowEval> evals;
  // Returns false when the candidate's own inside corners leave the window
  // (it is no small body).
  const auto probe = [&](std::size_t ci, const int sub) {
    WindowEval& w = evals.local();
    const Component& C = comps[cand[ci]];
    // Window: the candidate's lattice box and one cell around it, sampled
    // `sub` times per cell, evaluated lazily (the floods below visit thin
    // regions: a small part of the window).
    std::array<std::int64_t, 3> lo{}, n{};
    for (std::size_t a = 0; a < 3; ++a) {
      lo[a] = C.lo[a] - 1;
      n[a] = (C.hi[a] + 1 - lo[a]) * sub + 1;
    }
    const std::size_t total = static_cast<std::size_t>(n[0] * n[1] * n[2]);
    const std::int64_t unit[3] = {1, n[0], n[0] * n[1]};
    const auto coord = [&](int a, std::int64_t fine) {
      const std::int64_t cell = lo[static_cast<std::size_t>(a)] + fine / sub;
      const std::int64_t r = fine % sub;
      const double c0 = lat.coord(a, cell);
      return r == 0 ? c0 : c0 + (static_cast<double>(r) / sub) * lat.h[a];
    };
    const auto split = [&](std::size_t fi, std::int64_t at[3]) {
      const auto f = static_cast<std::int64_t>(fi);
      at[0] = f % n[0];
      at[1] = (f / n[0]) % n[1];
      at[2] = f / (n[0] * n[1]);
    };
    if (!w.interval) w.interval.emplace(tape);
    else w.interval->set_tape(tape);
    (void)w.interval->eval(Box3(vec3(coord(0, 0), coord(1, 0), coord(2, 0)),
                                vec3(coord(0, n[0] - 1), coord(1, n[1] - 1), coord(2, n[2] - 1))));
    Tape window_tape = w.interval->simplify();
    if (!w.point) w.point.emplace(std::move(window_tape));
    else w.point->set_tape(std::move(window_tape));
    w.f.resize(total);
    w.mark.assign(total, 0);  // bit 0: evaluated, bit 1: queued, bit 2: own lattice point, bit 3: flooded
    // Evaluate the listed samples not yet evaluated, in one batch.
    const auto evaluate = [&](std::vector<std::uint32_t>& idx) {
      w.xs.clear();
      w.ys.clear();
      w.zs.clear();
      std::size_t m = 0;
      for (std::uint32_t fi : idx) {
        if (w.mark[fi] & 1u) continue;
        w.mark[fi] |= 1u;
        idx[m++] = fi;
        std::int64_t at[3];
        split(fi, at);
        w.xs.push_back(coord(0, at[0]));
        w.ys.push_back(coord(1, at[1]));
        w.zs.push_back(coord(2, at[2]));
      }
      idx.resize(m);
      std::vector<double>& out = w.buffer;
      out.resize(m);
      if (m > 0) w.point->eval(w.xs.data(), w.ys.data(), w.zs.data(), out.data(), m);
      for (std::size_t q = 0; q < m; ++q) w.f[idx[q]] = out[q];
    };
    const auto fine_of = [&](const std::array<std::int64_t, 3>& g, std::size_t& out) {
      std::int64_t f[3];
      for (std::size_t a = 0; a < 3; ++a) {
        f[a] = (g[a] - lo[a]) * sub;
        if (f[a] < 0 || f[a] >= n[a]) return false;
      }
      out = static_cast<std::size_t>(f[0] * unit[0] + f[1] * unit[1] + f[2] * unit[2]);
      return true;
    };
    // Flood in waves (each wave's new samples evaluated in one batch) from
    // `front`, moving `stride` samples at a time through samples < 0 not yet
    // marked with `bit`. visit(fi) is called on each newly reached sample and
    // returns false to stop; false too when a sample on the window's edge
    // would be left behind and `edge_stops`.
    std::vector<std::uint32_t> front, next, need;
    const auto flood = [&](std::int64_t stride, std::uint8_t bit, bool edge_stops, auto&& visit) {
      while (!front.empty()) {
        need.clear();
        for (int pass = 0; pass < 2; ++pass) {
          next.clear();
          for (std::uint32_t fi : front) {
            std::int64_t at[3];
            split(fi, at);
            for (int a = 0; a < 3; ++a)
              for (int sgn = -1; sgn <= 1; sgn += 2) {
                const std::int64_t to = at[a] + sgn * stride;
                if (to < 0 || to >= n[static_cast<std::size_t>(a)]) {
                  if (edge_stops) return false;
                  continue;
                }
                const auto nf = static_cast<std::uint32_t>(static_cast<std::int64_t>(fi) + sgn * stride * unit[a]);
                if (pass == 0) {
                  if (!(w.mark[nf] & 1u) && !(w.mark[nf] & 2u)) {
                    w.mark[nf] |= 2u;
                    need.push_back(nf);
                  }
                } else if ((w.mark[nf] & bit) == 0 && w.f[nf] < 0.0) {
                  w.mark[nf] |= bit;
                  next.push_back(nf);
                  if (!visit(nf)) return false;
                }
              }
          }
          if (pass == 0) {
            evaluate(need);
            for (std::uint32_t fi : need) w.mark[fi] &= static_cast<std::uint8_t>(~2u);
          }
        }
        front.swap(next);
      }
      return true;
    };
    // The candidate's own inside lattice points: the inside ends of its
    // vertices' edges and (through edges without a crossing) the inside
    // lattice points they reach; leaving the window means the candidate is
    // not a small body (a cavity in a large one, say).
    need.clear();
    for (std::uint32_t v : cand_verts[ci]) {
      const KeyEdge e = decode_key(keys[v]);
      if (e.axis >= 3) continue;  // inside a cell: its loop's crossings are listed too
      for (int end = 0; end < 2; ++end) {
        std::array<std::int64_t, 3> g{e.c[0], e.c[1], e.c[2]};
        g[e.axis] += end;
        std::size_t fi;
        if (!fine_of(g, fi)) return false;
        need.push_back(static_cast<std::uint32_t>(fi));
      }
    }
    std::vector<std::uint32_t> seeds = need;
    evaluate(need);
    front.clear();
    for (std::uint32_t fi : seeds)
      if (w.f[fi] < 0.0 && !(w.mark[fi] & 4u)) {
        w.mark[fi] |= 4u;
        front.push_back(fi);
      }
    std::vector<std::uint32_t> own = front;
    const bool bounded = flood(sub, 4u, true, [&](std::uint32_t fi) {
      own.push_back(fi);
      return true;
    });
    // Components with a crossing on an edge of an own lattice point bound
    // the same region.
    Probe& res = result[ci];
    std::vector<std::int32_t>& mates = res.mates;
    for (std::uint32_t fi : own) {
      std::int64_t at[3];
      split(fi, at);
      const std::int64_t g[3] = {lo[0] + at[0] / sub, lo[1] + at[1] / sub, lo[2] + at[2] / sub};
      crossings_at(g, [&](std::int32_t o) {
        if (o != static_cast<std::int32_t>(cand[ci])) mates.push_back(o);
        return true;
      });
    }
    std::sort(mates.begin(), mates.end());
    mates.erase(std::unique(mates.begin(), mates.end()), mates.end());
    // A body with an inside corner whose six neighbours are inside too is
    // about two cells thick there: not a piece of a thin part. It counts as
    // large (its region is never removed; pieces joined to it are).
    // Shallow: every crossing within a quarter cell of its inside corner
    // (by linear interpolation), a sliver that 1/8-cell samples may miss
    // (only those get the finer retry).
    bool thin = bounded;
    res.shallow = true;
    for (std::size_t q = 0; q < own.size() && thin; ++q) {
      std::int64_t at[3];
      split(own[q], at);
      int inside = 0;
      const double fp = w.f[own[q]];
      for (int a = 0; a < 3; ++a)
        for (int sgn = -1; sgn <= 1; sgn += 2) {
          const std::int64_t to = at[a] + sgn * sub;
          if (to < 0 || to >= n[static_cast<std::size_t>(a)]) continue;
          const auto nf = static_cast<std::size_t>(static_cast<std::int64_t>(own[q]) + sgn * sub * unit[a]);
          if (!(w.mark[nf] & 1u)) continue;
          if (w.f[nf] < 0.0) ++inside;
          else if (!(fp / (fp - w.f[nf]) < 0.25)) res.shallow = false;
        }
      thin = inside < 6;
    }
    res.bounded = thin;
    if (!thin) return false;
    // No other component in the window: nothing to join (and no flood
    // through the inside of a small body alone).
    // Another region close by: a component (not a mate) with a crossing in a
    // cell next to one of the candidate's own (surfaces within about a
    // cell). Otherwise nothing is joined, and no flood runs.
    const std::int64_t cells[3] = {C.hi[0] + 2 - lo[0], C.hi[1] + 2 - lo[1], C.hi[2] + 2 - lo[2]};
    std::vector<std::uint8_t>& near = w.near;
    near.assign(static_cast<std::size_t>(cells[0] * cells[1] * cells[2]), 0);
    // Calls fn(cell index) for the cells of the window around lattice edge
    // (i, j, k, a), grown by `grow` cells.
    const auto around_edge = [&](std::int64_t i, std::int64_t j, std::int64_t k, unsigned a, int grow, auto&& fn) {
      const unsigned b = (a + 1) % 3, c = (a + 2) % 3;
      for (int da = -grow; da <= grow; ++da)
        for (int db = -1 - grow; db <= grow; ++db)
          for (int dc = -1 - grow; dc <= grow; ++dc) {
            std::int64_t g[3] = {i, j, k};
            g[a] += da;
            g[b] += db;
            g[c] += dc;
            bool in = true;
            for (int x = 0; x < 3; ++x)
              in = in && g[x] >= lo[static_cast<std::size_t>(x)] && g[x] - lo[static_cast<std::size_t>(x)] < cells[x];
            if (in) fn(static_cast<std::size_t>(((g[2] - lo[2]) * cells[1] + (g[1] - lo[1])) * cells[0] + (g[0] - lo[0])));
          }
    };
    for (std::uint32_t v : cand_verts[ci]) {
      const KeyEdge e = decode_key(keys[v]);
      if (e.axis < 3) around_edge(e.c[0], e.c[1], e.c[2], e.axis, 1, [&](std::size_t q) { near[q] = 1; });
    }
    bool other = false;
    for (std::int64_t k = lo[2]; k <= C.hi[2] + 1 && !other; ++k)
      for (std::int64_t j = lo[1]; j <= C.hi[1] + 1 && !other; ++j)
        for (std::int64_t i = lo[0]; i <= C.hi[0] + 1 && !other; ++i)
          for (unsigned a = 0; a < 3 && !other; ++a) {
            const std::int32_t v = vertex_on(i, j, k, a);
            if (v == kNone) continue;
            const auto o = static_cast<std::int32_t>(comp_ids[static_cast<std::size_t>(v)]);
            if (o == static_cast<std::int32_t>(cand[ci]) || std::binary_search(mates.begin(), mates.end(), o)) continue;
            around_edge(i, j, k, a, 0, [&](std::size_t q) { other = other || near[q] != 0; });
          }
    if (!other) return false;
    // The fine flood from the own points through samples inside; the first
    // lattice point it reaches that is not the candidate's own belongs to
    // another body: its owner is the component of a vertex on one of its
    // edges, or (a point with no crossing around it) of one that the inside
    // lattice points from it reach.
    for (std::uint32_t fi : own) w.mark[fi] |= 8u;
    front = own;
    const auto owner_at = [&](std::uint32_t start) {
      std::vector<std::uint32_t> todo{start}, seen{start};
      while (!todo.empty()) {
        const std::uint32_t fi = todo.back();
        todo.pop_back();
        std::int64_t at[3];
        split(fi, at);
        const std::int64_t g[3] = {lo[0] + at[0] / sub, lo[1] + at[1] / sub, lo[2] + at[2] / sub};
        std::int32_t owner = kNone;
        crossings_at(g, [&](std::int32_t o) {
          owner = o;
          return false;
        });
        if (owner != kNone) return owner;
        std::vector<std::uint32_t> nb;
        for (int a = 0; a < 3; ++a)
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            const std::int64_t to = at[a] + sgn * sub;
            if (to < 0 || to >= n[static_cast<std::size_t>(a)]) continue;
            const auto nf = static_cast<std::uint32_t>(static_cast<std::int64_t>(fi) + sgn * sub * unit[a]);
            if (std::find(seen.begin(), seen.end(), nf) == seen.end()) nb.push_back(nf);
          }
        evaluate(nb);  // (already evaluated ones are dropped from nb)
        for (int a = 0; a < 3; ++a)
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            const std::int64_t to = at[a] + sgn * sub;
            if (to < 0 || to >= n[static_cast<std::size_t>(a)]) continue;
            const auto nf = static_cast<std::uint32_t>(static_cast<std::int64_t>(fi) + sgn * sub * unit[a]);
            if (w.f[nf] < 0.0 && std::find(seen.begin(), seen.end(), nf) == seen.end()) {
              seen.push_back(nf);
              todo.push_back(nf);
            }
          }
      }
      return kNone;
    };
    flood(1, 8u, false, [&](std::uint32_t fi) {
      std::int64_t at[3];
      split(fi, at);
      if (at[0] % sub != 0 || at[1] % sub != 0 || at[2] % sub != 0 || (w.mark[fi] & 4u)) return true;
      const std::int32_t o = owner_at(fi);
      if (o == kNone || o == static_cast<std::int32_t>(cand[ci]) ||
          std::binary_search(mates.begin(), mates.end(), o))
        return true;
      res.joined.push_back(o);
      return cand_index[static_cast<std::size_t>(o)] != kNone;  // a large owner settles it
    });
    std::sort(res.joined.begin(), res.joined.end());
    res.joined.erase(std::unique(res.joined.begin(), res.joined.end()), res.joined.end());
    return true;
  };
  tbb::parallel_for(std::size_t(0), cand.size(), [&](std::size_t ci) {
    // Finer samples only for shallow candidates the first ones did not join.
    for (int sub = kSub; sub <= kMaxSub; sub *= 2) {
      result[ci] = {};
      if (!probe(ci, sub) || !result[ci].joined.empty() || !result[ci].shallow) break;
    }
  });

  // 4. Regions: components bounding one inside region. A region is
  // bounded when one of its candidates saw all of it within its window and
  // it has no large component. Bodies: regions the true solid joins. A body
  // with an unbounded region loses its bounded ones; one of bounded regions
  // only keeps its largest (most vertices, then the first).
  UnionFind regions(nc);
  for (std::size_t ci = 0; ci < cand.size(); ++ci)
    for (std::int32_t o : result[ci].mates) regions.unite(cand[ci], static_cast<std::uint32_t>(o));
  std::vector<char> bounded(nc, 0), large(nc, 0);
  std::vector<std::size_t> region_size(nc, 0);
  for (std::uint32_t c = 0; c < nc; ++c) {
    const std::uint32_t r = regions.find(c);
    region_size[r] += comps[c].size;
    if (cand_index[c] == kNone) large[r] = 1;
  }
  for (std::size_t ci = 0; ci < cand.size(); ++ci)
    if (result[ci].bounded) bounded[regions.find(cand[ci])] = 1;
  for (std::uint32_t r = 0; r < nc; ++r) bounded[r] = bounded[r] && !large[r];
  UnionFind bodies(nc);
  for (std::size_t ci = 0; ci < cand.size(); ++ci)
    for (std::int32_t o : result[ci].joined)
      bodies.unite(regions.find(cand[ci]), regions.find(static_cast<std::uint32_t>(o)));
  std::vector<char> open_body(nc, 0);
  std::vector<std::uint32_t> keep_of(nc, UINT32_MAX);  // per body: its largest bounded region
  for (std::uint32_t c = 0; c < nc; ++c) {
    if (regions.find(c) != c) continue;  // regions by their root
    const std::uint32_t b = bodies.find(c);
    if (!bounded[c]) {
      open_body[b] = 1;
    } else if (keep_of[b] == UINT32_MAX || region_size[c] > region_size[keep_of[b]]) {
      keep_of[b] = c;
    }
  }
  std::vector<char> drop(nc, 0);
  std::size_t dropped = 0;
  for (std::uint32_t c = 0; c < nc; ++c) {
    const std::uint32_t r = regions.find(c), b = bodies.find(r);
    if (bounded[r] && (open_body[b] || keep_of[b] != r)) {
      drop[c] = 1;
      ++dropped;
    }
  }
  if (removed) *removed = dropped;
  return drop;
}

}  // namespace geom::detail
