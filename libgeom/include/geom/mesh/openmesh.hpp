#pragma once
/// @file
/// Conversion between geom::Mesh and OpenMesh. This is the one public header
/// that exposes a third-party type (OpenMesh), on purpose: CAD tools hand the
/// result to OpenMesh code. Including it requires OpenMesh's headers, and the
/// consumer links OpenMeshCore itself.

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <geom/mesh/mesh.hpp>

namespace geom {

/// Traits of geom::TriMesh: double-precision points and normals, per-vertex
/// normals and 2D texture coordinates always allocated, face normals too.
struct TriMeshTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  using TexCoord2D = OpenMesh::Vec2d;
  VertexAttributes(OpenMesh::Attributes::Normal | OpenMesh::Attributes::TexCoord2D |
                   OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Normal | OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::PrevHalfedge);
};
/// OpenMesh triangle mesh with double precision.
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<TriMeshTraits>;

/// Mesh → TriMesh, vertex i becoming vertex handle i, triangle t face handle
/// t; normals and uvs copied when present (face normals computed).
/// O(n + m); about 0.3 s for 1M triangles.
/// @throws Error(InvalidArgument) if mesh fails validate();
/// Error(InvalidTopology) naming the first triangle OpenMesh rejects (a
/// complex edge with more than two triangles, or a non-manifold vertex).
[[nodiscard]] TriMesh to_openmesh(const Mesh& mesh);

/// TriMesh → Mesh (deleted elements skipped, garbage not required to be
/// collected). Normals copied when `with_normals` and the mesh has vertex
/// normals, uvs when it has texture coordinates.
[[nodiscard]] Mesh from_openmesh(const TriMesh& mesh, bool with_normals = true,
                                 bool with_uvs = true);

}  // namespace geom
