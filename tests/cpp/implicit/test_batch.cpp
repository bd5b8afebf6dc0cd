// Parallel batch evaluation: equal to the single-threaded evaluators for any
// number of threads, sizes checked.
#include <vector>

#include <geom/implicit/implicit.hpp>

#include "implicit_helpers.hpp"

using namespace geom;

TEST_CASE("evaluate_parallel and gradient_parallel equal the evaluators", "[implicit]") {
  const Solid part = (box(vec3(2.0)) - sphere(1.3)) | cylinder(0.4, 3.0) | gyroid(0.7, 0.1) & sphere(0.5);
  const Tape tape = compile(part.field());
  for (std::size_t n : {std::size_t(0), std::size_t(7), std::size_t(4096), std::size_t(50001)}) {
    const auto pts = test::random_points(n, -2, 2);
    std::vector<double> ref(n), v(n), gv(n);
    std::vector<vec3> gref(n), g(n);
    PointEvaluator(tape).eval(pts, ref);
    GradientEvaluator(tape).eval(pts, {}, gref);
    for (int threads : {0, 1, 2, 3}) {
      evaluate_parallel(tape, pts, v, threads);
      for (std::size_t i = 0; i < n; ++i) REQUIRE(v[i] == ref[i]);
      gradient_parallel(tape, pts, gv, g, threads);
      for (std::size_t i = 0; i < n; ++i) {
        REQUIRE(gv[i] == Approx(ref[i]).epsilon(1e-14).margin(1e-14));
        REQUIRE(g[i] == gref[i]);
      }
      gradient_parallel(tape, pts, {}, g, threads);
      for (std::size_t i = 0; i < n; ++i) REQUIRE(g[i] == gref[i]);
    }
  }
}

TEST_CASE("batch evaluation errors", "[implicit]") {
  const Tape tape = compile(sphere(1.0).field());
  std::vector<vec3> pts(5);
  std::vector<double> out(4), ok(5);
  std::vector<vec3> g(5), gbad(3);
  CHECK_GEOM_ERROR(evaluate_parallel(tape, pts, out), InvalidArgument,
                   "evaluate_parallel: out has 4 entries for 5 points");
  CHECK_GEOM_ERROR(evaluate_parallel(tape, pts, ok, -2), InvalidArgument,
                   "evaluate_parallel: threads must be >= 0, got -2");
  CHECK_GEOM_ERROR(gradient_parallel(tape, pts, out, g), InvalidArgument,
                   "gradient_parallel: outputs must have one entry per point (5 points, 4 values, 5 gradients)");
  CHECK_GEOM_ERROR(gradient_parallel(tape, pts, {}, gbad), InvalidArgument,
                   "gradient_parallel: outputs must have one entry per point (5 points, 0 values, 3 gradients)");
  CHECK_GEOM_ERROR(gradient_parallel(tape, pts, {}, g, -1), InvalidArgument,
                   "gradient_parallel: threads must be >= 0, got -1");
  CHECK_GEOM_ERROR(evaluate_parallel(Tape(), pts, ok, 1), InvalidArgument, "PointEvaluator: empty tape");
}
