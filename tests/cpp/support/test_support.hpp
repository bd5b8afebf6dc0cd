#pragma once
// Helpers shared by the C++ tests of every module.

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <geom/core/error.hpp>
#include <geom/core/types.hpp>

namespace test {

/// n evenly spaced values from a to b inclusive.
inline std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = n == 1 ? a : a + (b - a) * i / (n - 1);
  return v;
}

/// Deterministic generator for property tests.
inline std::mt19937_64& rng() {
  static std::mt19937_64 g(20261213);
  return g;
}
inline double uniform(double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng());
}
inline geom::vec3 uniform3(double a, double b) {
  return {uniform(a, b), uniform(a, b), uniform(a, b)};
}

inline void require_near(const geom::vec3& a, const geom::vec3& b, double tol) {
  INFO("a = (" << a.x << ", " << a.y << ", " << a.z << "), b = (" << b.x << ", "
               << b.y << ", " << b.z << ")");
  REQUIRE(glm::length(a - b) <= tol);
}

/// Path of a file in ../shared/testdata.
inline std::string shared_data(const std::string& rel) {
  return std::string(LIBGEOM_SHARED_DIR) + "/testdata/" + rel;
}
/// Path of a file in tests/data.
inline std::string test_data(const std::string& rel) {
  return std::string(LIBGEOM_SOURCE_DIR) + "/tests/data/" + rel;
}

/// Matches a geom::Error with the given code whose message contains `part`.
class ErrorMatcher : public Catch::MatcherBase<geom::Error> {
 public:
  ErrorMatcher(geom::ErrorCode code, std::string part) : code_(code), part_(std::move(part)) {}
  bool match(const geom::Error& e) const override {
    return e.code() == code_ && std::string(e.what()).find(part_) != std::string::npos;
  }
  std::string describe() const override {
    return "is a geom::Error(" + std::string(geom::to_string(code_)) + ") containing \"" + part_ + "\"";
  }

 private:
  geom::ErrorCode code_;
  std::string part_;
};
inline ErrorMatcher error(geom::ErrorCode code, std::string part) {
  return {code, std::move(part)};
}

}  // namespace test

/// CHECK that `expr` throws geom::Error with `code` and a message containing `part`.
#define CHECK_GEOM_ERROR(expr, code, part) \
  CHECK_THROWS_MATCHES(expr, geom::Error, ::test::error(::geom::ErrorCode::code, part))
