// Parallel batch evaluation: fixed chunks over TBB, one evaluator per thread.
#include <geom/implicit/batch.hpp>

#include <string>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <geom/core/error.hpp>
#include "core/threads_impl.hpp"

namespace geom {

namespace {

// Enough points per task to amortize scheduling (a chunk is tens of
// microseconds of work for short tapes), few enough to balance two cores.
constexpr std::size_t kChunk = 16 * PointEvaluator::kBlock;

void check_threads(const char* where, int threads) {
  if (threads < 0)
    throw Error(ErrorCode::InvalidArgument,
                std::string(where) + ": threads must be >= 0, got " + std::to_string(threads));
}

template <class F>
void run_chunks(std::size_t n, int threads, F&& body) {
  if (threads == 1 || n <= kChunk) {
    body(std::size_t(0), n);
    return;
  }
  const auto loop = [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kChunk),
                      [&](const tbb::blocked_range<std::size_t>& r) { body(r.begin(), r.end()); },
                      tbb::simple_partitioner());
  };
  // More threads than TBB's default concurrency are not available (TBB
  // would only warn on stderr): use the default arena then.
  if (threads == 0 || threads >= tbb::this_task_arena::max_concurrency()) {
    loop();
  } else {
    tbb::task_arena arena(detail::arena_threads(threads));
    arena.execute(loop);
  }
}

}  // namespace

void evaluate_parallel(const Tape& tape, std::span<const vec3> points, std::span<double> out,
                       int threads) {
  check_threads("evaluate_parallel", threads);
  if (points.size() != out.size())
    throw Error(ErrorCode::InvalidArgument,
                "evaluate_parallel: out has " + std::to_string(out.size()) + " entries for " +
                    std::to_string(points.size()) + " points");
  tbb::enumerable_thread_specific<PointEvaluator> evaluators([&] { return PointEvaluator(tape); });
  run_chunks(points.size(), threads, [&](std::size_t b, std::size_t e) {
    evaluators.local().eval(points.subspan(b, e - b), out.subspan(b, e - b));
  });
}

void gradient_parallel(const Tape& tape, std::span<const vec3> points, std::span<double> values,
                       std::span<vec3> gradients, int threads) {
  check_threads("gradient_parallel", threads);
  if (gradients.size() != points.size() || (!values.empty() && values.size() != points.size()))
    throw Error(ErrorCode::InvalidArgument,
                "gradient_parallel: outputs must have one entry per point (" +
                    std::to_string(points.size()) + " points, " + std::to_string(values.size()) +
                    " values, " + std::to_string(gradients.size()) + " gradients)");
  tbb::enumerable_thread_specific<GradientEvaluator> evaluators(
      [&] { return GradientEvaluator(tape); });
  run_chunks(points.size(), threads, [&](std::size_t b, std::size_t e) {
    evaluators.local().eval(points.subspan(b, e - b),
                            values.empty() ? values : values.subspan(b, e - b),
                            gradients.subspan(b, e - b));
  });
}

}  // namespace geom
