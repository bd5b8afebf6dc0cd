#pragma once
/// @file
/// Tessellation of B-spline surfaces and Bezier patches into geom::Mesh.

#include <optional>

#include <geom/mesh/mesh.hpp>
#include <geom/surface/bezier_patch.hpp>
#include <geom/surface/bspline_surface.hpp>

namespace geom {

struct TessellationOptions {
  /// Chord tolerance: distance between the triangles and the surface.
  double tolerance = 1e-3;
  /// Optional angle tolerance (radians) between the normals inside a piece.
  std::optional<double> angle;
  /// Subdivision depth limit per knot span (each level halves u and v).
  int max_depth = 12;
};

/// Adaptive tessellation: every knot span (Bezier patch) is subdivided as a
/// quadtree until each cell is flat within the tolerance; a cell whose edges
/// carry vertices of finer neighbours is fanned from its center, so
/// neighbouring cells (also across spans) share every edge vertex and never
/// crack. Closed directions (periodic, or boundaries that coincide, e.g. a
/// full revolution) are welded at the seam, and collapsed boundaries (poles)
/// become one vertex without degenerate triangles. Triangles are
/// counter-clockwise about Su × Sv. Normals and uv = (u, v) per vertex.
/// At an interior knot of multiplicity degree + 1 (where the surface may be
/// discontinuous) the pieces on either side are tessellated separately, so
/// that no triangle bridges a jump (where they do meet, their boundary
/// vertices coincide but are not shared).
/// @throws Error(InvalidArgument) for tolerance <= 0, a non-positive angle
/// or max_depth outside [0, 20].
[[nodiscard]] Mesh tessellate(const BSplineSurface& s, const TessellationOptions& options = {});
[[nodiscard]] Mesh tessellate(const BezierPatch& p, const TessellationOptions& options = {});

/// Uniform tessellation with samples_u × samples_v samples over the domain
/// (seams and poles welded as for tessellate()).
/// @throws Error(InvalidArgument) for fewer than 2 samples in a direction,
/// or more than 2^26 samples in all.
[[nodiscard]] Mesh tessellate_uniform(const BSplineSurface& s, int samples_u, int samples_v);

}  // namespace geom
