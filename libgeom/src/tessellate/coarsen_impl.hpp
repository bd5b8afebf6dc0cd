#pragma once
// Adaptive coarsening of a tessellated surface against its field: half-edge
// collapses (shortest first) that keep every new triangle within max_error of
// the true surface (|f| / |∇f| at sample points) and the surface points they
// replace within max_error of the new triangles, keep sharp feature lines
// and corners, never flip a normal and keep the mesh closed and 2-manifold
// (OpenMesh's link condition).

#include <cstddef>
#include <vector>

#include <geom/core/progress.hpp>
#include <geom/implicit/tape.hpp>
#include <geom/mesh/mesh.hpp>

#include "brick_impl.hpp"

namespace geom::detail {

struct CoarsenOptions {
  double max_error = 0.0;      ///< > 0: distance bound to the true surface
  double max_edge = 0.0;       ///< > 0: no edge longer than this is created
  double cos_feature = 0.866;  ///< dihedral cosine below which an edge is sharp
  double cos_normal = 0.866;   ///< a collapse may turn a triangle's normal by at most acos of this
  /// Finest cell: error samples are evaluated with the tape simplified for
  /// the smallest aligned cube of 8·cell·2^L that holds the new triangles.
  double cell = 0.0;
};

struct CoarsenStats {
  std::size_t collapses = 0;
  std::size_t rejected_error = 0;
  int passes = 0;
};

/// The coarsened mesh (normals not set). `tape` is the field the mesh
/// approximates; vertices with locked[i] != 0 never move (may be null).
/// `carried` (may be null): per triangle, surface points it answers for
/// (fine vertices the flat nodes dropped); a collapse must keep them, and
/// the vertices it removes, within the limit of its new triangles.
/// Cancellation via `progress`.
[[nodiscard]] Mesh coarsen(const Mesh& mesh, const Tape& tape, const CoarsenOptions& options,
                           ProgressReporter& progress, CoarsenStats* stats = nullptr,
                           const std::vector<char>* locked = nullptr, const Carried* carried = nullptr);

/// coarsen() with the guarantee kept: the result is checked for
/// self-intersections and duplicate triangles (CGAL, exact predicates) and
/// for components turned inside out; the fine vertices around offending
/// triangles (components) are locked and the coarsening redone (up to 3
/// times), and `fallback` (default: the input mesh) is returned if that does
/// not clear them, or if OpenMesh refuses the input (then *fell_back =
/// true). `cell` sizes the locked neighbourhoods.
[[nodiscard]] Mesh coarsen_checked(const Mesh& mesh, const Tape& tape, const CoarsenOptions& options,
                                   double cell, ProgressReporter& progress, CoarsenStats* stats = nullptr,
                                   const Mesh* fallback = nullptr, bool* fell_back = nullptr,
                                   const Carried* carried = nullptr);

}  // namespace geom::detail
