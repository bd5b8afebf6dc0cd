#pragma once
// Marching-cubes cell polygonization, shared by the octree and dense paths.
//
// Conventions. Corner i of a cell has offset (i & 1, (i >> 1) & 1, (i >> 2) & 1).
// A corner is inside when its value is < 0; a value exactly 0 counts as
// outside. Edge e (0..11): axis e / 4; edges 0-3 run along x from corners
// 0, 2, 4, 6; edges 4-7 along y from 0, 1, 4, 5; edges 8-11 along z from
// 0, 1, 2, 3.
//
// The table is derived, not typed in: on each face the crossing points are
// joined into oriented segments (the negative region on a fixed side); a face
// with four crossings (alternating signs) is resolved by a decision made for
// the face alone (the true field at its bilinear saddle point, or without a
// field the asymptotic decider of its bilinear interpolant), so both cells
// sharing the face always agree. Segments
// chain into closed loops on the cell boundary: every crossing is on exactly
// two faces of the cell, so each loop vertex has one incoming and one
// outgoing segment. Loops are oriented so that the right-hand rule gives
// the outward normal (towards positive values). The result is closed and
// 2-manifold by construction: every mesh edge on a cell face is shared by the
// two cells of that face, and the loops around a lattice edge form a disc.

#include <array>
#include <cstdint>

namespace geom::detail {

/// Apex value meaning "triangulate the loop as a fan around a new vertex
/// inside the cell".
constexpr std::uint8_t kCenterApex = 255;

struct CellLoops {
  std::uint8_t num_loops = 0;
  std::uint8_t length[4] = {0, 0, 0, 0};
  std::uint8_t edges[12] = {};  // loop 0's edges, then loop 1's, ...
  /// Per loop: a vertex (position in the loop) from which a fan creates no
  /// diagonal between two vertices on one cell face, or kCenterApex when no
  /// such vertex exists. Such a diagonal could also be created by the cell
  /// across that face, giving an edge with four triangles.
  std::uint8_t apex[4] = {0, 0, 0, 0};
  /// Bit mask over loop positions usable as apex (quads choose at run time
  /// between valid diagonals).
  std::uint16_t apex_ok[4] = {0, 0, 0, 0};
};

/// Corner index of the two ends of edge e.
constexpr std::array<std::array<std::uint8_t, 2>, 12> kEdgeCorners = {{
    {0, 1}, {2, 3}, {4, 5}, {6, 7},   // x
    {0, 2}, {1, 3}, {4, 6}, {5, 7},   // y
    {0, 4}, {1, 5}, {2, 6}, {3, 7},   // z
}};

/// The six faces, corners counter-clockwise around the outward normal.
constexpr std::array<std::array<std::uint8_t, 4>, 6> kFaceCorners = {{
    {0, 4, 6, 2},  // -x
    {1, 3, 7, 5},  // +x
    {0, 1, 5, 4},  // -y
    {2, 6, 7, 3},  // +y
    {0, 2, 3, 1},  // -z
    {4, 5, 7, 6},  // +z
}};

/// Loops of a cell: `config` has bit i set when corner i is inside; bit f of
/// `connected` says that the inside corners of ambiguous face f are joined
/// through the face (ignored for faces that are not ambiguous).
const CellLoops& cell_loops(unsigned config, unsigned connected);

/// Bit f set when edge e lies on face f.
unsigned edge_faces(int e);

/// Faces of a configuration whose four corners alternate in sign (bit f).
unsigned ambiguous_faces(unsigned config);

/// Asymptotic decider: are the inside corners of a face with values v (in
/// the face's corner order, alternating signs) connected through the face?
/// Symmetric in the face's orientation, so both cells decide alike.
inline bool inside_connected(const double v[4]) {
  // Inside pair: (0, 2) or (1, 3). The bilinear saddle is inside when the
  // product of the inside diagonal exceeds that of the outside one; a tie
  // (saddle exactly 0) counts as outside, like any zero value.
  const bool even_inside = v[0] < 0.0;
  const double pin = even_inside ? v[0] * v[2] : v[1] * v[3];
  const double pout = even_inside ? v[1] * v[3] : v[0] * v[2];
  return pin > pout;
}

}  // namespace geom::detail
