#pragma once
/// @file
/// Parallel batch evaluation of a compiled field over many points: the points
/// are split into fixed chunks, each evaluated by the worker thread's own
/// evaluator over the shared tape (TBB). Every point is computed exactly as
/// PointEvaluator / GradientEvaluator compute it, so the results do not depend
/// on the number of threads.

#include <span>

#include <geom/core/types.hpp>
#include <geom/implicit/tape.hpp>

namespace geom {

/// out[i] = f(points[i]). `threads`: 0 uses every hardware thread, 1 only
/// the calling thread, n > 1 at most n threads.
/// @throws Error(InvalidArgument) if the sizes differ or threads < 0.
void evaluate_parallel(const Tape& tape, std::span<const vec3> points, std::span<double> out,
                       int threads = 0);

/// gradients[i] = ∇f(points[i]) and, unless `values` is empty,
/// values[i] = f(points[i]); threads as for evaluate_parallel().
/// @throws Error(InvalidArgument) if the sizes differ or threads < 0.
void gradient_parallel(const Tape& tape, std::span<const vec3> points, std::span<double> values,
                       std::span<vec3> gradients, int threads = 0);

}  // namespace geom
