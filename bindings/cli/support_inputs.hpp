#pragma once
// Inputs of geom info / check: mesh files, or scene files meshed on the fly.
#include <string>
#include <vector>

#include <geom/core/progress.hpp>
#include <geom/mesh/mesh.hpp>

#include "support.hpp"

namespace cli {

struct NamedMesh {
  std::string name;  ///< the file for a mesh file, the object for a scene
  std::string kind;  ///< "mesh", or the scene object's kind
  geom::Mesh mesh;
  /// STL files: the facets (0-based, in file order) with two equal corners,
  /// which welding drops from `mesh`; a defect of the file all the same.
  std::vector<std::size_t> collapsed_facets;
};

struct InputOptions {
  std::string object;  ///< only this scene object
  double cell = 0.0;
  int resolution = 0;
  int threads = 0;
  geom::CancelToken cancel;
  ProgressBar* bar = nullptr;
};

/// The arguments naming a mesh-or-scene input, shared by info, check and
/// render: FILE, --object, --cell, --resolution, --threads.
struct InputArgs {
  std::string input, object;
  double cell = 0.0;
  int resolution = 0;
  int threads = 0;
  /// The options of read_meshes, cancelled by `cancel`, reporting to `bar`.
  [[nodiscard]] InputOptions options(const geom::CancelToken& cancel, ProgressBar* bar) const;
};

/// Register the InputArgs options on a subcommand.
void add_input_options(CLI::App* sub, InputArgs& args);

/// True for scene files (.json).
[[nodiscard]] bool is_scene_path(const std::string& path);

/// The mesh of a mesh file, or the meshes of a scene's objects.
/// @throws geom::Error as load_mesh / Scene::load / mesh_object.
[[nodiscard]] std::vector<NamedMesh> read_meshes(const std::string& path, const InputOptions& options);

#ifdef LIBGEOM_HAS_scene
/// The scene part of read_meshes (support_scene_inputs.cpp).
[[nodiscard]] std::vector<NamedMesh> read_scene_meshes(const std::string& path, const InputOptions& options);
#endif

}  // namespace cli
