#pragma once
// Adaptive resolution, first stage: bricks whose piece of surface is a flat
// disc are re-triangulated from their boundary (see flatten.cpp).

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include <geom/core/progress.hpp>
#include <geom/implicit/tape.hpp>
#include <geom/mesh/mesh.hpp>

#include "brick_impl.hpp"

namespace geom::detail {

struct FlattenOptions {
  double max_error = 0.0;      ///< distance bound to the true surface
  double max_edge = 0.0;       ///< > 0: no longer edge is created
  double cos_cone = 0.766;     ///< every fine normal within acos of this of the brick's mean normal
  int brick = 8;               ///< cells per brick side
  std::array<std::int64_t, 3> bricks{};  ///< bricks per axis
  /// Per vertex: a feature vertex (feature mode; null: none). Nodes holding
  /// feature vertices are cut along their sharp edges into flat patches.
  const std::vector<std::uint8_t>* flags = nullptr;
  double cos_sharp = 0.866;    ///< an edge between feature vertices is sharp when its normals differ by more
  /// Sorted linear ids of the planar bricks (reduce_planar_block; may be
  /// null): their surface is a plane, so their new triangles, in it, need no
  /// field samples.
  const std::vector<std::int64_t>* planar = nullptr;
  /// The field near a cell (may be null): for a feature node's samples that
  /// leave its brick.
  const TapeNear* tape_near = nullptr;
};

struct FlattenStats {
  std::size_t candidates = 0;  ///< bricks whose surface is one disc inside a normal cone
  std::size_t flat = 0;        ///< bricks re-triangulated
  int rounds = 0;
};

/// The mesh with every flat brick's triangles replaced by a triangulation of
/// the brick's boundary loop, keeping the loop's vertices on brick edges and
/// those shared with bricks that stay fine. `keys` are the vertices' lattice
/// edge keys (merge_blocks); `tape_of(brick)` gives the simplified tape of a
/// brick (or null: the field is not sampled there). Vertex order is kept
/// (unused vertices dropped), so the result is deterministic. `carried`
/// (may be null) receives, per output triangle, the dropped fine vertices
/// it answers for (for the collapses; see Carried).
[[nodiscard]] Mesh flatten_bricks(const Mesh& mesh, const std::vector<std::uint64_t>& keys,
                                  const Lattice& lat, const FlattenOptions& options,
                                  const std::function<const Tape*(std::int64_t)>& tape_of,
                                  ProgressReporter& progress, FlattenStats* stats = nullptr,
                                  Carried* carried = nullptr);

/// The mesh with every region of at least two triangles in one plane (edge-
/// connected, unit normals equal to 1e-12) re-triangulated from its boundary
/// loops (CGAL constrained Delaunay, no new vertices): the new triangles cover
/// the same part of the plane, so the distance to the surface, closedness and
/// freedom from self-intersections carry over, and only the region's inner
/// vertices go. A region is left as it is when its loops are not simple, an
/// edge would exceed `max_edge` (> 0), or the count does not come out as
/// F - 2 * (inner vertices). Vertex order kept (unused ones dropped).
/// `regions`: the number re-triangulated. `carried` (may be null): per
/// triangle, in and out (a region's points off its plane go to its nearest
/// new triangle).
[[nodiscard]] Mesh merge_planar_regions(const Mesh& mesh, double max_edge, std::size_t* regions = nullptr,
                                        Carried* carried = nullptr);

}  // namespace geom::detail
