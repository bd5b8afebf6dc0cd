#pragma once
/// @file
/// Mesh readers and writers: STL (binary, ASCII), OBJ, PLY (ASCII, binary
/// little/big endian), OFF, 3MF, glTF 2.0 (.gltf with embedded buffer, .glb).
///
/// Writers write a temporary file in the target folder and rename it over the
/// target, so a failure never leaves a partial file. Readers reject malformed
/// input with Error(Io) naming the file, the line (text formats) or byte
/// offset (binary formats) and what was wrong. Nothing is printed.

#include <span>
#include <string>
#include <string_view>

#include <geom/mesh/mesh.hpp>
#include <geom/mesh/polygon_mesh.hpp>

namespace geom {

/// File formats. Auto picks the format from the file extension when saving
/// (.stl → StlBinary, .obj, .ply → PlyBinary, .off, .3mf, .gltf, .glb) and,
/// when loading, from the extension or, for other extensions, the content.
enum class MeshFormat {
  Auto,
  StlBinary,
  StlAscii,
  Obj,
  PlyAscii,
  PlyBinary,           ///< binary little endian
  PlyBinaryBigEndian,
  Off,
  ThreeMF,
  Gltf,                ///< JSON with the buffer embedded as a data URI
  Glb,                 ///< binary glTF
};

/// Name of a format: "stl", "stl_ascii", "obj", "ply_ascii", "ply",
/// "ply_be", "off", "3mf", "gltf", "glb" ("auto" for Auto).
[[nodiscard]] std::string_view to_string(MeshFormat format) noexcept;
/// Inverse of to_string (case-insensitive; also accepts "stl_binary",
/// "ply_binary", "ply_le").
/// @throws Error(InvalidArgument) naming the unknown name and the known ones.
[[nodiscard]] MeshFormat mesh_format_from_string(std::string_view name);
/// Format implied by a path's extension (case-insensitive).
/// @throws Error(InvalidArgument) if the extension is missing or unknown.
[[nodiscard]] MeshFormat mesh_format_from_path(const std::string& path);

/// Options for save_mesh.
struct SaveOptions {
  MeshFormat format = MeshFormat::Auto;
  /// Write per-vertex normals when the mesh has them (OBJ, PLY, glTF);
  /// STL always writes face normals.
  bool write_normals = true;
  /// Write uvs when the mesh has them (OBJ, PLY, glTF).
  bool write_uvs = true;
  /// Text formats write doubles with this many significant digits (17 round
  /// trips exactly); binary STL, 3MF and glTF are single precision by format.
  int precision = 17;
  /// Solid name (STL) / object name (3MF, glTF).
  std::string name = "libgeom";
  /// The mesh's length unit, as a scene's "units": "mm" (also when empty),
  /// "cm", "m", "um", "in", "ft" or "unitless" (taken as mm). 3MF files
  /// are written in millimetres (their default unit, and lib3mf's six
  /// decimals are then a nanometre), the coordinates scaled from this unit;
  /// the other formats carry no unit and write the coordinates as they are.
  std::string units;
};

/// Write a mesh. @throws Error(InvalidArgument) if the mesh fails validate()
/// or the format is unknown; Error(Io) if the file cannot be written (the
/// target is then unchanged); Error(Unsupported) for more than 2^32-1
/// triangles in binary STL.
void save_mesh(const Mesh& mesh, const std::string& path,
               MeshFormat format = MeshFormat::Auto);
void save_mesh(const Mesh& mesh, const std::string& path, const SaveOptions& options);

/// One named part of a multi-part file.
struct MeshPart {
  std::string name;
  const Mesh* mesh = nullptr;
};
/// True for the formats that hold several named parts in one file: OBJ
/// (`o` groups), ASCII STL (solid blocks), 3MF (objects with build items),
/// glTF/GLB (one mesh and node per part).
[[nodiscard]] bool format_has_parts(MeshFormat format) noexcept;
/// Write several meshes as the parts of one file (atomically), in order;
/// options.name is unused (each part has its own). Loading the file gives
/// the union of the parts. @throws Error(InvalidArgument) for no parts, a
/// null or invalid mesh, an empty or repeated name, or a format without
/// parts (format_has_parts); Error(Io) as save_mesh.
void save_mesh_parts(std::span<const MeshPart> parts, const std::string& path,
                     const SaveOptions& options = {});

/// Options for load_mesh.
struct LoadOptions {
  MeshFormat format = MeshFormat::Auto;  ///< Auto: by extension and content
  /// Merge vertices of equal position after reading STL (which stores three
  /// corners per triangle) so the result is indexed; tolerance below.
  bool weld_stl = true;
  double weld_tolerance = 0.0;
};

/// Read a mesh (polygon faces are triangulated). STL files may be ASCII or
/// binary whatever their header says (a binary file whose header starts with
/// "solid", leading whitespace, trailing bytes after the last triangle).
/// @throws Error(Io) naming the file and the line or byte offset for a
/// missing, empty, truncated or malformed file (bad counts, NaN or infinite
/// coordinates, indices out of range).
[[nodiscard]] Mesh load_mesh(const std::string& path, const LoadOptions& options = {});
[[nodiscard]] Mesh load_mesh(const std::string& path, MeshFormat format);

/// Read polygon faces as they are (no triangulation), for subdivision cages:
/// OBJ (v, vn, vt, f with v, v/t, v//n, v/t/n and negative indices; lines,
/// groups, materials ignored). Vertices split per distinct (v, vt, vn) only
/// when the file has per-corner normals or uvs that disagree; otherwise the
/// OBJ vertex numbering is kept.
/// @throws Error(Io) as load_mesh.
[[nodiscard]] PolygonMesh load_obj_polygons(const std::string& path);
/// Polygon faces from OFF or PLY as well as OBJ (chosen by extension).
[[nodiscard]] PolygonMesh load_polygons(const std::string& path);

/// Write a polygon mesh as OBJ, OFF or binary PLY (by extension), atomically.
/// @throws Error(Unsupported) for the triangle-only formats (STL, 3MF, glTF).
void save_polygons(const PolygonMesh& mesh, const std::string& path);

}  // namespace geom
