#pragma once
/// @file
/// Triangulation of planar polygons with holes (CGAL constrained Delaunay)
/// and of polygon meshes.

#include <vector>

#include <geom/core/types.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/mesh/polygon_mesh.hpp>

namespace geom {

/// Triangulate a planar region bounded by loops in 2D: loops[0] is the outer
/// boundary, the others are holes, islands inside holes, holes in islands...
/// (a point is inside when it is inside an odd number of loops). Loops may
/// have either orientation. The result indexes the loops' vertices
/// concatenated in order (loops[0] first) and is counter-clockwise in the
/// plane. No vertex is added.
/// @throws Error(InvalidArgument) if a loop has fewer than 3 vertices, a
/// coordinate is not finite, two vertices coincide, or loops (self-)intersect
/// (for up to 4000 vertices the message names the loops and edges, found by
/// an O(n²) exact test; beyond, the triangulation reports the crossing).
/// Cost O(n log n) for n vertices. One loop of at most 32 corners that is
/// certified strictly convex gets its Delaunay triangulation directly (what
/// the constrained triangulation gives, up to the choice among cocircular
/// corners), without building one.
[[nodiscard]] std::vector<Mesh::Triangle> triangulate_polygon(
    const std::vector<std::vector<vec2>>& loops);

/// The same for loops in 3D lying (nearly) in one plane: they are projected
/// onto the plane through their centroid with normal `normal` (the Newell
/// normal of loops[0] when normal is zero), triangulated, and returned as a
/// mesh on the original 3D points whose triangles face along the normal.
/// @throws Error(InvalidArgument) as above, or if the loops have no plane
/// (zero Newell normal).
[[nodiscard]] Mesh triangulate_polygon(const std::vector<std::vector<vec3>>& loops,
                                       const vec3& normal = vec3(0.0));

/// Triangulate each face of a polygon mesh (triangles kept as is, convex
/// quads split along the shorter diagonal, other polygons by ear clipping in
/// their Newell plane). Normals and uvs carry over. O(sum of k²) for faces of
/// k corners. @throws Error(InvalidArgument) if the mesh fails validate().
[[nodiscard]] Mesh triangulate(const PolygonMesh& mesh);

/// A triangle mesh seen as a polygon mesh (every face of size 3).
[[nodiscard]] PolygonMesh to_polygon_mesh(const Mesh& mesh);

}  // namespace geom
