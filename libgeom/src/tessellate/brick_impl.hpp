#pragma once
// Marching cubes over one block of lattice corners, shared by the octree
// (tessellate.cpp) and dense-grid (dense.cpp) paths.

#include <array>
#include <cstdint>
#include <vector>

#include <geom/core/types.hpp>
#include <geom/mesh/mesh.hpp>

#include "mc_impl.hpp"

namespace geom::detail {

/// Global key of a lattice edge: its lower corner (i, j, k) and axis, packed
/// so that sorting keys orders vertices z-major. 20 bits per coordinate.
constexpr int kKeyBits = 20;
constexpr std::uint64_t kMaxLattice = (std::uint64_t(1) << kKeyBits) - 1;
inline std::uint64_t edge_key(std::uint64_t i, std::uint64_t j, std::uint64_t k, unsigned axis) {
  return (k << (2 + 2 * kKeyBits)) | (j << (2 + kKeyBits)) | (i << 2) | axis;
}

/// Smallest distance of a vertex from a lattice corner, in cells.
constexpr double kMinEdgeFraction = 0x1p-32;

/// The lattice: corner (i, j, k) is at origin + h·(i, j, k), computed the
/// same way everywhere so that shared corners get identical coordinates.
struct Lattice {
  vec3 origin{0.0};
  vec3 h{1.0};
  [[nodiscard]] double coord(int axis, std::int64_t i) const {
    return origin[axis] + static_cast<double>(i) * h[axis];
  }
  [[nodiscard]] vec3 point(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return {coord(0, i), coord(1, j), coord(2, k)};
  }
};

/// Axis code of the keys of vertices inside a cell (loop fan centres); the
/// loop's number within the cell goes in the top two bits.
constexpr unsigned kCenterAxis = 3;

/// One vertex before polishing: on a lattice edge, or (centre vertices) on a
/// segment inside a cell from the loop's inside corners to its outside ones.
struct EdgeVertex {
  std::uint64_t key;
  vec3 a, b;       // ends of the edge (segment)
  double va, vb;   // field values at the ends (signs differ); NaN for centres
  double t;        // parameter of the vertex on [a, b]
  [[nodiscard]] bool is_center() const { return (key & 3u) == kCenterAxis; }
};

/// Output of one block: vertices keyed by lattice edge, triangles over them.
struct BlockMesh {
  std::vector<EdgeVertex> verts;
  std::vector<vec3> positions;  // filled after polishing
  std::vector<vec3> normals;
  std::vector<Mesh::Triangle> tris;
  std::size_t surface_cells = 0;
};

/// Scratch for mesh_block: dense edge → vertex table of a block.
struct BlockScratch {
  std::vector<std::int32_t> edge_vertex;
  std::vector<std::uint32_t> touched;
};

/// March the cells of a block of (cx × cy × cz) corners whose lowest corner is
/// lattice corner `base`; `values` holds the corner values x fastest.
void mesh_block(const Lattice& lat, const std::array<std::int64_t, 3>& base, int cx, int cy,
                int cz, const double* values, BlockScratch& scratch, BlockMesh& out);

/// Concatenate blocks into one mesh: vertices seen by several blocks (same
/// edge key) are merged; vertex order is key order, so the result does not
/// depend on how the blocks were scheduled. Uses positions/normals of blocks.
Mesh merge_blocks(std::vector<BlockMesh>& blocks, bool normals);

/// Linear-interpolation parameter of a crossing, kept away from the corners.
inline double crossing_parameter(double va, double vb) {
  double t = va / (va - vb);
  if (!(t >= kMinEdgeFraction)) t = kMinEdgeFraction;
  if (!(t <= 1.0 - kMinEdgeFraction)) t = 1.0 - kMinEdgeFraction;
  return t;
}

}  // namespace geom::detail
