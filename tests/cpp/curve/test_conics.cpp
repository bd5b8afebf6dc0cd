#include <numbers>

#include <geom/curve/conics.hpp>

#include "support/test_support.hpp"

using namespace geom;
constexpr double kPi = std::numbers::pi;

TEST_CASE("conics: a NURBS circle stays on its radius to 1e-14", "[curve]") {
  const vec3 normal = GENERATE(vec3(0, 0, 1), vec3(1, 2, 3), vec3(0, 1, 0), vec3(-1, 0, 0));
  const double r = GENERATE(1.0, 2.5);
  const vec3 c(0.5, -1.0, 2.0);
  const auto circ = circle(c, r, normal);
  CHECK(circ.degree() == 2);
  CHECK(circ.control_points().size() == 9);
  const vec3 n = glm::normalize(normal);
  const auto ts = test::linspace(0, 1, 10001);
  std::vector<vec3> out(ts.size());
  circ.evaluate(ts, out);
  double worst = 0.0, plane = 0.0;
  for (const vec3& p : out) {
    worst = std::max(worst, std::fabs(glm::length(p - c) - r) / r);
    plane = std::max(plane, std::fabs(glm::dot(p - c, n)));
  }
  CHECK(worst < 1e-14);
  CHECK(plane < 1e-14);
  test::require_near(circ.evaluate(0.0), circ.evaluate(1.0), 1e-15);
  // Counter-clockwise about the normal.
  const auto d = circ.derivatives(0.0, 1);
  CHECK(glm::dot(glm::cross(d[0] - c, d[1]), n) > 0);
  // Arc length 2πr to 1e-12 and curvature 1/r.
  CHECK(std::fabs(circ.length(1e-14) - 2 * kPi * r) < 1e-12 * r);
  for (double t : {0.1, 0.3, 0.77}) CHECK(circ.curvature(t) == Approx(1.0 / r).epsilon(1e-12));
}

TEST_CASE("conics: reference axis of the default plane is x", "[curve]") {
  const auto circ = circle({0, 0, 0}, 1.0);
  test::require_near(circ.evaluate(0.0), {1, 0, 0}, 1e-15);
  test::require_near(circ.evaluate(0.25), {0, 1, 0}, 1e-15);
  test::require_near(circ.evaluate(0.5), {-1, 0, 0}, 1e-15);
}

TEST_CASE("conics: arcs", "[curve]") {
  const double sweep = GENERATE(0.3, kPi / 2, 2.0, kPi, 4.0, 2 * kPi);
  const auto a = arc({1, 1, 0}, 2.0, 0.5, 0.5 + sweep);
  CHECK(a.control_points().size() == static_cast<std::size_t>(2 * std::ceil(sweep / (kPi / 2) - 1e-12) + 1));
  test::require_near(a.evaluate(0.0), vec3(1 + 2 * std::cos(0.5), 1 + 2 * std::sin(0.5), 0), 1e-14);
  test::require_near(a.evaluate(1.0), vec3(1 + 2 * std::cos(0.5 + sweep), 1 + 2 * std::sin(0.5 + sweep), 0), 1e-14);
  for (double t : test::linspace(0, 1, 101)) CHECK(std::fabs(glm::length(a.evaluate(t) - vec3(1, 1, 0)) - 2.0) < 1e-14);
  CHECK(a.length() == Approx(2.0 * sweep).epsilon(1e-12));
}

TEST_CASE("conics: ellipses", "[curve]") {
  const vec3 n = glm::normalize(vec3(0, 1, 1));
  const vec3 major = 3.0 * vec3(1, 0, 0);
  const auto e = ellipse({0, 0, 0}, major, 1.0, n);
  const vec3 Y = glm::cross(n, vec3(1, 0, 0));
  for (double t : test::linspace(0, 1, 301)) {
    const vec3 p = e.evaluate(t);
    const double x = glm::dot(p, vec3(1, 0, 0)), y = glm::dot(p, Y);
    CHECK(x * x / 9 + y * y == Approx(1.0).epsilon(1e-14));
    CHECK(std::fabs(glm::dot(p, n)) < 1e-14);
  }
  // Perimeter of the ellipse a=3, b=1: 13.364893220555258 (complete elliptic
  // integral 4 a E(e), e² = 8/9; value from scipy.special.ellipe).
  CHECK(e.length() == Approx(13.364893220555258).epsilon(1e-12));
  // Elliptical arc from 0 to π/2: from the major vertex to the minor vertex.
  const auto q = ellipse({0, 0, 0}, major, 1.0, n, 0.0, kPi / 2);
  test::require_near(q.evaluate(0.0), {3, 0, 0}, 1e-15);
  test::require_near(q.evaluate(1.0), Y, 1e-15);
}

TEST_CASE("conics: invalid input", "[curve]") {
  CHECK_GEOM_ERROR(circle({0, 0, 0}, 0.0), InvalidArgument, "circle: radius must be positive and finite (radius=0)");
  CHECK_GEOM_ERROR(circle({0, 0, 0}, 1.0, {0, 0, 0}), InvalidArgument, "circle: normal must be non-zero and finite (normal=(0, 0, 0))");
  CHECK_GEOM_ERROR(arc({0, 0, 0}, -1.0, 0, 1), InvalidArgument, "arc: radius must be positive and finite (radius=-1)");
  CHECK_GEOM_ERROR(arc({0, 0, 0}, 1.0, 1, 1), InvalidArgument, "arc: need end_angle > start_angle (start_angle=1, end_angle=1)");
  CHECK_GEOM_ERROR(arc({0, 0, 0}, 1.0, 0, 7), InvalidArgument, "arc: the sweep end_angle - start_angle must be at most 2*pi (sweep=7)");
  CHECK_GEOM_ERROR(ellipse({0, 0, 0}, {0, 0, 0}, 1.0), InvalidArgument, "ellipse: major_axis must be non-zero and finite");
  CHECK_GEOM_ERROR(ellipse({0, 0, 0}, {1, 0, 1}, 1.0), InvalidArgument, "ellipse: major_axis must be perpendicular to normal");
  CHECK_GEOM_ERROR(ellipse({0, 0, 0}, {2, 0, 0}, 0.0), InvalidArgument, "ellipse: minor_radius must be positive and finite (minor_radius=0)");
}
