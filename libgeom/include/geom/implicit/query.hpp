#pragma once
/// @file
/// Queries on solids: bounds from intervals, point classification, normals,
/// ray hits by interval root isolation, and mass properties by adaptive
/// octree integration.

#include <cstddef>
#include <span>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/progress.hpp>
#include <geom/core/types.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/implicit/tape.hpp>

namespace geom {

/// Tight bounds of a solid. `box` contains every point where the field may
/// be negative; `bounded` is false when the solid reaches the search limit
/// (|coordinate| = `limit`) in some direction: then the corresponding sides of
/// `box` are infinite.
struct SolidBounds {
  Box3 box;
  bool bounded = true;
};

/// Bounds from interval arithmetic: repeated octree refinement (to `depth`
/// levels per round) of the structural hint clipped to [−limit, limit]³,
/// keeping cells where the field may be negative, until the box stops
/// shrinking. Conservative: the true solid is always inside `box`.
[[nodiscard]] SolidBounds solid_bounds(const Solid& solid, double limit = 1e6, int depth = 5);

enum class Classification { Inside, Outside, Boundary };
/// Inside (f < 0), outside or on the boundary: |f| / |∇f| <= tolerance.
[[nodiscard]] Classification classify(const Solid& solid, const vec3& p, double tolerance = 1e-9);
/// Unit outward normal ∇f/|∇f| (zero where the gradient vanishes).
[[nodiscard]] vec3 normal(const Solid& solid, const vec3& p);

/// First hit of a ray with the surface.
struct RayHit {
  bool hit = false;
  double t = 0.0;      ///< ray parameter: point = origin + t·direction
  vec3 point{0.0};
  vec3 normal{0.0};    ///< unit outward normal at the hit
};

struct RayHitSettings {
  double t_min = 0.0;
  double t_max = 1e300;  ///< clipped to the solid's bounds
  /// Accuracy of t, relative to |direction| (absolute length).
  double tolerance = 1e-10;
  /// Upper bound on interval subdivisions per ray (grazing rays).
  std::size_t max_steps = 100000;
};

/// Ray caster over one compiled tape (one per thread). First hit: the
/// smallest t in [t_min, t_max] where the field changes sign or touches zero,
/// isolated by interval bisection along the ray (rigorous: no crossing is
/// skipped, however thin the feature), then refined by bisection/secant on
/// the sign change; tangent (touching) rays are reported where the interval
/// enclosure shrinks onto a zero within tolerance.
class RayCaster {
 public:
  RayCaster(const Tape& tape, const Box3& bounds);
  [[nodiscard]] RayHit cast(const vec3& origin, const vec3& direction,
                            const RayHitSettings& settings = {});

 private:
  IntervalEvaluator interval_;
  PointEvaluator point_;
  GradientEvaluator gradient_;
  Box3 bounds_;
};

/// Batch ray hits: one RayHit per (origin, direction), in parallel.
[[nodiscard]] std::vector<RayHit> ray_hits(const Solid& solid, std::span<const vec3> origins,
                                           std::span<const vec3> directions,
                                           const RayHitSettings& settings = {});

/// Volume, centroid and inertia tensor (about the centroid, for unit density).
struct SolidMassProperties {
  double volume = 0.0;
  vec3 centroid{0.0};
  mat3 inertia{0.0};
  /// Estimated absolute error of the volume (difference of the last two
  /// refinement levels, which the adaptive scheme drives below tolerance).
  double volume_error = 0.0;
  int depth = 0;  ///< octree depth reached
};

struct MassSettings {
  /// Requested relative accuracy of the volume.
  double tolerance = 1e-3;
  int max_depth = 9;
  /// Bounds to integrate over; default: solid_bounds().
  Box3 bounds;
  ProgressFn progress;
  CancelToken cancel;
};

/// Adaptive octree integration: cells the interval evaluator proves inside
/// contribute exactly (moments of a box), cells proved outside nothing, and
/// boundary cells at the finest level are sampled on a 4×4×4 sub-grid.
/// @throws Error(InvalidArgument) for an unbounded solid without bounds.
[[nodiscard]] SolidMassProperties mass_properties(const Solid& solid, const MassSettings& settings = {});

}  // namespace geom
