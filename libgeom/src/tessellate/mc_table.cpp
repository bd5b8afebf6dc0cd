// Generation of the marching-cubes loop table (see mc_impl.hpp).
#include <array>
#include <vector>

#include <geom/core/error.hpp>

#include "mc_impl.hpp"

namespace geom::detail {

namespace {

int edge_between(int c0, int c1) {
  for (int e = 0; e < 12; ++e) {
    const auto& ec = kEdgeCorners[static_cast<std::size_t>(e)];
    if ((ec[0] == c0 && ec[1] == c1) || (ec[0] == c1 && ec[1] == c0)) return e;
  }
  return -1;
}

CellLoops build(unsigned config, unsigned connected) {
  const auto inside = [config](int c) { return ((config >> c) & 1u) != 0; };
  std::array<int, 12> next;
  next.fill(-1);
  for (int f = 0; f < 6; ++f) {
    const auto& q = kFaceCorners[static_cast<std::size_t>(f)];
    bool in[4];
    int count = 0;
    for (int k = 0; k < 4; ++k) in[k] = inside(q[static_cast<std::size_t>(k)]);
    for (int k = 0; k < 4; ++k) count += in[k] != in[(k + 1) % 4];
    const auto edge = [&](int k) {  // edge from q[k] to q[k+1]
      return edge_between(q[static_cast<std::size_t>(k % 4)], q[static_cast<std::size_t>((k + 1) % 4)]);
    };
    if (count == 2) {
      int entry = -1, exit = -1;
      for (int k = 0; k < 4; ++k) {
        if (!in[k] && in[(k + 1) % 4]) entry = edge(k);
        if (in[k] && !in[(k + 1) % 4]) exit = edge(k);
      }
      next[static_cast<std::size_t>(entry)] = exit;
    } else if (count == 4) {
      const bool joined = (connected >> f) & 1u;
      for (int k = 0; k < 4; ++k) {
        if (!joined && in[k]) {
          // Separate inside corner q[k]: enter on (q[k-1], q[k]), leave on (q[k], q[k+1]).
          next[static_cast<std::size_t>(edge(k + 3))] = edge(k);
        } else if (joined && !in[k]) {
          // Separate outside corner q[k]: the negative region is entered on
          // (q[k], q[k+1]) and left on (q[k-1], q[k]).
          next[static_cast<std::size_t>(edge(k))] = edge(k + 3);
        }
      }
    }
  }
  CellLoops out;
  std::array<bool, 12> used{};
  int pos = 0;
  for (int start = 0; start < 12; ++start) {
    if (next[static_cast<std::size_t>(start)] < 0 || used[static_cast<std::size_t>(start)]) continue;
    int e = start, len = 0;
    do {
      LIBGEOM_ASSERT(e >= 0 && !used[static_cast<std::size_t>(e)], "marching cubes: broken loop");
      used[static_cast<std::size_t>(e)] = true;
      out.edges[pos++] = static_cast<std::uint8_t>(e);
      ++len;
      e = next[static_cast<std::size_t>(e)];
    } while (e != start);
    // Valid fan apexes: no diagonal between vertices on a common face.
    const int first = pos - len;
    std::uint16_t ok = 0;
    for (int a = 0; a < len; ++a) {
      bool good = true;
      for (int j = 0; j < len && good; ++j) {
        if (j == a || j == (a + 1) % len || (j + 1) % len == a) continue;
        good = (edge_faces(out.edges[first + a]) & edge_faces(out.edges[first + j])) == 0;
      }
      if (good) ok = static_cast<std::uint16_t>(ok | (1u << a));
    }
    std::uint8_t apex = kCenterApex;
    for (int a = 0; a < len; ++a)
      if ((ok >> a) & 1u) {
        apex = static_cast<std::uint8_t>(a);
        break;
      }
    out.apex[out.num_loops] = apex;
    out.apex_ok[out.num_loops] = ok;
    out.length[out.num_loops++] = static_cast<std::uint8_t>(len);
  }
  return out;
}

struct Table {
  std::vector<CellLoops> loops;  // [config * 64 + connected]
  std::array<unsigned, 256> ambiguous{};
  Table() : loops(256 * 64) {
    for (unsigned c = 0; c < 256; ++c) {
      unsigned amb = 0;
      for (int f = 0; f < 6; ++f) {
        const auto& q = kFaceCorners[static_cast<std::size_t>(f)];
        int count = 0;
        for (int k = 0; k < 4; ++k)
          count += ((c >> q[static_cast<std::size_t>(k)]) & 1u) != ((c >> q[static_cast<std::size_t>((k + 1) % 4)]) & 1u);
        if (count == 4) amb |= 1u << f;
      }
      ambiguous[c] = amb;
      for (unsigned m = 0; m < 64; ++m) {
        // Only the bits of ambiguous faces matter; share the others' entry.
        if ((m & ~amb) != 0) continue;
        loops[c * 64 + m] = build(c, m);
      }
    }
  }
};

const Table& table() {
  static const Table t;
  return t;
}

}  // namespace

unsigned edge_faces(int e) {
  const auto& ec = kEdgeCorners[static_cast<std::size_t>(e)];
  unsigned faces = 0;
  for (int f = 0; f < 6; ++f) {
    const auto& q = kFaceCorners[static_cast<std::size_t>(f)];
    const auto has = [&](int c) { return q[0] == c || q[1] == c || q[2] == c || q[3] == c; };
    if (has(ec[0]) && has(ec[1])) faces |= 1u << f;
  }
  return faces;
}

const CellLoops& cell_loops(unsigned config, unsigned connected) {
  const Table& t = table();
  return t.loops[config * 64 + (connected & t.ambiguous[config])];
}

unsigned ambiguous_faces(unsigned config) { return table().ambiguous[config]; }

}  // namespace geom::detail
