#include <geom/procedural/koch.hpp>

#include <cmath>
#include <vector>

#include "support/test_support.hpp"

using namespace geom;

namespace {

// Shoelace area of a closed polyline (last point == first).
double signed_area(const std::vector<vec2>& p) {
  double a = 0.0;
  for (std::size_t i = 0; i + 1 < p.size(); ++i) a += p[i].x * p[i + 1].y - p[i + 1].x * p[i].y;
  return 0.5 * a;
}

}  // namespace

TEST_CASE("koch_curve: 4^n segments of length 3^-n, endpoints kept", "[procedural]") {
  const int n = GENERATE(0, 1, 2, 3, 5, 7);
  const vec2 a(-0.5, 2.0), b(3.5, -1.0);  // chord length 5
  const auto c = koch_curve(n, a, b);
  REQUIRE(c.size() == std::size_t(std::pow(4, n)) + 1);
  CHECK(c.front() == a);
  CHECK(c.back() == b);
  const double seg = 5.0 / std::pow(3.0, n);
  for (std::size_t i = 0; i + 1 < c.size(); ++i) CHECK(glm::length(c[i + 1] - c[i]) == Approx(seg).epsilon(1e-12));
  CHECK(polyline_length(c) == Approx(5.0 * std::pow(4.0 / 3.0, n)).epsilon(1e-12));
}

TEST_CASE("koch_curve: level 1 is the generator, spike on the left", "[procedural]") {
  const auto c = koch_curve(1);
  const auto g = koch_generator();
  REQUIRE(c.size() == 5);
  for (int i = 0; i < 5; ++i) {
    CHECK(c[i].x == Approx(g[i].x).margin(1e-15));
    CHECK(c[i].y == Approx(g[i].y).margin(1e-15));
  }
  CHECK(c[2].y == Approx(std::sqrt(3.0) / 6.0));
  // Level n + 1 contains the points of level n (every 4th point).
  const auto c3 = koch_curve(3), c4 = koch_curve(4);
  for (std::size_t i = 0; i < c3.size(); ++i) {
    CHECK(c4[4 * i].x == Approx(c3[i].x).margin(1e-14));
    CHECK(c4[4 * i].y == Approx(c3[i].y).margin(1e-14));
  }
}

TEST_CASE("koch_snowflake: 3·4^n segments, perimeter (4/3)^n of the triangle's, area, closed CCW", "[procedural]") {
  const int n = GENERATE(0, 1, 2, 4, 6);
  const double side = 2.0;
  const auto s = koch_snowflake(n, side);
  REQUIRE(s.size() == 3 * std::size_t(std::pow(4, n)) + 1);
  CHECK(s.front() == s.back());
  CHECK(polyline_length(s) == Approx(3.0 * side * std::pow(4.0 / 3.0, n)).epsilon(1e-12));
  const double tri = std::sqrt(3.0) / 4.0 * side * side;
  CHECK(signed_area(s) == Approx(tri * (1.6 - 0.6 * std::pow(4.0 / 9.0, n))).epsilon(1e-12));
  // Centroid at the origin; spikes outward: level 1 reaches 2/3 farther out
  // than the triangle's inradius (the star of David has circumradius
  // side/√3 at its tips).
  if (n == 1) {
    double rmax = 0.0;
    for (const auto& p : s) rmax = std::max(rmax, glm::length(p));
    CHECK(rmax == Approx(side / std::sqrt(3.0)).epsilon(1e-14));
  }
}

TEST_CASE("similarity dimension: log a / log(1/s), Moran's equation, generators", "[procedural]") {
  CHECK(similarity_dimension(4, 1.0 / 3.0) == Approx(kKochDimension).epsilon(1e-15));
  CHECK(kKochDimension == Approx(std::log(4.0) / std::log(3.0)).epsilon(1e-16));
  CHECK(similarity_dimension(2, 0.5) == Approx(1.0).epsilon(1e-15));         // a segment
  CHECK(similarity_dimension(3, 0.5) == Approx(std::log2(3.0)).epsilon(1e-15));  // Sierpinski triangle
  CHECK(similarity_dimension(20, 1.0 / 3.0) == Approx(2.7268330278608417).epsilon(1e-14));  // Menger sponge
  const std::vector<double> four(4, 1.0 / 3.0);
  CHECK(similarity_dimension(four) == Approx(kKochDimension).epsilon(1e-14));
  // Unequal pieces: 1/2 and 1/4 gives (1/2)^D + (1/4)^D = 1, x = 2^-D = golden ratio − 1.
  const std::vector<double> mixed = {0.5, 0.25};
  CHECK(similarity_dimension(mixed) == Approx(-std::log2((std::sqrt(5.0) - 1.0) / 2.0)).epsilon(1e-14));
  const auto g = koch_generator();
  CHECK(generator_dimension(g) == Approx(kKochDimension).epsilon(1e-14));
}

TEST_CASE("substitute: general generators and mirror", "[procedural]") {
  // Square-wave (quadratic Koch type 2) generator: 8 segments of 1/4 → D = 1.5.
  const std::vector<vec2> g = {{0, 0},      {0.25, 0},    {0.25, 0.25}, {0.5, 0.25}, {0.5, 0},
                               {0.5, -0.25}, {0.75, -0.25}, {0.75, 0},    {1, 0}};
  CHECK(generator_dimension(g) == Approx(1.5).epsilon(1e-14));
  const std::vector<vec2> line = {{0, 0}, {2, 0}};
  const auto r = substitute(line, g, 3);
  CHECK(r.size() == 8 * 8 * 8 + 1);
  CHECK(polyline_length(r) == Approx(2.0 * 8.0).epsilon(1e-12));  // (8/4)^3
  const auto k = substitute(line, koch_generator(), 1, true);
  CHECK(k[2].y == Approx(-2.0 * std::sqrt(3.0) / 6.0));
}

TEST_CASE("koch: errors", "[procedural]") {
  CHECK_GEOM_ERROR(koch_curve(-1), InvalidArgument, "koch_curve: level must be >= 0 (level = -1)");
  CHECK_GEOM_ERROR(koch_curve(13), InvalidArgument,
                   "koch_curve: level 13 would give 67108864 segments (1 * 4^13), more than max_segments = 16777216");
  CHECK_GEOM_ERROR(koch_snowflake(40), InvalidArgument, "koch_snowflake: level 40 would give 3.63e+24 segments");
  CHECK_GEOM_ERROR(koch_snowflake(2, -1.0), InvalidArgument, "koch_snowflake: side must be finite and > 0 (side = -1)");
  CHECK_GEOM_ERROR(koch_snowflake(2, std::nan("")), InvalidArgument, "side must be finite and > 0 (side = nan)");
  CHECK_GEOM_ERROR(koch_curve(2, vec2(1, 1), vec2(1, 1)), InvalidArgument, "koch_curve: the end points coincide (1, 1)");
  CHECK_GEOM_ERROR(koch_curve(2, vec2(0, 0), vec2(INFINITY, 0)), InvalidArgument, "koch_curve: the end points must be finite");
  const std::vector<vec2> one = {{0, 0}};
  const std::vector<vec2> closed = {{0, 0}, {1, 1}, {0, 0}};
  const auto g = koch_generator();
  CHECK_GEOM_ERROR(substitute(one, g, 1), InvalidArgument, "substitute: the polyline needs at least 2 points (got 1)");
  CHECK_GEOM_ERROR(substitute(g, one, 1), InvalidArgument, "substitute: the generator needs at least 2 points (got 1)");
  CHECK_GEOM_ERROR(substitute(g, closed, 1), InvalidArgument, "substitute: the generator's first and last points coincide");
  const std::vector<vec2> bad = {{0, 0}, {NAN, 0}};
  CHECK_GEOM_ERROR(substitute(bad, g, 1), InvalidArgument, "substitute: polyline point 1 is not finite");
  CHECK_GEOM_ERROR(substitute(g, bad, 1), InvalidArgument, "substitute: generator point 1 is not finite");
  CHECK_GEOM_ERROR(similarity_dimension(0.5, 0.5), InvalidArgument,
                   "similarity_dimension: pieces must be finite and >= 1 (pieces = 0.5)");
  CHECK_GEOM_ERROR(similarity_dimension(4, 1.0), InvalidArgument, "similarity_dimension: scale must be in (0, 1) (scale = 1)");
  CHECK_GEOM_ERROR(similarity_dimension(std::vector<double>{}), InvalidArgument, "similarity_dimension: no scales given");
  CHECK_GEOM_ERROR(similarity_dimension(std::vector<double>{0.5, 0.0}), InvalidArgument,
                   "similarity_dimension: scale 1 must be in (0, 1) (scale = 0)");
  const std::vector<vec2> longseg = {{0, 0}, {0, 2}, {1, 0}};
  CHECK_GEOM_ERROR(generator_dimension(longseg), InvalidArgument, "generator_dimension: segment 0 has relative length 2");
  CHECK_GEOM_ERROR(generator_dimension(one), InvalidArgument, "generator_dimension: the generator needs at least 2 points");
  CHECK_GEOM_ERROR(generator_dimension(closed), InvalidArgument, "generator_dimension: the generator's first and last points coincide");
}
