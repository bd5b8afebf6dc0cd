#pragma once
#include <geom/implicit/tape.hpp>
// Marching cubes over one block of lattice corners, shared by the octree
// (tessellate.cpp) and dense-grid (dense.cpp) paths.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include <tbb/parallel_for.h>

#include <geom/core/types.hpp>
#include <geom/mesh/mesh.hpp>

#include "../mesh/topology_impl.hpp"
#include "mc_impl.hpp"
#include "near_triangle.hpp"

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

/// A closed loop of crossings on the boundary of one cell.
struct LoopRecord {
  std::uint32_t first = 0;          // into BlockMesh::loop_verts
  std::uint8_t length = 0;
  std::uint8_t apex = 0;            // fan apex or kCenterApex
  std::uint16_t apex_ok = 0;        // valid apexes (bit per loop position)
  std::uint8_t index = 0;           // loop number within its cell
  std::uint32_t center = 0xffffffffu;  // vertex inside the cell, if any
  std::array<std::int64_t, 3> cell{};  // lattice cell (lower corner)
};

/// Output of one block: vertices keyed by lattice edge, the loops over them,
/// and (after triangulate_block) triangles.
struct BlockMesh {
  std::vector<EdgeVertex> verts;
  std::vector<vec3> positions;  // filled after polishing
  std::vector<vec3> normals;
  std::vector<std::uint32_t> loop_verts;
  std::vector<LoopRecord> loops;
  std::vector<Mesh::Triangle> tris;
  std::vector<std::uint8_t> feature;  // per vertex: placed on a sharp feature
  std::size_t surface_cells = 0;
  /// Vertices before triangulation (feature vertices are appended after),
  /// so that triangulate_block can run again with other options.
  std::size_t base_vertices = static_cast<std::size_t>(-1);
  std::vector<vec3> saved_centers;  // centre positions before feature placement
  /// Per vertex, its key: filled from `verts` (which is then released) when
  /// triangulate_block first runs; feature vertices are appended.
  std::vector<std::uint64_t> keys;
  /// Per vertex, its connected component within the block (0..num_comps-1).
  std::vector<std::uint16_t> comp;
  std::uint32_t num_comps = 0;
  /// Reduced by reduce_planar_block: triangulate_block must not run again;
  /// `fine_triangles` is the number it had before.
  bool planar = false;
  std::size_t fine_triangles = 0;
};

/// The field simplified around lattice cell `cell`: valid within a cell of
/// it (tessellate.cpp: its brick's box grown by a cell, made on first use;
/// thread-safe).
using TapeNear = std::function<const Tape&(const std::array<std::int64_t, 3>& cell)>;

/// Sharp-feature placement (Kobbelt et al.'s extended marching cubes): a loop
/// whose vertex normals spread by more than `angle` gets a vertex at the
/// least-squares intersection of its tangent planes (rank-revealing
/// eigen-solve around the loop centroid), accepted only inside the cell and
/// when the fan around it does not fold.
struct FeatureOptions {
  double cos_angle = 0.8660254037844387;  // cos 30°
  double rank_threshold = 0.05;           // eigenvalues below this × the largest are dropped
  /// Sorted keys (centre-vertex keys: cell and loop) of loops that must not
  /// get a feature vertex (they caused self-intersections in an earlier pass).
  const std::vector<std::uint64_t>* disabled = nullptr;
  /// The field: a sharp edge's point is then re-linearized at surface points
  /// a fraction of a cell from it on either face (second-order accurate on
  /// curved edges, where the loop's tangent planes are up to a cell away).
  const Tape* tape = nullptr;
  /// The block's simplified tape (valid on its cells local_lo..local_hi - 1,
  /// lattice cell indices), used instead of `tape` around the cells inside
  /// its boundary layer.
  const Tape* local_tape = nullptr;
  std::array<std::int64_t, 3> local_lo{}, local_hi{};
  /// The field near a cell (may be null: `tape`), around the cells of a
  /// block's boundary layer and for the gaps' face crossings.
  const TapeNear* tape_near = nullptr;
};

/// Key of the vertex inside cell `cell` for its loop number `loop`.
inline std::uint64_t center_key(const std::array<std::int64_t, 3>& cell, unsigned loop);

/// Empty `v` and give its memory back (`v = {}` assigns an empty list and
/// keeps the capacity).
template <class V>
void release(V& v) {
  V().swap(v);
}

/// The indices i in [0, n) with keep(i), in increasing order; the tests
/// run in parallel (in chunks, concatenated in order).
template <class Keep>
std::vector<std::uint32_t> parallel_filter(std::size_t n, const Keep& keep) {
  constexpr std::size_t kChunk = 16384;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<std::uint32_t>> part(chunks);
  tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
    for (std::size_t i = c * kChunk; i < std::min(n, (c + 1) * kChunk); ++i)
      if (keep(i)) part[c].push_back(static_cast<std::uint32_t>(i));
  });
  std::vector<std::uint32_t> out;
  for (const auto& p : part) out.insert(out.end(), p.begin(), p.end());
  return out;
}

/// A vertex's lattice edge, decoded from its key: the edge's lower corner and
/// axis; axis kCenterAxis: a vertex inside a cell (centre, feature or gap
/// vertex; c is then meaningless for gap vertices).
struct KeyEdge {  // 16 bytes: flatten keeps one per vertex
  std::int32_t c[3];
  unsigned axis;
};

inline KeyEdge decode_key(std::uint64_t key) {
  constexpr std::uint64_t mask = (std::uint64_t(1) << kKeyBits) - 1;
  KeyEdge d;
  d.axis = static_cast<unsigned>(key & 3u);
  d.c[0] = static_cast<std::int32_t>((key >> 2) & mask);
  d.c[1] = static_cast<std::int32_t>((key >> (2 + kKeyBits)) & mask);
  d.c[2] = static_cast<std::int32_t>((key >> (2 + 2 * kKeyBits)) & mask);
  return d;
}

/// Number of the face planes of the box of lattice corners lo..hi (per axis)
/// that hold both lattice edges (0: the edges share none of its faces).
inline int common_face_planes(const KeyEdge& a, const KeyEdge& b, const std::array<std::int64_t, 3>& lo,
                              const std::array<std::int64_t, 3>& hi) {
  int k = 0;
  for (unsigned d = 0; d < 3; ++d)
    if (d != a.axis && d != b.axis && a.c[d] == b.c[d] && (a.c[d] == lo[d] || a.c[d] == hi[d])) ++k;
  return k;
}

// Directed edges sorted by their first vertex (`tail`), walked into closed
// loops: each loop as the indices of its edges in order. False when a vertex
// starts two edges or a walk does not come back to where it started.
template <class Edge, class Tail, class Head>
bool edge_loops(const std::vector<Edge>& edges, const Tail& tail, const Head& head,
                std::vector<std::vector<std::size_t>>& loops) {
  loops.clear();
  for (std::size_t i = 1; i < edges.size(); ++i)
    if (tail(edges[i]) == tail(edges[i - 1])) return false;
  std::vector<char> used(edges.size(), 0);
  for (std::size_t s0 = 0; s0 < edges.size(); ++s0) {
    if (used[s0]) continue;
    std::vector<std::size_t> loop;
    std::size_t e = s0;
    while (!used[e]) {
      used[e] = 1;
      loop.push_back(e);
      const index_t next = head(edges[e]);
      auto it = std::lower_bound(edges.begin(), edges.end(), next,
                                 [&](const Edge& x, index_t v) { return tail(x) < v; });
      if (it == edges.end() || tail(*it) != next) return false;
      e = static_cast<std::size_t>(it - edges.begin());
    }
    if (e != s0) return false;
    loops.push_back(std::move(loop));
  }
  return true;
}

/// Flip edges between neighbouring feature vertices so that sharp edges run
/// through them (only flips that keep the mesh manifold and unfolded).
void flip_feature_edges(Mesh& mesh, const std::vector<std::uint8_t>& feature);

/// Scratch for mesh_block: dense edge → vertex table of a block.
struct BlockScratch {
  std::vector<std::int32_t> edge_vertex;
  std::vector<std::uint32_t> touched;
  std::vector<std::uint64_t> rows;  // inside flags per row of corners along x
  UnionFind components;  // the block's vertices
};

/// March the cells of a block of (cx × cy × cz) corners whose lowest corner is
/// lattice corner `base`; `values` holds the corner values x fastest. With
/// `field`, a face with alternating corner signs is decided by the true field
/// at the saddle point of the face's bilinear interpolant (a point computed
/// from the face alone, so both cells of the face agree); without, by the
/// bilinear interpolant itself (the asymptotic decider).
void mesh_block(const Lattice& lat, const std::array<std::int64_t, 3>& base, int cx, int cy,
                int cz, const double* values, BlockScratch& scratch, BlockMesh& out,
                PointEvaluator* field = nullptr);

/// Triangulate the loops of a block (positions, and normals when `features`
/// is given, must be final): fans from valid apexes, shorter quad diagonals,
/// fans around centre vertices, and with `features` fans around feature
/// points. `h` is the cell size. The first run releases `verts` (after
/// polishing only the keys are needed: `keys`).
void triangulate_block(BlockMesh& m, const Lattice& lat, const FeatureOptions* features);

/// The plain triangles of one loop (`vid`: its vertices): the loop itself
/// (three vertices), a fan round its centre vertex, a quad split along the
/// shorter valid diagonal, or a fan from its apex.
void plain_loop_triangles(const LoopRecord& r, const std::uint32_t* vid, const std::vector<vec3>& positions,
                          std::vector<Mesh::Triangle>& tris);

/// Cells whose loops' plain triangles may meet (marching cubes' case 13 and
/// its kin with the crossings placed so: two hexagons interlocked, each fan's
/// long diagonal under the other's) get centre vertices for their loops of
/// four or more vertices instead of apex fans. After the first positions
/// (finish_positions), before triangulate_block; the new centres then need
/// polishing and the positions again. `cell` scales the test's margin.
/// Returns the number of loops changed.
std::size_t center_crossing_loops(BlockMesh& m, double cell);

/// Adaptive mode, before triangulation: true when the block has no centre
/// vertex and all its crossings lie within `tol` of one plane.
bool planar_candidate(const BlockMesh& m, double tol);

/// Adaptive mode, on a block triangulated plainly (no features) whose
/// corners are lo..hi (lattice corner indices): if its triangles are one
/// disc in one plane (unit normals within 1e-12 of their mean) bounded by
/// one loop on the block's faces, they are replaced by ears cut at the
/// loop's corners (no new vertex, none on the faces dropped), the vertices
/// inside go, and the block is marked `planar` (normals cleared: the caller
/// sets them). No new edge is longer than `max_edge` (> 0). False (block
/// unchanged) otherwise. See planar.cpp.
bool reduce_planar_block(BlockMesh& m, const std::array<std::int64_t, 3>& lo, const std::array<std::int64_t, 3>& hi,
                         double max_edge);

/// Unit axes (u, w) of the plane with unit normal `nrm`, (u, w, nrm)
/// right-handed: coordinates in which a loop counter-clockwise about nrm
/// has a positive area.
inline std::pair<vec3, vec3> plane_axes(const vec3& nrm) {
  const vec3 u = glm::normalize(std::fabs(nrm.x) < 0.6 ? glm::cross(nrm, vec3(1, 0, 0)) : glm::cross(nrm, vec3(0, 1, 0)));
  return {u, glm::cross(nrm, u)};
}

/// Per triangle of a coarsened mesh: points of the surface (fine vertices
/// it replaced) that it answers for, each within the limit of it (see
/// coarsen.cpp).
using Carried = std::vector<std::vector<vec3>>;

/// True when the tape's field has the sign of the affine g . p + c
/// everywhere on `box` (so its surface there is that plane): it is affine
/// there (additions, subtractions, multiplications by constants, absolute
/// values of fixed sign), or built from such values by the forms a box's
/// exact distance takes near one of its faces (see planar.cpp).
bool planar_field(const Tape& tape, const Box3& box, vec3& g, double& c);

/// Adaptive mode: the block of `dims` corners per axis from lattice corner
/// `base` whose field has the sign of g . p + c (planar_field), built straight from the plane
/// (no corner evaluation, marching cubes or fine triangles): the same
/// result as reduce_planar_block on its marching-cubes mesh (a vertex on
/// every crossed lattice edge of its faces, ears cut at the polygon's
/// corners; `fine_triangles` and `surface_cells` counted from the corner
/// signs). False (block untouched) when a corner is too near the plane for
/// its sign to be certain, the polygon would have fewer than two fine
/// triangles, or no ear can be cut within `max_edge`: the normal path.
bool plane_block(const Lattice& lat, const std::array<std::int64_t, 3>& base, const std::array<int, 3>& dims,
                 const vec3& g, double c, double max_edge, BlockMesh& m);

/// Keep of a triangulated block only what merge_blocks reads (vertex keys,
/// positions, normals, triangles): the loops go too (the crossings' records,
/// 80 bytes each, went when it was triangulated). triangulate_block cannot
/// run on it again.
void compact_block(BlockMesh& m);

/// Concatenate blocks into one mesh: vertices seen by several blocks (same
/// edge key) are merged; vertex order is key order, so the result does not
/// depend on how the blocks were scheduled. Uses positions/normals of blocks;
/// `feature_flags`, when given, receives BlockMesh::feature per mesh vertex;
/// `comps` the connected component of each vertex (numbered by their
/// blocks' order). `filter`, when given, is shown the vertices' keys and
/// components (and their number) and returns a flag per component (or
/// nothing): 1 leaves it out (`comps` then keeps the others' numbers).
using ComponentFilter = std::function<std::vector<char>(
    const std::vector<std::uint64_t>& keys, const std::vector<std::uint32_t>& comps, std::size_t num_comps)>;
Mesh merge_blocks(std::vector<BlockMesh>& blocks, bool normals,
                  std::vector<std::uint8_t>* feature_flags = nullptr,
                  std::vector<std::uint64_t>* keys = nullptr,
                  std::vector<std::uint32_t>* comps = nullptr, const ComponentFilter* filter = nullptr);

/// A gradient evaluator of this thread bound to `tape` (rebound when the
/// tape changes): for the few field evaluations of feature refinement.
GradientEvaluator& thread_gradient_evaluator(const Tape& tape);

/// Newton steps along the gradient from x onto the zero set (with
/// `fixed_axis` in 0..2: within the plane x[fixed_axis] = const), then the
/// checks of a usable projection: a non-degenerate gradient, |f| at most
/// 1e-9 h |grad f|, and a move of at most h/2. On success x is on the surface
/// and `normal` is the unit gradient there.
bool project_to_surface(GradientEvaluator& ge, vec3& x, double h, int fixed_axis, vec3& normal);

/// Close the gaps of feature chains at cells whose feature point could not
/// be used (gaps.cpp): on mesh edges between plain vertices of one cell face
/// whose normals are across the feature angle, insert the sharp edge's
/// crossing of the face (flagged as a feature vertex, key from
/// gap_vertex_key), split the fans across it and re-fan plain cells from
/// their crossings. Needs mesh.normals; keys and flags grow with the mesh.
/// Keys in f.disabled (sorted) are skipped. Returns the vertices added.
std::size_t close_feature_gaps(Mesh& mesh, std::vector<std::uint8_t>& flags, std::vector<std::uint64_t>& keys,
                               const Lattice& lat, const FeatureOptions& f);

/// The pieces of a body that marching cubes cut apart where the body is
/// thinner than a cell (a sliver sampled at isolated lattice corners).
/// Components spanning at most four cells are tested in a window one cell
/// larger: their inside lattice corners, and the other components bounding
/// the same region (a cavity of a small hollow body); a region leaving the
/// window or two cells thick is large. With another region's surface within
/// about a cell, a flood through the true field sampled at 1/8 of a cell
/// (1/16 for shallow slivers where that joins nothing) to the inside
/// corners of other regions. Regions the field joins are one body: a body
/// with a large region loses its small regions, a body of small regions
/// keeps its largest. A ComponentFilter for merge_blocks: from the merged
/// vertices' keys (sorted) and components, a flag per component to remove;
/// `removed` receives their number.
std::vector<char> fragment_components(const std::vector<std::uint64_t>& keys, const std::vector<std::uint32_t>& comps,
                                      std::size_t num_comps, const Lattice& lat, const Tape& tape,
                                      std::size_t* removed);

/// Key of the gap vertex on the mesh edge between the vertices keyed a and b
/// (a hash; it decodes as a vertex inside a cell).
std::uint64_t gap_vertex_key(std::uint64_t key_a, std::uint64_t key_b);

/// Pairs of intersecting triangles among those around feature vertices and
/// their neighbours (exact predicates, on a sub-mesh gathered with a grid of
/// cell size h). Empty when the features introduced no intersection.
std::vector<std::array<index_t, 2>> feature_intersections(const Mesh& mesh,
                                                         const std::vector<std::uint8_t>& feature,
                                                         double h);

inline std::uint64_t center_key(const std::array<std::int64_t, 3>& cell, unsigned loop) {
  return edge_key(static_cast<std::uint64_t>(cell[0]), static_cast<std::uint64_t>(cell[1]),
                  static_cast<std::uint64_t>(cell[2]), kCenterAxis) |
         (static_cast<std::uint64_t>(loop) << 62);
}

/// Linear-interpolation parameter of a crossing, kept away from the corners.
inline double crossing_parameter(double va, double vb) {
  double t = va / (va - vb);
  if (!(t >= kMinEdgeFraction)) t = kMinEdgeFraction;
  if (!(t <= 1.0 - kMinEdgeFraction)) t = 1.0 - kMinEdgeFraction;
  return t;
}

}  // namespace geom::detail
