#pragma once
/// @file
/// Tessellation of implicit solids into closed, oriented, 2-manifold
/// triangle meshes: marching cubes on the leaves of an octree pruned by
/// interval arithmetic, and the same cell algorithm on dense sampled grids.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include <geom/core/box.hpp>
#include <geom/core/progress.hpp>
#include <geom/core/types.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/mesh/mesh.hpp>

namespace geom {

/// Settings of tessellate(). Exactly one of `cell` and `resolution` decides
/// the lattice; with neither, resolution 128.
struct TessellateSettings {
  /// Region to mesh. Empty (the default): the solid's bounds from interval
  /// arithmetic, padded by one cell; an unbounded solid then is an error.
  /// A solid that crosses these bounds is cut by them and closed.
  Box3 bounds;
  /// Edge length of the cubic lattice cells (> 0), or 0 to use `resolution`.
  double cell = 0.0;
  /// Number of cells along the longest axis of the bounds, or 0 to use `cell`.
  int resolution = 0;
  /// Worker threads; 0 = all cores. The mesh is the same for any number.
  int threads = 0;
  /// Move every vertex onto the true zero set along its lattice edge (a
  /// safeguarded secant root finder to 1e-10 of the cell); false gives the
  /// linear interpolation of plain marching cubes.
  bool polish = true;
  /// Per-vertex normals from the exact gradient of the field.
  bool normals = true;
  /// Feature-preserving mode (extended marching cubes): a cell whose vertex
  /// normals spread by more than `feature_angle` gets a vertex at the
  /// least-squares intersection of its tangent planes (a box corner, a point
  /// on an edge), its loop is fanned around it, and edges between
  /// neighbouring feature vertices are flipped so sharp edges run through
  /// them. The mesh stays closed and manifold (only fans inside cells and
  /// manifold-preserving flips) and free of self-intersections: triangles
  /// around feature vertices are checked with exact predicates, and loops
  /// involved in an intersection fall back to the plain triangulation.
  bool features = false;
  /// Normal spread (radians) above which a cell holds a sharp feature.
  double feature_angle = 0.5235987755982988;
  /// Adaptive resolution: > 0 coarsens the mesh where the surface allows it,
  /// keeping every new triangle within this distance of the true surface
  /// (|f| / |∇f| at sample points of it) and the surface it replaces within
  /// this distance of it (the fine vertices, about one per 2 × 2 cells, by
  /// exact point–triangle distance), sharp edges (dihedral
  /// beyond feature_angle) and corners in place, normals within 30° and the
  /// mesh closed and 2-manifold (edge collapses with the link condition; no
  /// cracks or T-junctions by construction). Flat faces end with few large
  /// triangles, curved regions keep many. `cell` is the finest size (min_cell).
  double max_error = 0.0;
  /// With max_error: no triangle edge longer than this (0: unlimited); the
  /// largest cell size of the adaptive mesh (max_cell).
  double max_cell = 0.0;
  /// Remove the pieces into which marching cubes cuts a part of the solid
  /// thinner than a cell (a sliver that only isolated lattice corners fall
  /// into): components spanning at most four cells that the true field joins
  /// (sampled at 1/8 of a cell, then 1/16, within a cell of them) to another
  /// component are one body with it; a body keeps its large components and
  /// cavities, or if all of it is small its largest piece, so each body is
  /// one component (the sliver is then absent, as thin walls are). Bodies
  /// closer than the sampling count as one. False keeps every piece.
  bool remove_fragments = true;
  /// Refuse lattices with more cells than this (a guard against typos; the
  /// work grows with the surface, but the index space must fit).
  std::uint64_t max_cells = std::uint64_t(1) << 42;
  ProgressFn progress;
  CancelToken cancel;
};

/// What tessellate() did.
struct TessellateStats {
  int nx = 0, ny = 0, nz = 0;       ///< lattice cells per axis
  double cell = 0.0;                ///< cell edge length used
  Box3 bounds;                      ///< region meshed
  std::size_t nodes_visited = 0;    ///< octree nodes evaluated on intervals
  std::size_t nodes_culled = 0;     ///< nodes proved empty or full
  std::size_t bricks = 0;           ///< leaf bricks meshed (8×8×8 cells)
  std::size_t corner_evaluations = 0;
  std::size_t surface_cells = 0;    ///< cells with a sign change
  std::size_t planar_bricks = 0;    ///< with max_error: bricks whose surface is one plane, kept as a polygon on their faces
  std::size_t tape_length = 0;      ///< instructions of the full tape
  double mean_leaf_tape_length = 0; ///< average over the bricks
  bool clipped = false;             ///< the surface was cut by the bounds
  std::size_t feature_vertices = 0; ///< vertices placed on sharp features
  std::size_t feature_gap_vertices = 0;  ///< of those: where a sharp edge crosses a cell face (closing a gap in the chain)
  int feature_rounds = 0;           ///< feature passes (a pass re-triangulates loops that intersected)
  std::size_t fragments_removed = 0;  ///< components removed as pieces of a body thinner than a cell (remove_fragments)
  std::size_t triangles_before_coarsening = 0;  ///< with max_error: the fine mesh's triangles
  std::size_t flat_nodes = 0;       ///< with max_error: bricks (or octants of them) re-triangulated from their boundary
  int flatten_rounds = 0;           ///< with max_error: rounds of the flat-node test (a failing node changes what its neighbours keep)
  std::size_t planar_regions = 0;   ///< with max_error: regions in one plane re-triangulated whole (after the flat nodes)
  std::size_t triangles_after_flattening = 0;  ///< with max_error: triangles left for the collapses
  std::size_t collapses = 0;        ///< with max_error: edges collapsed
  double time_coarsen = 0;         ///< with max_error: flat nodes + collapses + final check
  double time_flatten = 0;          ///< with max_error: the flat-node part of time_coarsen
  double time_bounds = 0, time_octree = 0, time_cells = 0, time_merge = 0, time_total = 0;
  /// One line, e.g. "256x256x256 cells, 1234 bricks, ... 0.12 s".
  [[nodiscard]] std::string summary() const;
};

/// Mesh the surface of a solid.
///
/// The lattice covers the bounds with half a cell to spare on every side;
/// octree nodes of 8×8×8-cell bricks whose interval excludes zero are dropped,
/// the rest pass a tape simplified on their box to their children, and leaf
/// bricks run marching cubes (an ambiguous face decided by the true field at
/// its bilinear saddle point; see docs/tessellation.md). Values exactly 0 count as outside; a vertex is
/// never placed closer than 2⁻³² cells to a lattice corner, so grid points on
/// the surface cause no degenerate triangles. Vertices are keyed by their
/// lattice edge, so the mesh is indexed without welding and is closed,
/// oriented outward and 2-manifold for every input.
/// Cost grows with the number of surface cells, not the volume.
/// @throws Error(InvalidArgument) for bad settings or an unbounded solid
/// without bounds; Error(Cancelled) when cancelled.
[[nodiscard]] Mesh tessellate(const Solid& solid, const TessellateSettings& settings = {},
                              TessellateStats* stats = nullptr);

/// Marching cubes on a dense grid of samples, with the same cell algorithm
/// (and so the same guarantees) as tessellate(): `values` has nx·ny·nz
/// entries, x fastest (values[i + nx (j + ny k)] is the sample at
/// origin + spacing·(i, j, k)); the solid is where value < level. Where the
/// solid reaches the edge of the grid it is closed by a cap half a spacing
/// outside the samples, so the mesh is always closed. Vertices are linearly
/// interpolated. @throws Error(InvalidArgument) on size mismatches, a
/// dimension < 2, non-positive spacing or NaN values.
[[nodiscard]] Mesh marching_cubes(std::span<const double> values, int nx, int ny, int nz,
                                  const vec3& spacing = vec3(1.0), const vec3& origin = vec3(0.0),
                                  double level = 0.0);

}  // namespace geom
