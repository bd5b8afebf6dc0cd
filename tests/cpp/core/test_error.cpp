#include <geom/core/error.hpp>
#include <geom/core/progress.hpp>
#include <geom/core/version.hpp>

#include <string>
#include <vector>

#include "support/test_support.hpp"

TEST_CASE("Error: carries its code and message", "[core]") {
  const geom::Error e(geom::ErrorCode::Io, "read_stl: cannot open 'x.stl'");
  CHECK(e.code() == geom::ErrorCode::Io);
  CHECK(std::string(e.what()) == "read_stl: cannot open 'x.stl'");
  CHECK(geom::to_string(geom::ErrorCode::InvalidArgument) == "InvalidArgument");
  CHECK(geom::to_string(geom::ErrorCode::Cancelled) == "Cancelled");
}

TEST_CASE("LIBGEOM_ASSERT throws Internal with file and line", "[core]") {
  const auto fails = [] { LIBGEOM_ASSERT(1 + 1 == 3, "arithmetic is broken"); };
  CHECK_GEOM_ERROR(fails(), Internal, "arithmetic is broken");
  CHECK_GEOM_ERROR(fails(), Internal, "test_error.cpp:");
  CHECK_GEOM_ERROR(fails(), Internal, "1 + 1 == 3");
  CHECK_NOTHROW([] { LIBGEOM_ASSERT(true, "never"); }());
}

TEST_CASE("CancelToken: copies share the flag", "[core]") {
  geom::CancelToken a;
  const geom::CancelToken b = a;
  CHECK_FALSE(b.cancelled());
  CHECK_NOTHROW(b.throw_if_cancelled("mesh"));
  a.cancel();
  CHECK(b.cancelled());
  CHECK_GEOM_ERROR(b.throw_if_cancelled("mesh"), Cancelled, "mesh: cancelled");
  a.reset();
  CHECK_FALSE(b.cancelled());
}

TEST_CASE("ProgressReporter: maps phases and cancels when the callback says so", "[core]") {
  std::vector<geom::ProgressInfo> seen;
  std::vector<std::string> phases;
  geom::ProgressReporter r(
      [&](const geom::ProgressInfo& i) {
        seen.push_back(i);
        phases.emplace_back(i.phase);
        return i.fraction < 0.75;
      },
      geom::CancelToken{}, /*interval=*/0.0);
  r.phase("octree", 0.0, 0.5);
  r.update(0.5);
  REQUIRE(seen.size() == 2);
  CHECK(seen.back().fraction == Approx(0.25));
  CHECK(phases.back() == "octree");
  r.phase("marching cubes", 0.5, 1.0);
  CHECK(seen.back().fraction == Approx(0.5));
  CHECK_GEOM_ERROR(r.update(0.6), Cancelled, "marching cubes: cancelled");
  CHECK(r.cancelled());
}

TEST_CASE("ProgressReporter: a cancelled token stops at the next check", "[core]") {
  geom::CancelToken token;
  geom::ProgressReporter r(nullptr, token);
  CHECK_NOTHROW(r.check());
  token.cancel();
  CHECK_GEOM_ERROR(r.check(), Cancelled, "cancelled");
}

TEST_CASE("version and build_info name the dependencies", "[core]") {
  CHECK(std::string(geom::version()) == "0.1.0");
  const std::string info = geom::build_info();
  for (const char* dep : {"libgeom 0.1.0", "GLM 0.9.9", "OpenMesh 9.", "OpenSubdiv 3.5.0", "CGAL 5.5", "TBB 2021"}) {
    INFO(info);
    CHECK(info.find(dep) != std::string::npos);
  }
}
