#pragma once
/// @file
/// geom::Scene: a JSON document of named objects — implicit solids (CSG
/// trees over every primitive, transform, operator and blend of the implicit
/// module, fields written as expressions over x, y, z), B-spline/Bezier
/// surfaces and subdivision cages — each with its meshing settings. The
/// format is described in docs/scene-format.md and docs/scene.schema.json.
///
/// Loading checks everything and never crashes: malformed JSON, wrong types,
/// unknown keys and nodes, out-of-range values, missing files, cyclic
/// references and expression syntax errors throw Error with a message of the
/// form `part.json:7:21: /objects/0/solid/difference/1/cylinder/radius:
/// expected a positive number, got -4` (file, line and column of the bad
/// value, its JSON pointer, what was expected).

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/progress.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/procedural/terrain.hpp>
#include <geom/subdiv/subdivision_surface.hpp>
#include <geom/surface/bspline_surface.hpp>

namespace geom {

/// How an object is meshed (the "mesh" member of an object). Zero / empty
/// fields are unset and fall back to the defaults of the meshing call.
struct SceneMeshSettings {
  double cell = 0.0;      ///< solids: lattice cell edge (> 0), or 0
  int resolution = 0;     ///< solids: cells along the longest axis, or 0
  Box3 bounds;            ///< solids: region to mesh; empty = from the solid
  double tolerance = 0.0; ///< surfaces: chord tolerance, or 0 (1e-3 of the diagonal)
  double angle = 0.0;     ///< surfaces: normal angle tolerance in degrees, or 0 (none)
};

enum class SceneObjectKind { Solid, Surface, Subdivision, Terrain };

/// Name of a kind: "solid", "surface", "subdivision", "terrain".
[[nodiscard]] std::string_view to_string(SceneObjectKind kind) noexcept;

/// A terrain object: generated (midpoint displacement or fBm) when meshed,
/// optionally closed into a slab (terrain_slab) with its base at slab_base,
/// or slab_thickness below the lowest point.
struct SceneTerrain {
  enum class Method { Midpoint, Fbm };
  Method method = Method::Midpoint;
  MidpointTerrainOptions midpoint;
  FbmTerrainOptions fbm;
  std::optional<double> slab_base;
  std::optional<double> slab_thickness;
};

/// One object of a scene: exactly one of `solid`, `surface`, `subdivision`
/// or `terrain` is set, as `kind` says.
struct SceneObject {
  std::string name;
  SceneObjectKind kind = SceneObjectKind::Solid;
  std::optional<Solid> solid;
  std::optional<BSplineSurface> surface;  ///< Bezier patches are stored as B-splines
  std::optional<SubdivisionSurface> subdivision;
  std::optional<SceneTerrain> terrain;
  int subdivision_levels = 3;    ///< uniform refinement levels
  bool subdivision_limit = true; ///< refined vertices pushed to the limit surface
  SceneMeshSettings mesh;
  /// Where the object was defined, "part.json:5:5: /objects/0" (for messages).
  std::string location;
};

/// Overrides and controls for meshing a scene object (command-line options
/// take precedence over the object's own settings).
struct SceneMeshOptions {
  double cell = 0.0;   ///< > 0 overrides cell and resolution of the object
  int resolution = 0;  ///< > 0 overrides cell and resolution of the object
  Box3 bounds;         ///< non-empty overrides the object's bounds
  int threads = 0;     ///< 0 = all cores
  bool features = false;  ///< feature-preserving tessellation of solids (TessellateSettings::features)
  double feature_angle = 0.5235987755982988;  ///< radians
  double max_error = 0.0;  ///< > 0: adaptive resolution of solids (TessellateSettings::max_error)
  double max_cell = 0.0;   ///< with max_error: longest edge (TessellateSettings::max_cell)
  bool remove_fragments = true;  ///< TessellateSettings::remove_fragments
  ProgressFn progress;
  CancelToken cancel;
};

/// Statistics of one meshing call (solids fill the lattice fields).
struct SceneMeshStats {
  double cell = 0.0;
  int nx = 0, ny = 0, nz = 0;
  Box3 bounds;
  bool clipped = false;
  std::string summary;  ///< one line from the tessellator, empty otherwise
};

/// Default resolution (cells along the longest axis) when neither the object
/// nor the options give a cell or a resolution.
inline constexpr int kDefaultSceneResolution = 128;

/// Mesh one object: solids by tessellate() with the merged settings;
/// surfaces by adaptive tessellation; subdivision surfaces by uniform
/// refinement. @throws Error(InvalidArgument) for an unbounded solid without
/// bounds (naming the object's location), Error(Cancelled).
[[nodiscard]] Mesh mesh_object(const SceneObject& object, const SceneMeshOptions& options = {},
                               SceneMeshStats* stats = nullptr);

/// The region a solid object will be meshed in with these options (the
/// override, the object's bounds, or its interval bounds) and the cell size,
/// without meshing. @throws Error as mesh_object for unbounded solids.
struct SceneLattice {
  Box3 bounds;
  double cell = 0.0;
  int nx = 0, ny = 0, nz = 0;
};
[[nodiscard]] SceneLattice solid_lattice(const SceneObject& object, const SceneMeshOptions& options = {});

/// A parsed scene document. Immutable value type (copies share the document).
class Scene {
 public:
  /// An empty scene (no objects, units "mm").
  Scene();

  /// Read a scene file; relative cage paths are resolved against its folder.
  /// @throws Error(Io) if the file cannot be read or is not JSON,
  /// Error(InvalidArgument) for an invalid document (see the file comment).
  [[nodiscard]] static Scene load(const std::string& path);
  /// Parse a scene from text; `source` names it in messages and relative
  /// paths are resolved against `base_dir`.
  [[nodiscard]] static Scene parse(std::string_view text, const std::string& source = "<scene>",
                                   const std::string& base_dir = ".");

  /// The document as JSON text (cage paths relative to `base_dir` when
  /// given, absolute otherwise).
  [[nodiscard]] std::string to_json(int indent = 2, const std::string& base_dir = "") const;
  /// Write the document atomically (temporary file + rename); it loads back
  /// to the same geometry. @throws Error(Io).
  void save(const std::string& path) const;

  [[nodiscard]] const std::vector<SceneObject>& objects() const noexcept;
  [[nodiscard]] const std::string& units() const noexcept;
  /// @throws Error(InvalidArgument) naming the unknown object and the known ones.
  [[nodiscard]] const SceneObject& object(std::string_view name) const;

  /// A new scene with one more solid object, written to the document as the
  /// solid's expression DAG (shared subexpressions stay shared).
  /// @throws Error(InvalidArgument) for an empty, invalid or duplicate name.
  [[nodiscard]] Scene add(const std::string& name, const Solid& solid,
                          const SceneMeshSettings& mesh = {}) const;

  struct Impl;

 private:
  explicit Scene(std::shared_ptr<const Impl> impl);
  std::shared_ptr<const Impl> impl_;
};

/// Parse an expression over x, y, z: numbers, x y z pi, + - * / ^ (constant
/// exponents), unary minus, parentheses and the functions min max abs sqrt
/// sin cos exp log atan2 pow clamp square length.
/// @throws Error(InvalidArgument) "expression: column N: ..." on a syntax error.
[[nodiscard]] Expr parse_expression(std::string_view text);

}  // namespace geom
