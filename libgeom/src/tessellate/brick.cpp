#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <geom/core/error.hpp>

#include "brick_impl.hpp"

namespace geom::detail {

namespace {
// Corner offsets (i & 1, (i >> 1) & 1, (i >> 2) & 1).
constexpr int kCornerOffset[8][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0},
                                     {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}};
}  // namespace

void mesh_block(const Lattice& lat, const std::array<std::int64_t, 3>& base, int cx, int cy,
                int cz, const double* values, BlockScratch& scratch, BlockMesh& out) {
  const std::size_t ncorner = static_cast<std::size_t>(cx) * cy * cz;
  if (scratch.edge_vertex.size() < 3 * ncorner) scratch.edge_vertex.assign(3 * ncorner, -1);
  const auto corner_index = [&](int i, int j, int k) {
    return (static_cast<std::size_t>(k) * cy + j) * cx + i;
  };
  double v[8];
  std::uint32_t vid[12];
  for (int k = 0; k + 1 < cz; ++k)
    for (int j = 0; j + 1 < cy; ++j)
      for (int i = 0; i + 1 < cx; ++i) {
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
          // Triangulate the loop (its order gives the outward normal).
          const std::uint8_t apex = loops.apex[l];
          if (len == 3) {
            out.tris.push_back({vid[0], vid[1], vid[2]});
          } else if (apex == kCenterApex) {
            // Fan around a new vertex inside the cell, on the segment from
            // the mean of the loop's inside edge ends to the mean of its
            // outside ends; it starts at the loop centroid's projection.
            vec3 ci(0.0), co(0.0), centroid(0.0);
            for (int m = 0; m < len; ++m) {
              const EdgeVertex& ev = out.verts[vid[m]];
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
            const std::int64_t gi = base[0] + i, gj = base[1] + j, gk = base[2] + k;
            cv.key = edge_key(static_cast<std::uint64_t>(gi), static_cast<std::uint64_t>(gj),
                              static_cast<std::uint64_t>(gk), kCenterAxis) |
                     (static_cast<std::uint64_t>(l) << 62);
            cv.a = ci;
            cv.b = co;
            cv.va = cv.vb = std::numeric_limits<double>::quiet_NaN();
            cv.t = dd > 0.0 ? std::clamp(glm::dot(centroid - ci, d) / dd, 0.0, 1.0) : 0.5;
            const auto c = static_cast<std::uint32_t>(out.verts.size());
            out.verts.push_back(cv);
            for (int m = 0; m < len; ++m) out.tris.push_back({c, vid[m], vid[(m + 1) % len]});
          } else if (len == 4 && loops.apex_ok[l] == 0xF) {
            // Both diagonals are valid: split along the shorter one.
            const auto P = [&](int m) {
              const EdgeVertex& ev = out.verts[vid[m]];
              return ev.a + ev.t * (ev.b - ev.a);
            };
            const double d02 = glm::length(P(0) - P(2)), d13 = glm::length(P(1) - P(3));
            if (d02 <= d13) {
              out.tris.push_back({vid[0], vid[1], vid[2]});
              out.tris.push_back({vid[0], vid[2], vid[3]});
            } else {
              out.tris.push_back({vid[1], vid[2], vid[3]});
              out.tris.push_back({vid[1], vid[3], vid[0]});
            }
          } else {
            for (int m = 1; m + 1 < len; ++m)
              out.tris.push_back({vid[apex], vid[(apex + m) % len], vid[(apex + m + 1) % len]});
          }
          pos += len;
        }
      }
  for (std::uint32_t s : scratch.touched) scratch.edge_vertex[s] = -1;
  scratch.touched.clear();
}


Mesh merge_blocks(std::vector<BlockMesh>& blocks, bool normals) {
  Mesh mesh;
    std::vector<std::size_t> offset(blocks.size() + 1, 0);
    for (std::size_t b = 0; b < blocks.size(); ++b) offset[b + 1] = offset[b] + blocks[b].verts.size();
    const std::size_t nv = offset.back();
    std::vector<std::pair<std::uint64_t, std::uint64_t>> keyed(nv);
    tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t b) {
      for (std::size_t i = 0; i < blocks[b].verts.size(); ++i)
        keyed[offset[b] + i] = {blocks[b].verts[i].key, offset[b] + i};
    });
    tbb::parallel_sort(keyed.begin(), keyed.end());
    std::vector<std::uint32_t> remap(nv);
    std::vector<std::uint64_t> first;  // sequence number of each unique vertex
    first.reserve(nv / 2 + 1);
    for (std::size_t i = 0; i < nv; ++i) {
      if (i == 0 || keyed[i].first != keyed[i - 1].first) first.push_back(keyed[i].second);
      remap[keyed[i].second] = static_cast<std::uint32_t>(first.size() - 1);
    }
    if (first.size() > 0xffffffffull)
      throw Error(ErrorCode::Unsupported, "tessellate: more than 2^32 vertices");
    std::vector<std::size_t> block_of(nv);
    for (std::size_t b = 0; b < blocks.size(); ++b)
      std::fill(block_of.begin() + static_cast<std::ptrdiff_t>(offset[b]),
                block_of.begin() + static_cast<std::ptrdiff_t>(offset[b + 1]), b);
    mesh.positions.resize(first.size());
    if (normals) mesh.normals.resize(first.size());
    tbb::parallel_for(std::size_t(0), first.size(), [&](std::size_t u) {
      const std::size_t seq = first[u];
      const std::size_t b = block_of[seq];
      mesh.positions[u] = blocks[b].positions[seq - offset[b]];
      if (normals) mesh.normals[u] = blocks[b].normals[seq - offset[b]];
    });
    std::vector<std::size_t> toff(blocks.size() + 1, 0);
    for (std::size_t b = 0; b < blocks.size(); ++b) toff[b + 1] = toff[b] + blocks[b].tris.size();
    mesh.triangles.resize(toff.back());
    tbb::parallel_for(std::size_t(0), blocks.size(), [&](std::size_t b) {
      for (std::size_t t = 0; t < blocks[b].tris.size(); ++t) {
        const auto& tri = blocks[b].tris[t];
        mesh.triangles[toff[b] + t] = {remap[offset[b] + tri[0]], remap[offset[b] + tri[1]],
                                       remap[offset[b] + tri[2]]};
      }
    });
  return mesh;
}

}  // namespace geom::detail
