// Lattice noise: determinism, period, range and Lipschitz bounds, continuity,
// interval enclosures over boxes, exact gradients, and agreement of every
// evaluator (tape, DAG walker, scalar functions).
#include <cmath>
#include <vector>

#include "implicit_helpers.hpp"

using namespace geom;

namespace {

constexpr NoiseKind kKinds[2] = {NoiseKind::Value, NoiseKind::Gradient};

const char* kind_name(NoiseKind k) { return k == NoiseKind::Value ? "value" : "gradient"; }

}  // namespace

TEST_CASE("noise is deterministic for a seed and depends on it", "[noise]") {
  for (NoiseKind kind : kKinds) {
    INFO(kind_name(kind));
    int differ = 0;
    for (int i = 0; i < 200; ++i) {
      const vec3 p = test::uniform3(-50, 50);
      CHECK(noise(p, kind, 7) == noise(p, kind, 7));
      differ += noise(p, kind, 7) != noise(p, kind, 8) ? 1 : 0;
    }
    CHECK(differ > 190);
  }
}

TEST_CASE("noise repeats with the lattice period 64 on every axis", "[noise]") {
  for (NoiseKind kind : kKinds) {
    for (int i = 0; i < 300; ++i) {
      const vec3 p = test::uniform3(-20, 20);
      const double v = noise(p, kind, 3);
      for (int a = 0; a < 3; ++a) {
        vec3 q = p;
        q[a] += kNoisePeriod;
        CHECK(noise(q, kind, 3) == Approx(v).margin(1e-12));
        q[a] -= 2.0 * kNoisePeriod;
        CHECK(noise(q, kind, 3) == Approx(v).margin(1e-12));
      }
      // Not periodic with a shorter period.
    }
    int same32 = 0;
    for (int i = 0; i < 100; ++i) {
      const vec3 p = test::uniform3(0, 30);
      same32 += std::fabs(noise(p, kind) - noise(p + vec3(32, 0, 0), kind)) < 1e-9 ? 1 : 0;
    }
    CHECK(same32 < 5);
  }
}

TEST_CASE("lattice values: value noise interpolates them, gradient noise vanishes there", "[noise]") {
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j) {
      const vec3 p(i, j, 2 * i - j);
      CHECK(noise(p, NoiseKind::Gradient, 5) == 0.0);
      const double v = noise(p, NoiseKind::Value, 5);
      CHECK(v >= -1.0);
      CHECK(v < 1.0);
      // Trilinear: the midpoint of a lattice edge is the mean of its ends.
      const double w = noise(p + vec3(1, 0, 0), NoiseKind::Value, 5);
      CHECK(noise(p + vec3(0.5, 0, 0), NoiseKind::Value, 5) == Approx(0.5 * (v + w)).margin(1e-15));
    }
}

TEST_CASE("noise ranges and Lipschitz constants stay within the documented bounds", "[noise]") {
  double max_val[2] = {0, 0}, max_grad[2] = {0, 0};
  for (int i = 0; i < 200000; ++i) {
    const vec3 p = test::uniform3(-64, 64);
    for (int k = 0; k < 2; ++k) {
      vec3 g;
      const double v = noise(p, g, kKinds[k], 11);
      max_val[k] = std::max(max_val[k], std::fabs(v));
      max_grad[k] = std::max(max_grad[k], glm::length(g));
    }
  }
  CHECK(max_val[0] <= 1.0);
  CHECK(max_val[0] > 0.9);  // the values use the whole range
  CHECK(max_val[1] <= kPerlinBound);
  CHECK(max_val[1] > 0.7);
  CHECK(max_grad[0] <= kValueNoiseLipschitz);
  CHECK(max_grad[1] <= kPerlinLipschitz);
  CHECK(max_grad[1] > 1.0);
}

TEST_CASE("noise is continuous across lattice cell faces", "[noise]") {
  for (NoiseKind kind : kKinds) {
    for (int i = 0; i < 200; ++i) {
      vec3 p = test::uniform3(-10, 10);
      const int a = i % 3;
      p[a] = std::round(p[a]);
      vec3 lo = p, hi = p;
      lo[a] -= 1e-9;
      hi[a] += 1e-9;
      CHECK(noise(lo, kind, 2) == Approx(noise(hi, kind, 2)).margin(1e-7));
    }
  }
}

TEST_CASE("noise gradients match finite differences", "[noise]") {
  for (NoiseKind kind : kKinds) {
    INFO(kind_name(kind));
    for (int i = 0; i < 300; ++i) {
      vec3 p = test::uniform3(-10, 10);
      // Value noise is only C0 across cell faces: stay inside a cell.
      for (int a = 0; a < 3; ++a) {
        const double f = p[a] - std::floor(p[a]);
        if (f < 0.01 || f > 0.99) p[a] += 0.05;
      }
      vec3 g;
      (void)noise(p, g, kind, 4);
      const double h = 1e-6;
      for (int a = 0; a < 3; ++a) {
        vec3 q = p, r = p;
        q[a] += h;
        r[a] -= h;
        const double fd = (noise(q, kind, 4) - noise(r, kind, 4)) / (2 * h);
        CHECK(g[a] == Approx(fd).margin(1e-6));
      }
    }
  }
}

TEST_CASE("tape evaluators agree with the scalar noise functions", "[noise]") {
  const Expr px = x() * 1.3 + Expr(0.2), py = y() - z() * 0.5, pz = z() * 2.0;
  for (NoiseKind kind : kKinds) {
    INFO(kind_name(kind));
    const Expr t = turbulence(px, py, pz, 5, kind, 9);
    const Expr f = fbm(px, py, pz, 4, 2.1, 0.45, kind, 9);
    PointEvaluator et(compile(t)), ef(compile(f));
    for (int i = 0; i < 200; ++i) {
      const vec3 p = test::uniform3(-5, 5);
      const vec3 q(1.3 * p.x + 0.2, p.y - 0.5 * p.z, 2.0 * p.z);
      CHECK(et.eval(p) == Approx(turbulence(q, 5, kind, 9)).margin(1e-12));
      CHECK(ef.eval(p) == Approx(fbm(q, 4, 2.1, 0.45, kind, 9)).margin(1e-12));
      CHECK(t.evaluate(p) == Approx(turbulence(q, 5, kind, 9)).margin(1e-12));
    }
    const auto report = test::check_evaluators(f + x() * 0.1, test::random_points(300, -3, 3));
    CHECK(report.gradient_checked > 250);
  }
}

TEST_CASE("interval evaluation of noise encloses every sampled value", "[noise]") {
  // Boxes inside one cell, across a few cells, and larger than the 8-cell
  // limit (global range), through a transform of the coordinates.
  const double sizes[] = {0.01, 0.2, 0.9, 1.7, 5.0};
  for (NoiseKind kind : kKinds) {
    INFO(kind_name(kind));
    const Expr n = noise(x() * 0.7 + y() * 0.2, y() - Expr(3.0), z() * 1.5, kind, 21);
    const Expr turb = turbulence(x(), y(), z(), 4, kind, 21);
    IntervalEvaluator in(compile(n)), it(compile(turb));
    PointEvaluator pn(compile(n)), pt(compile(turb));
    double narrow_width = 0.0;
    for (double s : sizes) {
      for (int b = 0; b < 40; ++b) {
        const vec3 c = test::uniform3(-20, 20);
        const Box3 box(c - vec3(s / 2), c + vec3(s / 2));
        const Interval rn = in.eval(box), rt = it.eval(box);
        for (const vec3& p : test::box_samples(box, 4, 40)) {
          CHECK(test::encloses(rn, pn.eval(p)));
          CHECK(test::encloses(rt, pt.eval(p)));
        }
        if (s == 0.01) narrow_width = std::max(narrow_width, rn.width());
      }
    }
    // Small boxes get tight bounds (not the global range).
    CHECK(narrow_width < 0.1);
  }
}

TEST_CASE("turbulence and fBm stay within their sums of octave bounds", "[noise]") {
  double tmax = 0.0, fmax = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const vec3 p = test::uniform3(-30, 30);
    const double t = turbulence(p, 6);
    CHECK(t >= 0.0);
    tmax = std::max(tmax, t);
    fmax = std::max(fmax, std::fabs(fbm(p, 6, 2.0, 0.5)));
  }
  CHECK(tmax < 2.0 * kPerlinBound);
  CHECK(fmax < 2.0 * kPerlinBound);
  CHECK(tmax > 0.5);
}

TEST_CASE("soft spheres, thresholds and hypertexture displacement", "[noise]") {
  const Expr d = soft_sphere_density(vec3(1, 0, 0), 0.5, 1.5);
  CHECK(d.evaluate(vec3(1, 0, 0)) == 1.0);
  CHECK(d.evaluate(vec3(1.4, 0, 0)) == 1.0);
  CHECK(d.evaluate(vec3(2, 0, 0)) == Approx(0.5));  // t = 1/2 → 1 − 3/4 + 1/4
  CHECK(d.evaluate(vec3(2.5, 0, 0)) == 0.0);
  CHECK(d.evaluate(vec3(1, 4, 0)) == 0.0);
  const Solid s = threshold(d, 0.5, Box3(vec3(-1, -2, -2), vec3(3, 2, 2)));
  CHECK(s.field().evaluate(vec3(1, 0, 0)) == Approx(-0.5));
  CHECK(s.field().evaluate(vec3(1, 1, 0)) == Approx(0.0).margin(1e-15));  // surface at r = 1

  // Growing a unit sphere by up to 0.3 · turbulence: the hint covers it.
  const Solid rock = displace(sphere(1.0), -0.3 * turbulence(x() * 2.0, y() * 2.0, z() * 2.0, 3));
  const Box3 h = rock.bounds_hint();
  CHECK(h.max.x >= 1.0 + 0.3 * turbulence(vec3(2, 0, 0), 3));
  CHECK(h.max.x <= 1.0 + 0.3 * 2 * 2 * kPerlinBound);
  for (int i = 0; i < 200; ++i) {
    const vec3 p = test::uniform3(-1, 1);
    const double f = glm::length(p) - 1.0 - 0.3 * turbulence(2.0 * p, 3);
    CHECK(rock.field().evaluate(p) == Approx(f).margin(1e-12));
  }

  CHECK_GEOM_ERROR(soft_sphere_density(vec3(0), 2.0, 1.0), InvalidArgument, "0 <= inner < outer");
  CHECK_GEOM_ERROR(threshold(d, NAN), InvalidArgument, "level");
}

TEST_CASE("noise parameters are validated", "[noise]") {
  CHECK_GEOM_ERROR(turbulence(vec3(0), 0), InvalidArgument, "octaves must be in [1, 30], got 0");
  CHECK_GEOM_ERROR(turbulence(x(), y(), z(), 31), InvalidArgument, "got 31");
  CHECK_GEOM_ERROR(fbm(vec3(0), 4, 0.5, 0.5), InvalidArgument, "lacunarity");
  CHECK_GEOM_ERROR(fbm(x(), y(), z(), 4, 2.0, 1.0), InvalidArgument, "gain must be in (0, 1)");
  CHECK_GEOM_ERROR(noise(vec3(0), static_cast<NoiseKind>(5)), InvalidArgument, "unknown kind 5");
  const Expr ops[3] = {x(), y(), z()};
  CHECK_GEOM_ERROR(Expr::make(Op::Noise, ops, 0.5), InvalidArgument, "kind * 2^32 + seed");
  CHECK(std::isnan(noise(vec3(NAN, 0, 0))));
  // Huge coordinates stay defined (lattice index reduced modulo the period).
  CHECK(std::isfinite(noise(vec3(1e300, -1e300, 3.5))));
  CHECK(noise(x(), y(), z(), NoiseKind::Value, 3).to_string() == "value_noise(x, y, z, 3)");
  CHECK(noise(x(), y(), z()).to_string() == "noise(x, y, z)");
}
