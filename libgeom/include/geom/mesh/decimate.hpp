#pragma once
/// @file
/// Mesh simplification (OpenMesh Decimater with a quadric error module) and
/// smoothing (Laplacian, Taubin).

#include <cstddef>

#include <geom/core/progress.hpp>
#include <geom/mesh/mesh.hpp>

namespace geom {

/// Options for decimate().
struct DecimateOptions {
  /// Maximum geometric error of a collapse: the quadric distance bound, in
  /// model units (infinite = only target_triangles limits).
  double max_error = 1e-3;
  /// Stop at this many triangles (0: as few as max_error allows).
  std::size_t target_triangles = 0;
  /// Forbid collapses that flip a triangle normal by more than this angle in
  /// degrees (keeps thin features from folding over).
  double max_normal_deviation = 60.0;
  /// Keep boundary vertices in place (open meshes).
  bool preserve_boundary = true;
  ProgressFn progress;
  CancelToken cancel;
};

/// Simplify by edge collapses in order of quadric error. Each collapse is
/// checked for topology (link condition), so a closed manifold stays closed
/// and manifold and the genus does not change. Normals are recomputed if the
/// input had normals; uvs are dropped.
/// @throws Error(InvalidArgument) for a negative max_error or an invalid mesh;
/// Error(InvalidTopology) if the mesh is not edge-manifold (OpenMesh cannot
/// represent it); Error(Cancelled).
[[nodiscard]] Mesh decimate(const Mesh& mesh, const DecimateOptions& options = {});

enum class SmoothMethod {
  Laplacian,  ///< uniform umbrella operator, step lambda (shrinks)
  Taubin,     ///< alternating lambda / mu steps (lambda|mu) without shrinking
};

/// Options for smooth().
struct SmoothOptions {
  SmoothMethod method = SmoothMethod::Taubin;
  int iterations = 10;
  double lambda = 0.5;
  double mu = -0.53;  ///< Taubin only; must satisfy mu < -lambda < 0
  bool preserve_boundary = true;  ///< boundary vertices stay fixed
};

/// Smooth vertex positions (connectivity unchanged, so closedness and
/// manifoldness are kept). Normals are recomputed if present. O(iterations ·
/// (n + m)). @throws Error(InvalidArgument) for iterations < 0, lambda not in
/// (0, 1], Taubin with mu >= -lambda, or an invalid mesh.
[[nodiscard]] Mesh smooth(const Mesh& mesh, const SmoothOptions& options = {});

}  // namespace geom
