#include <geom/procedural/particles.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <geom/mesh/check.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "support/mesh_checks.hpp"
#include "support/test_support.hpp"

using namespace geom;

namespace {

ParticleSettings fountain(std::uint64_t seed) {
  ParticleSettings s;
  s.emitter.shape = EmitterShape::Disc;
  s.emitter.radius = 0.1;
  s.emitter.normal = vec3(0, 0, 1);
  s.births_mean = 20;
  s.births_variance = 5;
  s.direction = vec3(0, 0, 1);
  s.direction_variance = 0.3;
  s.speed_mean = 2.0;
  s.speed_variance = 0.5;
  s.size_mean = 0.05;
  s.size_variance = 0.02;
  s.color_mean = vec3(0.5, 0.6, 0.9);
  s.color_variance = vec3(0.1);
  s.lifetime_mean = 0.5;
  s.lifetime_variance = 0.2;
  s.gravity = vec3(0, 0, -9.81);
  s.seed = seed;
  return s;
}

bool same(const ParticleSystem& a, const ParticleSystem& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const Particle &p = a.particles()[i], &q = b.particles()[i];
    if (p.id != q.id || p.position != q.position || p.velocity != q.velocity || p.size != q.size ||
        p.color != q.color || p.age != q.age || p.lifetime != q.lifetime)
      return false;
  }
  return true;
}

}  // namespace

TEST_CASE("ParticleSystem: births per step within mean ± variance, mean close", "[procedural]") {
  ParticleSettings s = fountain(1);
  s.lifetime_mean = 100;  // nobody dies: births = growth of the live count
  s.lifetime_variance = 0;
  s.gravity = vec3(0);
  ParticleSystem ps(s);
  std::size_t total = 0, prev = 0;
  std::vector<int> seen(31, 0);
  for (int i = 0; i < 400; ++i) {
    ps.step(0.01);
    const std::size_t n = ps.size() - prev;
    prev = ps.size();
    REQUIRE(n == ps.last_births());
    REQUIRE(n >= 15);
    REQUIRE(n <= 25);
    ++seen[n];
    total += n;
  }
  CHECK(ps.born() == total);
  CHECK(double(total) / 400 == Approx(20.0).epsilon(0.03));
  CHECK(seen[15] > 0);  // both ends of the range happen
  CHECK(seen[25] > 0);
  // Ids are consecutive in birth order.
  for (std::size_t i = 0; i < ps.size(); ++i) REQUIRE(ps.particles()[i].id == i);
}

TEST_CASE("ParticleSystem: attributes within their ranges, no particle past its lifetime", "[procedural]") {
  const ParticleSettings s = fountain(5);
  ParticleSystem ps(s);
  for (int i = 0; i < 100; ++i) {
    ps.step(0.02);
    for (const Particle& q : ps.particles()) {
      REQUIRE(q.age < q.lifetime);
      REQUIRE(q.lifetime >= 0.3);
      REQUIRE(q.lifetime <= 0.7);
      REQUIRE(q.size >= 0.03);
      REQUIRE(q.size <= 0.07);
      REQUIRE(q.color.x >= 0.4 - 1e-15);
      REQUIRE(q.color.x <= 0.6 + 1e-15);
      REQUIRE(q.color.z <= 0.9 + 0.1 + 1e-15);
      if (q.age == 0.0) {  // just born: on the disc, speed in range, direction within the spread
        REQUIRE(std::abs(q.position.z) < 1e-15);
        REQUIRE(std::hypot(q.position.x, q.position.y) <= 0.1 + 1e-15);
        const double speed = glm::length(q.velocity);
        REQUIRE(speed >= 1.5 - 1e-12);
        REQUIRE(speed <= 2.5 + 1e-12);
        REQUIRE(q.velocity.z / speed >= std::sqrt(1.0 - 0.3 * 0.3) - 1e-12);  // cone of half-angle asin(0.3)
      }
    }
  }
  CHECK(ps.died() > 0);
  CHECK(ps.born() == ps.died() + ps.size());
  CHECK(ps.time() == Approx(2.0));
  CHECK(ps.steps() == 100);
}

TEST_CASE("ParticleSystem: deterministic replay; seeds differ", "[procedural]") {
  ParticleSystem a(fountain(42)), b(fountain(42)), c(fountain(43));
  for (int i = 0; i < 30; ++i) {
    a.step(0.01);
    b.step(0.01);
    c.step(0.01);
  }
  CHECK(same(a, b));
  CHECK(!same(a, c));
  // step(dt, n) is n steps; a copy continues identically.
  ParticleSystem d(fountain(42));
  d.step(0.01, 30);
  CHECK(same(a, d));
  ParticleSystem e = a;
  e.step(0.01, 5);
  a.step(0.01, 5);
  CHECK(same(a, e));
}

TEST_CASE("ParticleSystem: gravity gives the ballistic position; drag the exact exponential", "[procedural]") {
  ParticleSettings s;
  s.emitter.position = vec3(1, 2, 3);
  s.births_mean = 1;
  s.direction = vec3(1, 0, 1);
  s.speed_mean = std::sqrt(2.0) * 3.0;  // v0 = (3, 0, 3)
  s.lifetime_mean = 100;
  s.gravity = vec3(0, 0, -9.81);
  s.accelerations = {vec3(0.5, 0, 0)};
  ParticleSystem ps(s);
  ps.step(0.125);  // born at t = 0.125 (end of the first step)
  ps.step(0.125, 16);
  const Particle& q = ps.particles()[0];
  const double t = 2.0;
  CHECK(q.age == t);
  const vec3 a(0.5, 0, -9.81), v0(3, 0, 3);
  test::require_near(q.position, vec3(1, 2, 3) + v0 * t + 0.5 * a * t * t, 1e-12);
  test::require_near(q.velocity, v0 + a * t, 1e-12);

  s.drag = 0.7;
  ParticleSystem pd(s);
  pd.step(0.1);
  pd.step(0.1, 25);  // t = 2.5
  const Particle& r = pd.particles()[0];
  const double k = 0.7, T = 2.5;
  const vec3 vinf = a / k;
  test::require_near(r.velocity, vinf + (v0 - vinf) * std::exp(-k * T), 1e-12);
  test::require_near(r.position, vec3(1, 2, 3) + vinf * T + (v0 - vinf) * (1 - std::exp(-k * T)) / k, 1e-12);
}

TEST_CASE("ParticleSystem: death by distance and by shrinking; max_particles", "[procedural]") {
  ParticleSettings s;
  s.births_mean = 3;
  s.speed_mean = 1.0;
  s.lifetime_mean = 100;
  s.max_distance = 0.55;
  ParticleSystem ps(s);
  ps.step(0.1, 20);
  for (const Particle& q : ps.particles()) REQUIRE(glm::length(q.position) <= 0.55);
  CHECK(ps.size() == 3 * 6);  // ages 0 .. 0.5 at distance = age
  s.max_distance = 1e300;
  s.size_growth = -0.1;  // size 0.05 reaches 0 at age 0.5
  s.max_particles = 10;
  ParticleSystem shrink(s);
  shrink.step(0.1, 20);
  CHECK(shrink.size() == 10);
  CHECK(shrink.dropped() > 0);
  for (const Particle& q : shrink.particles()) REQUIRE(q.size > 0.0);
}

TEST_CASE("ParticleSystem: emitter regions", "[procedural]") {
  ParticleSettings s;
  s.births_mean = 200;
  s.emitter.position = vec3(1, 1, 1);
  s.emitter.shape = EmitterShape::Sphere;
  s.emitter.radius = 0.5;
  ParticleSystem sphere(s);
  sphere.step(0.1);
  for (const Particle& q : sphere.particles()) REQUIRE(glm::length(q.position - vec3(1)) <= 0.5);
  s.emitter.shape = EmitterShape::Box;
  s.emitter.half_extents = vec3(0.1, 0.2, 0.0);
  ParticleSystem box(s);
  box.step(0.1);
  for (const Particle& q : box.particles()) {
    REQUIRE(std::abs(q.position.x - 1) <= 0.1);
    REQUIRE(std::abs(q.position.y - 1) <= 0.2);
    REQUIRE(q.position.z == 1.0);
  }
  s.emitter.shape = EmitterShape::Disc;
  s.emitter.normal = vec3(1, 1, 0);
  ParticleSystem disc(s);
  disc.step(0.1);
  const vec3 n = glm::normalize(vec3(1, 1, 0));
  double rmax = 0.0;
  for (const Particle& q : disc.particles()) {
    REQUIRE(std::abs(glm::dot(q.position - vec3(1), n)) < 1e-15);
    rmax = std::max(rmax, glm::length(q.position - vec3(1)));
  }
  CHECK(rmax <= 0.5);
  CHECK(rmax > 0.45);
}

TEST_CASE("ParticleSystem: the metaball solid of a small cloud meshes closed", "[procedural]") {
  ParticleSettings s = fountain(9);
  s.births_mean = 6;
  s.births_variance = 2;
  s.size_mean = 0.08;
  s.size_variance = 0.02;
  ParticleSystem ps(s);
  ps.step(0.03, 6);
  REQUIRE(ps.size() > 10);
  TessellateSettings ts;
  ts.cell = 0.02;
  const Mesh m = tessellate(ps.solid(), ts);
  const MeshReport r = test::check_closed_outward(m, false);
  // One isolated particle is a ball of radius `size`.
  ParticleSettings one;
  one.births_mean = 1;
  one.size_mean = 0.25;
  one.lifetime_mean = 10;
  ParticleSystem single(one);
  single.step(0.1);
  ts.cell = 0.01;
  CheckOptions no_si;
  no_si.self_intersections = false;
  const double v = check_mesh(tessellate(single.solid(), ts), no_si).volume;
  CHECK(v == Approx(4.0 / 3.0 * M_PI * 0.25 * 0.25 * 0.25).epsilon(2e-3));
}

TEST_CASE("ParticleSystem: PLY frames with attributes", "[procedural]") {
  ParticleSystem ps(fountain(3));
  ps.step(0.02, 10);
  const auto dir = std::filesystem::temp_directory_path() / ("libgeom_particles_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string ascii = (dir / "frame.ply").string(), bin = (dir / "frame_bin.ply").string();
  ps.write_ply(ascii, PlyEncoding::Ascii);
  ps.write_ply(bin);
  std::ifstream in(ascii);
  std::string line;
  std::size_t count = 0;
  std::getline(in, line);
  CHECK(line == "ply");
  std::getline(in, line);
  CHECK(line == "format ascii 1.0");
  while (std::getline(in, line) && line != "end_header")
    if (line.rfind("element vertex ", 0) == 0) count = std::stoul(line.substr(15));
  REQUIRE(count == ps.size());
  for (std::size_t i = 0; i < count; ++i) {
    REQUIRE(std::getline(in, line));
    std::istringstream f(line);
    double x, y, z, vx, vy, vz, radius, age, life;
    int r, g, b;
    unsigned id;
    f >> x >> y >> z >> vx >> vy >> vz >> r >> g >> b >> radius >> age >> life >> id;
    const Particle& q = ps.particles()[i];
    REQUIRE(x == q.position.x);  // 17 digits: exact
    REQUIRE(vz == q.velocity.z);
    REQUIRE(r == std::lround(q.color.x * 255));
    REQUIRE(radius == q.size);
    REQUIRE(age == q.age);
    REQUIRE(life == q.lifetime);
    REQUIRE(id == q.id);
  }
  // Binary: header + 13 properties of 6·8 + 3 + 3·8 + 4 = 79 bytes each.
  std::ifstream bf(bin, std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(bf)), std::istreambuf_iterator<char>());
  const auto end = all.find("end_header\n");
  REQUIRE(end != std::string::npos);
  CHECK(all.size() - (end + 11) == 79 * ps.size());
  CHECK(all.find("format binary_little_endian 1.0") != std::string::npos);
  double x0;
  std::memcpy(&x0, all.data() + end + 11, 8);
  CHECK(x0 == ps.particles()[0].position.x);
  CHECK_GEOM_ERROR(ps.write_ply((dir / "missing" / "f.ply").string()), Io, "ParticleSystem::write_ply: ");
  std::filesystem::remove_all(dir);
}

TEST_CASE("ParticleSystem: errors", "[procedural]") {
  auto make = [](auto edit) {
    ParticleSettings s;
    edit(s);
    return ParticleSystem(s);
  };
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.births_mean = -1; }), InvalidArgument,
                   "ParticleSystem: births_mean must be finite and >= 0 (births_mean = -1)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.births_variance = NAN; }), InvalidArgument,
                   "ParticleSystem: births_variance must be finite and >= 0 (births_variance = nan)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.lifetime_variance = 1.0; }), InvalidArgument,
                   "ParticleSystem: lifetime_mean - lifetime_variance must be > 0 (lifetime_mean = 1, lifetime_variance = 1)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.size_mean = 0.0; }), InvalidArgument,
                   "ParticleSystem: size_mean - size_variance must be > 0 (size_mean = 0, size_variance = 0)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.direction = vec3(0); }), InvalidArgument,
                   "ParticleSystem: direction must be non-zero");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.direction_variance = 1.0; }), InvalidArgument,
                   "ParticleSystem: direction_variance must be in [0, 1) (direction_variance = 1)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.speed_mean = -2; }), InvalidArgument,
                   "ParticleSystem: speed_mean must be finite and >= 0 (speed_mean = -2)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.drag = -0.1; }), InvalidArgument,
                   "ParticleSystem: drag must be finite and >= 0 (drag = -0.1)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.max_distance = 0; }), InvalidArgument,
                   "ParticleSystem: max_distance must be > 0 (max_distance = 0)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.gravity = vec3(0, 0, NAN); }), InvalidArgument,
                   "ParticleSystem: gravity must be finite (gravity = (0, 0, nan))");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.accelerations = {vec3(0), vec3(INFINITY, 0, 0)}; }),
                   InvalidArgument, "ParticleSystem: accelerations[1] must be finite (accelerations[1] = (inf, 0, 0))");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.size_growth = NAN; }), InvalidArgument,
                   "ParticleSystem: size_growth must be finite (size_growth = nan)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.emitter.radius = -1; }), InvalidArgument,
                   "ParticleSystem: emitter.radius must be finite and >= 0 (emitter.radius = -1)");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.emitter.half_extents = vec3(1, -1, 0); }), InvalidArgument,
                   "ParticleSystem: emitter.half_extents must be >= 0 (emitter.half_extents = (1, -1, 0))");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.emitter.position = vec3(NAN); }), InvalidArgument,
                   "ParticleSystem: emitter.position must be finite");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) {
                     s.emitter.shape = EmitterShape::Disc;
                     s.emitter.normal = vec3(0);
                   }),
                   InvalidArgument, "ParticleSystem: emitter.normal must be non-zero for a disc emitter");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.color_variance = vec3(-0.1, 0, 0); }), InvalidArgument,
                   "ParticleSystem: color_variance must be >= 0 (color_variance = (-0.1, 0, 0))");
  CHECK_GEOM_ERROR(make([](ParticleSettings& s) { s.emitter.shape = static_cast<EmitterShape>(9); }),
                   InvalidArgument, "ParticleSystem: unknown emitter shape 9");
  ParticleSystem ps{ParticleSettings{}};
  CHECK_GEOM_ERROR(ps.step(0.0), InvalidArgument, "ParticleSystem::step: dt must be finite and > 0 (dt = 0)");
  CHECK_GEOM_ERROR(ps.step(NAN), InvalidArgument, "ParticleSystem::step: dt must be finite and > 0 (dt = nan)");
  CHECK_GEOM_ERROR(ps.step(0.1, -1), InvalidArgument, "ParticleSystem::step: steps must be >= 0 (steps = -1)");
  CHECK_GEOM_ERROR(ps.solid(), InvalidArgument, "ParticleSystem::solid: there are no live particles");
  ps.step(0.1);
  CHECK_GEOM_ERROR(ps.solid(0.0), InvalidArgument, "ParticleSystem::solid: influence must be finite and > 0 (influence = 0)");
  CHECK_GEOM_ERROR(ps.solid(2.0, 1.0), InvalidArgument, "ParticleSystem::solid: iso must be in (0, 1) (iso = 1)");
}

TEST_CASE("ParticleSystem: golden values pin the random numbers on every platform", "[procedural]") {
  // Values from this implementation (splitmix64, rejection sampling with
  // +, −, ×, ÷ and √ only); any platform must reproduce them bit for bit.
  ParticleSettings s;
  s.emitter.shape = EmitterShape::Sphere;
  s.emitter.radius = 1.0;
  s.births_mean = 3;
  s.births_variance = 2;
  s.direction_variance = 0.5;
  s.speed_mean = 1.0;
  s.speed_variance = 0.5;
  s.size_mean = 0.1;
  s.size_variance = 0.05;
  s.lifetime_mean = 2.0;
  s.lifetime_variance = 1.0;
  s.seed = 42;
  ParticleSystem ps(s);
  ps.step(0.1, 2);
  REQUIRE(ps.size() == 8);
  const Particle& q = ps.particles()[0];
  CHECK(q.position == vec3(0.9017002672076069, -0.16284083293664595, 0.4154132638938539));
  CHECK(q.velocity == vec3(0.520848601230792, 0.054948726270996, 1.2948120864250097));
  CHECK(q.size == 0.13526409058204727);
  CHECK(q.lifetime == 2.2226347015745302);
}
