#pragma once
/// @file
/// geom::SubdivisionSurface: Catmull-Clark, Loop and bilinear subdivision of a
/// polygon control cage with creases and corners (OpenSubdiv inside): uniform
/// refinement, limit-surface evaluation and crack-free limit tessellation.

#include <cstdint>
#include <cstddef>
#include <memory>
#include <span>
#include <vector>

#include <geom/core/types.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/mesh/polygon_mesh.hpp>
#ifdef LIBGEOM_HAS_surface
#include <geom/surface/bspline_surface.hpp>
#endif

namespace geom {

/// Subdivision rules.
enum class SubdivScheme {
  CatmullClark,  ///< quads after one level; faces of any valence
  Loop,          ///< triangles only (a cage with another face throws)
  Bilinear,      ///< splits faces like Catmull-Clark but keeps positions on the cage
};

/// How boundary edges (edges with a single face) are treated.
enum class BoundaryInterpolation {
  None,           ///< boundary faces are dropped from the limit surface
  EdgeOnly,       ///< boundary edges are creases, boundary corners smooth
  EdgeAndCorner,  ///< boundary edges are creases, valence-2 corners stay sharp
};

/// Where face-varying data (uv) is interpolated linearly instead of smoothly
/// (OpenSubdiv's FVarLinearInterpolation, same order).
enum class UvInterpolation {
  None,          ///< smooth everywhere ("edge only")
  CornersOnly,   ///< linear at uv corners
  CornersPlus1,  ///< corners, plus the junctions of three or more uv regions
  CornersPlus2,  ///< CornersPlus1, plus sharp concave corners
  Boundaries,    ///< linear along uv seams and boundaries
  All,           ///< linear everywhere (the uv layout of the cage, refined)
};

/// How semi-sharp crease values decay from one level to the next.
enum class CreaseMethod {
  Uniform,  ///< sharpness - 1 per level (the RenderMan rule)
  Chaikin,  ///< Chaikin's averaging of neighbouring edge sharpness
};

/// Weights of the first refinement of triangles under Catmull-Clark.
enum class TriangleRule {
  CatmullClark,  ///< the plain Catmull-Clark weights
  Smooth,        ///< modified weights that round triangles better
};

/// Sharpness at or above which an edge or vertex is infinitely sharp.
inline constexpr double kInfinitelySharp = 10.0;

/// A sharp edge of the cage: the edge (v0, v1) and its sharpness: 0 smooth,
/// s in (0, 10) semi-sharp (sharp for about s levels), >= kInfinitelySharp
/// (including +inf) infinitely sharp.
struct Crease {
  index_t v0 = 0, v1 = 0;
  double sharpness = kInfinitelySharp;
};

/// A sharp vertex of the cage (same sharpness scale as Crease).
struct Corner {
  index_t vertex = 0;
  double sharpness = kInfinitelySharp;
};

/// A polygon control cage: faces of any valence, plus creases, corners, holes
/// and optional face-varying uv.
///
/// - `positions` n×3;
/// - `face_sizes` f entries, each >= 3;
/// - `face_indices` sum(face_sizes) indices into positions, face after face,
///   counter-clockwise seen from outside;
/// - `creases`, `corners`: sharpness tags; `holes`: faces to leave out of the
///   surface (they still shape their neighbours);
/// - `uvs` (optional) m×2 values with `uv_indices`, one per entry of
///   face_indices (face-varying: a vertex may have different uvs in
///   different faces, which is how seams are described).
///
/// A plain aggregate; SubdivisionSurface checks it.
struct SubdivCage {
  std::vector<vec3> positions;
  std::vector<index_t> face_sizes;
  std::vector<index_t> face_indices;
  std::vector<Crease> creases;
  std::vector<Corner> corners;
  std::vector<index_t> holes;
  std::vector<vec2> uvs;
  std::vector<index_t> uv_indices;

  [[nodiscard]] std::size_t num_vertices() const noexcept { return positions.size(); }
  [[nodiscard]] std::size_t num_faces() const noexcept { return face_sizes.size(); }

  /// The cage of a triangle mesh (its uvs, if any, become per-vertex uvs).
  /// @throws Error(InvalidArgument) if the mesh fails Mesh::validate().
  [[nodiscard]] static SubdivCage from_mesh(const Mesh& mesh);
  /// The cage of a polygon mesh (e.g. from load_obj_polygons). With `weld`,
  /// vertices at bit-identical positions become one cage vertex (readers
  /// split vertices along uv seams) and the uvs become face-varying.
  /// @throws Error(InvalidArgument) if the mesh fails PolygonMesh::validate().
  [[nodiscard]] static SubdivCage from_polygons(const PolygonMesh& mesh, bool weld = true);
  /// The faces that are not holes, as a polygon mesh (positions and faces
  /// only; creases and uvs have no place in it).
  [[nodiscard]] PolygonMesh to_polygons() const;
};

/// Options of a subdivision surface (OpenSubdiv's Sdc::Options, plus the
/// isolation depth used for limit evaluation).
struct SubdivOptions {
  SubdivScheme scheme = SubdivScheme::CatmullClark;
  BoundaryInterpolation boundary = BoundaryInterpolation::EdgeAndCorner;
  UvInterpolation uv_interpolation = UvInterpolation::CornersPlus1;
  CreaseMethod crease_method = CreaseMethod::Uniform;
  TriangleRule triangle_rule = TriangleRule::CatmullClark;
  /// Depth of adaptive refinement around extraordinary vertices and semi-sharp
  /// features for the limit patches (1..10). Near an extraordinary vertex the
  /// limit is represented by Gregory patches in a region of size ~2^-level.
  int isolation_level = 6;
};

/// Options of SubdivisionSurface::refine.
struct RefineOptions {
  /// Move the refined vertices onto the limit surface and give them limit
  /// normals (otherwise the positions of level N and no normals). Exact also
  /// with semi-sharp tags: the limit is taken at the level where they have
  /// decayed (uvs then stay the refined, not the limit, values).
  bool limit = false;
  /// Output per-vertex uvs when the cage has uvs. Vertices are duplicated
  /// along uv seams, so a closed cage with seams gives an open mesh there.
  bool uvs = true;
};

/// One limit sample: position, first derivatives along the face's (u, v)
/// and the unit normal (du × dv, outward for counter-clockwise faces).
struct LimitSample {
  vec3 position{0.0}, du{0.0}, dv{0.0}, normal{0.0};
};

/// Output buffers of a batch limit evaluation; each span is either empty
/// (not wanted) or has one entry per query point.
struct LimitOutput {
  std::span<vec3> positions{};
  std::span<vec3> du{};
  std::span<vec3> dv{};
  std::span<vec3> normals{};
};

#ifdef LIBGEOM_HAS_surface
/// A face of the cage whose limit surface is exactly one bicubic B-spline
/// patch: `surface` has degree 3 × 3, a 4 × 4 control grid (the face's
/// one-ring of cage vertices, point(i, j) with i along the face's u) and
/// uniform knots -3..4 in both directions, so its domain [0, 1]^2 is the
/// face's (u, v): surface.evaluate(u, v) == evaluate_limit(face, u, v).
struct RegularPatch {
  index_t face;
  BSplineSurface surface;
};
#endif

/// A subdivision surface over a polygon cage. Immutable; copies share the
/// cached topology and limit patches, and every method is safe to call from
/// several threads.
///
/// Parameterization of the limit surface: a face native to the scheme (a quad
/// under Catmull-Clark and bilinear, a triangle under Loop) has its own (u, v):
/// quad corners 0, 1, 2, 3 at (0,0), (1,0), (1,1), (0,1); triangle corners at
/// (0,0), (1,0), (0,1). Any other face (an n-gon, or a triangle under
/// Catmull-Clark) is split into n quads, one per corner: sub-face `corner` k
/// has (0,0) at vertex k, (1,0) at the midpoint of edge (k, k+1), (1,1) at
/// the face centre and (0,1) at the midpoint of edge (k-1, k).
class SubdivisionSurface {
 public:
  /// @throws Error(InvalidArgument) for an invalid cage: no faces, a face
  /// with fewer than 3 vertices, an index out of range, sizes that do not add
  /// up, a non-finite coordinate, a negative or NaN sharpness, a crease that
  /// is not an edge of the cage, uv indices that do not match.
  /// @throws Error(InvalidTopology) for Loop over a cage that has a face
  /// other than a triangle, or a cage OpenSubdiv cannot represent.
  explicit SubdivisionSurface(SubdivCage cage, SubdivOptions options = {});
  /// The same from a triangle mesh.
  explicit SubdivisionSurface(const Mesh& mesh, SubdivOptions options = {});

  [[nodiscard]] const SubdivCage& cage() const noexcept;
  [[nodiscard]] const SubdivOptions& options() const noexcept;
  [[nodiscard]] std::size_t num_vertices() const noexcept;
  [[nodiscard]] std::size_t num_faces() const noexcept;
  /// Number of distinct edges of the cage.
  [[nodiscard]] std::size_t num_edges() const noexcept;
  /// Whether face `face` is native to the scheme (a single (u, v) patch).
  /// @throws Error(DomainError) if face >= num_faces().
  [[nodiscard]] bool is_native_face(index_t face) const;

  /// Faces after `level` uniform refinements (hole faces included): Loop
  /// splits each triangle into 4 per level, Catmull-Clark and bilinear an
  /// n-gon into n quads at the first level and each quad into 4 after. For
  /// sizing a job before running it. @throws Error(DomainError) if level is
  /// outside [0, 10].
  [[nodiscard]] std::uint64_t refined_face_count(int level) const;
  /// The most faces a refinement may make (2^28: OpenSubdiv's indices are
  /// ints, and the refined levels take ~100 bytes per face): more is
  /// Error(InvalidArgument) rather than an exhausted memory.
  static constexpr std::uint64_t kMaxRefinedFaces = std::uint64_t{1} << 28;

  /// The cage after `level` uniform refinements, with the creases and corners
  /// of that level (their sharpness decayed), so that the refined cage has
  /// the same limit surface (exactly so for CreaseMethod::Uniform). Hole
  /// faces stay, listed in `holes`; uvs are refined. O(4^level · faces).
  /// @throws Error(DomainError) if level is outside [0, 10].
  [[nodiscard]] SubdivCage refine_cage(int level) const;

  /// Uniform refinement to `level` as a polygon mesh (quads for
  /// Catmull-Clark and bilinear from level 1, triangles for Loop; the cage's
  /// own faces at level 0), without hole faces; with options.limit the
  /// vertices are on the limit surface and have limit normals. Ready for OBJ.
  /// @throws Error(DomainError) if level is outside [0, 10].
  [[nodiscard]] PolygonMesh refine_polygons(int level, RefineOptions options = {}) const;

  /// Uniform refinement to `level` as a triangle mesh: refine_polygons with
  /// each quad (a, b, c, d) split into (a, b, c) and (a, c, d), larger faces
  /// into fans from their first vertex.
  /// @throws Error(DomainError) if level is outside [0, 10].
  [[nodiscard]] Mesh refine(int level, RefineOptions options = {}) const;

  /// Limit point at (face, u, v) of sub-face `corner` (0 for native faces).
  /// @throws Error(DomainError) for a face, corner or (u, v) out of range:
  /// u, v in [0, 1], and u + v <= 1 on a Loop triangle.
  [[nodiscard]] LimitSample evaluate_limit(index_t face, double u, double v,
                                           index_t corner = 0) const;
  /// Batch form: point i is (faces[i], u[i], v[i]) of sub-face corners[i]
  /// (corners empty: all 0). Runs in parallel. O(16–32) per point after the
  /// patch table is built (once, on the first call).
  /// @throws Error(InvalidArgument) if the spans do not have equal sizes,
  /// Error(DomainError) as evaluate_limit for the lowest-numbered bad point
  /// (the outputs of the other points are then unspecified).
  void evaluate_limit(std::span<const index_t> faces, std::span<const double> u,
                      std::span<const double> v, const LimitOutput& out,
                      std::span<const index_t> corners = {}) const;

  /// Triangle mesh of the limit surface: every face (every sub-face of a
  /// non-native face) is sampled on a uniform grid with `per_face` segments
  /// per edge (per_face / 2 per sub-face edge, so per_face must be even when
  /// the cage has non-native faces). Samples on cage vertices and edges are
  /// shared between faces, so a closed cage gives a closed mesh without
  /// cracks. Normals are limit normals.
  /// @throws Error(InvalidArgument) if per_face < 1, or odd with non-native faces.
  [[nodiscard]] Mesh tessellate(int per_face) const;

#ifdef LIBGEOM_HAS_surface
  /// The regular faces as bicubic B-spline patches (Catmull-Clark only; an
  /// empty list for Loop and bilinear): quads whose four vertices are
  /// interior, smooth and of valence 4, with every neighbouring face a quad,
  /// no sharp tag in the one-ring and no hole. Other faces (near
  /// extraordinary vertices, creases or boundaries) are left out. Adjacent
  /// patches join with C2 continuity. Builds the limit patches on first use.
  [[nodiscard]] std::vector<RegularPatch> regular_patches() const;
#endif

  struct Impl;

 private:
  std::shared_ptr<const Impl> impl_;
};

}  // namespace geom
