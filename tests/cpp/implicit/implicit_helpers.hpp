#pragma once
// Helpers shared by the implicit tests: one check that runs every evaluator
// (point single/batch/SoA/parallel, interval at a point box, gradient value,
// DAG walker)
// on the same points, finite differences, and dense box sampling.

#include <cmath>
#include <limits>
#include <vector>

#include <geom/implicit/implicit.hpp>

#include "support/test_support.hpp"

namespace test {

/// Same double, treating NaN == NaN.
inline bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

/// True when v lies in iv; a NaN value is accepted only by the whole line.
inline bool encloses(const geom::Interval& iv, double v) {
  if (std::isnan(v)) return iv.lo == -INFINITY && iv.hi == INFINITY;
  return iv.lo <= v && v <= iv.hi;
}

/// Random points in the cube [lo, hi]^3.
inline std::vector<geom::vec3> random_points(std::size_t n, double lo, double hi) {
  std::vector<geom::vec3> p(n);
  for (auto& q : p) q = uniform3(lo, hi);
  return p;
}

/// Points of a box: a k×k×k lattice including the faces, plus random points.
inline std::vector<geom::vec3> box_samples(const geom::Box3& b, int k = 6, int extra = 64) {
  std::vector<geom::vec3> p;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      for (int l = 0; l < k; ++l) {
        const geom::vec3 t(double(i) / (k - 1), double(j) / (k - 1), double(l) / (k - 1));
        p.push_back(b.min + t * (b.max - b.min));
      }
  for (int i = 0; i < extra; ++i) {
    const geom::vec3 t(uniform(0, 1), uniform(0, 1), uniform(0, 1));
    p.push_back(b.min + t * (b.max - b.min));
  }
  return p;
}

/// Central-difference gradient of a compiled field.
inline geom::vec3 central_gradient(geom::PointEvaluator& ev, const geom::vec3& p, double h) {
  geom::vec3 g;
  for (int k = 0; k < 3; ++k) {
    geom::vec3 a = p, b = p;
    a[k] += h;
    b[k] -= h;
    g[k] = (ev.eval(a) - ev.eval(b)) / (2 * h);
  }
  return g;
}

struct EvaluatorReport {
  std::size_t gradient_checked = 0;  // points away from kinks
};

/// Runs every evaluator on `field` at `points` and checks that they agree:
/// single, batch and SoA point values are bit-identical; the DAG walker and
/// the gradient evaluator's value agree to rounding; the interval at the
/// degenerate box [p, p] contains the value; the gradient matches central
/// differences wherever the field is smooth within 1e-4 of p.
inline EvaluatorReport check_evaluators(const geom::Expr& field,
                                        const std::vector<geom::vec3>& points,
                                        double grad_tol = 1e-5) {
  using namespace geom;
  const Tape tape = compile(field);
  PointEvaluator pe(tape);
  IntervalEvaluator ie(tape);
  GradientEvaluator ge(tape);
  const std::size_t n = points.size();
  std::vector<double> batch(n), soa(n), gvals(n);
  std::vector<vec3> grads(n);
  pe.eval(points, batch);
  std::vector<double> xs(n), ys(n), zs(n);
  for (std::size_t i = 0; i < n; ++i) {
    xs[i] = points[i].x;
    ys[i] = points[i].y;
    zs[i] = points[i].z;
  }
  pe.eval(xs.data(), ys.data(), zs.data(), soa.data(), n);
  ge.eval(points, gvals, grads);
  std::vector<double> par(n);
  evaluate_parallel(tape, points, par, 0);
  EvaluatorReport rep;
  for (std::size_t i = 0; i < n; ++i) {
    const vec3& p = points[i];
    INFO("field at (" << p.x << ", " << p.y << ", " << p.z << ")");
    const double v = pe.eval(p);
    REQUIRE(same(v, batch[i]));
    REQUIRE(same(v, soa[i]));
    REQUIRE(same(v, par[i]));
    const double walk = field.evaluate(p);
    REQUIRE((same(v, walk) || std::fabs(v - walk) <= 1e-12 * (1 + std::fabs(v))));
    REQUIRE((same(v, gvals[i]) || std::fabs(v - gvals[i]) <= 1e-12 * (1 + std::fabs(v))));
    const Interval iv = ie.eval(Box3(p, p));
    REQUIRE(encloses(iv, v));
    if (std::isfinite(v) && std::isfinite(iv.lo) && std::isfinite(iv.hi))
      REQUIRE(iv.hi - iv.lo <= 1e-9 * (1 + std::fabs(v)));
    double gv = 0;
    const vec3 g1 = ge.gradient(p, &gv);
    REQUIRE(glm::length(g1 - grads[i]) == 0.0);
    // Smooth near p: the gradient barely changes over a 1e-4 neighbourhood.
    bool smooth = std::isfinite(v) && std::isfinite(glm::length(g1));
    const double h = 1e-4;
    for (int k = 0; k < 3 && smooth; ++k)
      for (double s : {-1.0, 1.0}) {
        vec3 q = p;
        q[k] += s * h;
        const vec3 gq = ge.gradient(q);
        if (!(glm::length(gq - g1) <= 1e-2 * (1 + glm::length(g1)))) smooth = false;
      }
    if (!smooth) continue;
    const vec3 fd = central_gradient(pe, p, 1e-6);
    INFO("gradient (" << g1.x << ", " << g1.y << ", " << g1.z << ") vs differences (" << fd.x
                      << ", " << fd.y << ", " << fd.z << ")");
    REQUIRE(glm::length(fd - g1) <= grad_tol * (1 + glm::length(g1) + std::fabs(v)));
    ++rep.gradient_checked;
  }
  return rep;
}

}  // namespace test
