// Queries: bounds, classification, normals, ray hits and mass properties
// against closed forms.
#include <cmath>
#include <numbers>
#include <vector>

#include <geom/implicit/implicit.hpp>

#include "implicit_helpers.hpp"

using namespace geom;
using std::numbers::pi;

namespace {

template <class M>
void check_inertia(const M& m, double ixx, double iyy, double izz, double tol) {
  INFO("inertia diag (" << m.inertia[0][0] << ", " << m.inertia[1][1] << ", " << m.inertia[2][2] << ")");
  CHECK(m.inertia[0][0] == Approx(ixx).epsilon(tol));
  CHECK(m.inertia[1][1] == Approx(iyy).epsilon(tol));
  CHECK(m.inertia[2][2] == Approx(izz).epsilon(tol));
  const double scale = std::fabs(ixx) + std::fabs(iyy) + std::fabs(izz);
  CHECK(std::fabs(m.inertia[0][1]) <= tol * scale);
  CHECK(std::fabs(m.inertia[0][2]) <= tol * scale);
  CHECK(std::fabs(m.inertia[1][2]) <= tol * scale);
}

}  // namespace

TEST_CASE("solid_bounds: bounded, unbounded and empty solids", "[implicit]") {
  // A sphere written by hand has no structural hint: intervals find it.
  const Solid s(sqrt(square(x() - Expr(1.0)) + square(y()) + square(z())) - Expr(0.5));
  const SolidBounds b = solid_bounds(s);
  CHECK(b.bounded);
  CHECK(b.box.contains(Box3(vec3(0.5, -0.5, -0.5), vec3(1.5, 0.5, 0.5))));
  CHECK(b.box.size().x < 1.0 * 1.15);
  CHECK(b.box.size().y < 1.0 * 1.15);
  // With a hint the bounds are within the hint.
  const SolidBounds bb = solid_bounds(box(vec3(2, 1, 0.5)) - sphere(0.3));
  CHECK(bb.bounded);
  CHECK(bb.box.contains(Box3(vec3(-1, -0.5, -0.25), vec3(1, 0.5, 0.25))));
  CHECK(Box3(vec3(-1.0001, -0.5001, -0.2501), vec3(1.0001, 0.5001, 0.2501)).contains(bb.box));
  // A rotated box without a usable hint.
  const Solid rb(box(vec3(1)).rotate(vec3(1, 1, 1), 0.6).field());
  const SolidBounds rbb = solid_bounds(rb);
  CHECK(rbb.bounded);
  CHECK(rbb.box.size().x < 1.8);
  // Unbounded solids: a half-space, an infinite cylinder, a complement.
  const SolidBounds h = solid_bounds(half_space(vec3(0, 0, 1), -1.0));
  CHECK_FALSE(h.bounded);
  CHECK(h.box.min.z == -INFINITY);
  CHECK(h.box.min.x == -INFINITY);
  CHECK(h.box.max.z >= 1.0);
  CHECK(h.box.max.z < 1.5);
  const SolidBounds c = solid_bounds(cylinder(0.5));
  CHECK_FALSE(c.bounded);
  CHECK(c.box.min.z == -INFINITY);
  CHECK(c.box.max.z == INFINITY);
  CHECK(c.box.max.x >= 0.5);
  CHECK(c.box.max.x < 0.6);
  CHECK_FALSE(solid_bounds(~sphere(1.0)).bounded);
  // The Steinmetz solid: two infinite cylinders, bounded by intervals.
  const Solid st = cylinder(1.0) & cylinder(1.0).rotate(vec3(0, 1, 0), pi / 2);
  const SolidBounds sb = solid_bounds(st);
  CHECK(sb.bounded);
  CHECK(sb.box.contains(Box3(vec3(-1), vec3(1))));
  CHECK(sb.box.size().z < 2.3);
  // An empty solid (two disjoint spheres intersected).
  const SolidBounds e = solid_bounds(sphere(1.0) & sphere(1.0, vec3(5, 0, 0)));
  CHECK(e.box.is_empty());
  const SolidBounds e2 = solid_bounds(Solid(Expr(1.0)));
  CHECK(e2.box.is_empty());
  CHECK_GEOM_ERROR(solid_bounds(s, -1.0), InvalidArgument, "solid_bounds: limit must be a positive number");
  CHECK_GEOM_ERROR(solid_bounds(s, 1e6, 0), InvalidArgument, "solid_bounds: depth must be in [1, 10], got 0");
  CHECK_GEOM_ERROR(solid_bounds(s, 1e6, 11), InvalidArgument, "solid_bounds: depth must be in [1, 10], got 11");
}

TEST_CASE("classify and normal", "[implicit]") {
  const Solid s = sphere(1.0);
  CHECK(classify(s, vec3(0.5, 0, 0)) == Classification::Inside);
  CHECK(classify(s, vec3(1.5, 0, 0)) == Classification::Outside);
  CHECK(classify(s, vec3(1, 0, 0)) == Classification::Boundary);
  CHECK(classify(s, vec3(1 + 1e-6, 0, 0), 1e-5) == Classification::Boundary);
  CHECK(classify(s, vec3(1 + 1e-6, 0, 0)) == Classification::Outside);
  // The tolerance is a distance: a field scaled by 100 classifies the same.
  const Solid big(s.field() * Expr(100.0));
  CHECK(classify(big, vec3(1 + 1e-6, 0, 0), 1e-5) == Classification::Boundary);
  test::require_near(normal(s, vec3(0, 3, 0)), vec3(0, 1, 0), 1e-15);
  test::require_near(normal(box(vec3(2)), vec3(0.2, 0.1, 1)), vec3(0, 0, 1), 1e-15);
  test::require_near(normal(Solid(Expr(1.0)), vec3(0)), vec3(0), 0.0);
}

TEST_CASE("ray hits: analytic intersections, tangents, inside starts, misses", "[implicit]") {
  const Solid s = sphere(1.0, vec3(0.5, 0, 0));
  const Tape t = compile(s.field());
  RayCaster rc(t, solid_bounds(s).box);
  for (int i = 0; i < 200; ++i) {
    const vec3 o = test::uniform3(-4, 4) + vec3(0, 0, 6);
    const vec3 target = vec3(0.5, 0, 0) + test::uniform3(-0.9, 0.9) * 0.6;
    const vec3 d = (target - o) * test::uniform(0.2, 3.0);
    // |o + t d − c|² = 1.
    const vec3 oc = o - vec3(0.5, 0, 0);
    const double A = glm::dot(d, d), B = 2 * glm::dot(oc, d), C = glm::dot(oc, oc) - 1;
    const double disc = B * B - 4 * A * C;
    REQUIRE(disc > 0);
    const double t_ref = (-B - std::sqrt(disc)) / (2 * A);
    const RayHit h = rc.cast(o, d);
    REQUIRE(h.hit);
    REQUIRE(h.t == Approx(t_ref).margin(1e-9));
    test::require_near(h.normal, glm::normalize(h.point - vec3(0.5, 0, 0)), 1e-8);
  }
  // Starting inside: the exit point.
  const RayHit in = rc.cast(vec3(0.5, 0, 0), vec3(0, 2, 0));
  REQUIRE(in.hit);
  CHECK(in.t == Approx(0.5).margin(1e-9));
  test::require_near(in.point, vec3(0.5, 1, 0), 1e-9);
  // Tangent ray touching at (0.5, 1, 0).
  const RayHit tan = rc.cast(vec3(-5, 1, 0), vec3(1, 0, 0));
  REQUIRE(tan.hit);
  test::require_near(tan.point, vec3(0.5, 1, 0), 1e-4);
  // Near misses and rays pointing away.
  CHECK_FALSE(rc.cast(vec3(-5, 1.001, 0), vec3(1, 0, 0)).hit);
  CHECK_FALSE(rc.cast(vec3(-5, 0, 0), vec3(-1, 0, 0)).hit);
  CHECK_FALSE(rc.cast(vec3(-5, 5, 0), vec3(0, 1, 0)).hit);
  // t_min / t_max select a later hit or none.
  RayHitSettings st;
  st.t_min = 5.2;
  const RayHit far = rc.cast(vec3(-5, 0, 0), vec3(1, 0, 0), st);
  REQUIRE(far.hit);
  CHECK(far.t == Approx(6.5).margin(1e-9));  // the exit at x = 1.5
  st.t_min = 0;
  st.t_max = 4.0;
  CHECK_FALSE(rc.cast(vec3(-5, 0, 0), vec3(1, 0, 0), st).hit);
  CHECK_GEOM_ERROR(rc.cast(vec3(0), vec3(0)), InvalidArgument,
                   "ray_hit: the direction must be finite and non-zero");
  CHECK_GEOM_ERROR(rc.cast(vec3(NAN, 0, 0), vec3(1, 0, 0)), InvalidArgument, "ray_hit: the origin must be finite");
  RayHitSettings bad;
  bad.tolerance = 0.0;
  CHECK_GEOM_ERROR(rc.cast(vec3(-5, 0, 0), vec3(1, 0, 0), bad), InvalidArgument,
                   "ray_hit: tolerance must be positive and finite");
  bad = {};
  bad.t_max = -1.0;
  CHECK_GEOM_ERROR(rc.cast(vec3(-5, 0, 0), vec3(1, 0, 0), bad), InvalidArgument, "needs finite t_min <= t_max");
  bad.t_max = NAN;
  CHECK_GEOM_ERROR(rc.cast(vec3(-5, 0, 0), vec3(1, 0, 0), bad), InvalidArgument, "needs finite t_min <= t_max");
  // A tolerance below the spacing of doubles still finds the hit (to the last bits).
  RayHitSettings fine;
  fine.tolerance = 1e-300;
  const RayHit tiny = rc.cast(vec3(-5, 0, 0), vec3(1, 0, 0), fine);
  REQUIRE(tiny.hit);
  CHECK(tiny.t == Approx(4.5).margin(1e-12));  // x = -0.5
}

TEST_CASE("ray hits: thin features, tori, boxes and unbounded solids", "[implicit]") {
  // A thin plate 1e-6 thick is never skipped.
  const Solid plate = box(vec3(2, 2, 1e-6));
  const std::vector<vec3> o = {vec3(0.3, 0.2, 5), vec3(-7, 0.1, 0), vec3(-3, 0, 3)};
  const std::vector<vec3> d = {vec3(0, 0, -1), vec3(1, 0, 0), vec3(1, 0, -1)};
  const auto hits = ray_hits(plate, o, d);
  REQUIRE(hits.size() == 3);
  REQUIRE(hits[0].hit);
  CHECK(hits[0].t == Approx(5 - 0.5e-6).margin(1e-9));
  test::require_near(hits[0].normal, vec3(0, 0, 1), 1e-12);
  REQUIRE(hits[1].hit);  // edge-on: along the plate from x = -7 to its edge at -1
  CHECK(hits[1].t == Approx(6.0).margin(1e-9));
  REQUIRE(hits[2].hit);
  CHECK(hits[2].t == Approx(3.0 - 0.5e-6).margin(1e-8));
  // Torus along x through the tube: first hit at x = −(R + r).
  const auto th = ray_hits(torus(1.0, 0.25), std::vector<vec3>{vec3(-5, 0, 0), vec3(0, 0, 5)},
                           std::vector<vec3>{vec3(1, 0, 0), vec3(0, 0, -1)});
  REQUIRE(th[0].hit);
  CHECK(th[0].t == Approx(5 - 1.25).margin(1e-9));
  CHECK_FALSE(th[1].hit);  // down the hole
  // An unbounded half-space z < 0 seen from above.
  const auto hh = ray_hits(half_space(vec3(0, 0, 1), 0.0), std::vector<vec3>{vec3(1, 2, 10)},
                           std::vector<vec3>{vec3(0.6, 0, -0.8)});
  REQUIRE(hh[0].hit);
  CHECK(hh[0].t == Approx(12.5).margin(1e-8));
  // Many rays in parallel give the same result as one by one.
  std::vector<vec3> os, ds;
  for (int i = 0; i < 1000; ++i) {
    os.push_back(test::uniform3(-3, 3) + vec3(0, 0, 5));
    ds.push_back(test::uniform3(-1, 1) - vec3(0, 0, 1));
  }
  const Solid part = box(vec3(1.5)) - sphere(0.9);
  const auto many = ray_hits(part, os, ds);
  RayCaster rc(compile(part.field()), solid_bounds(part).box);
  for (std::size_t i = 0; i < os.size(); ++i) {
    const RayHit one = rc.cast(os[i], ds[i]);
    REQUIRE(one.hit == many[i].hit);
    if (one.hit) REQUIRE(one.t == many[i].t);
  }
  CHECK_GEOM_ERROR(ray_hits(part, os, std::vector<vec3>(3)), InvalidArgument,
                   "ray_hits: origins and directions must have the same length (1000 and 3)");
}

TEST_CASE("mass properties against closed forms", "[implicit]") {
  const double tol = 1e-3;
  MassSettings ms;
  ms.tolerance = 1e-4;
  SECTION("sphere") {
    const double r = 0.8;
    const auto m = mass_properties(sphere(r, vec3(0.3, -0.2, 0.1)), ms);
    const double V = 4.0 / 3 * pi * r * r * r;
    CHECK(m.volume == Approx(V).epsilon(tol));
    test::require_near(m.centroid, vec3(0.3, -0.2, 0.1), 1e-4);
    check_inertia(m, 0.4 * V * r * r, 0.4 * V * r * r, 0.4 * V * r * r, 3 * tol);
    CHECK(m.volume_error <= 5 * tol * V);
  }
  SECTION("box") {
    const auto m = mass_properties(box(vec3(2, 1, 0.5), vec3(1, 0, 0)), ms);
    CHECK(m.volume == Approx(1.0).epsilon(1e-9));  // cells align with the faces
    test::require_near(m.centroid, vec3(1, 0, 0), 1e-9);
    check_inertia(m, (1 + 0.25) / 12, (4 + 0.25) / 12, (4 + 1) / 12.0, 1e-6);
  }
  SECTION("cylinder") {
    const double r = 0.6, h = 1.5;
    const auto m = mass_properties(cylinder(r, h), ms);
    const double V = pi * r * r * h;
    CHECK(m.volume == Approx(V).epsilon(tol));
    test::require_near(m.centroid, vec3(0), 1e-4);
    check_inertia(m, V * (3 * r * r + h * h) / 12, V * (3 * r * r + h * h) / 12, V * r * r / 2, 3 * tol);
  }
  SECTION("torus") {
    const double R = 1.0, r = 0.3;
    const auto m = mass_properties(torus(R, r), ms);
    const double V = 2 * pi * pi * R * r * r;
    CHECK(m.volume == Approx(V).epsilon(tol));
    check_inertia(m, V * (R * R / 2 + 5.0 / 8 * r * r), V * (R * R / 2 + 5.0 / 8 * r * r),
                  V * (R * R + 0.75 * r * r), 3 * tol);
  }
  SECTION("cone") {
    const double r = 0.7, h = 1.4;
    const auto m = mass_properties(cone(r, h), ms);
    const double V = pi * r * r * h / 3;
    CHECK(m.volume == Approx(V).epsilon(tol));
    test::require_near(m.centroid, vec3(0, 0, h / 4), 1e-3);
    const double ixx = V * (3.0 / 20 * r * r + 3.0 / 80 * h * h);
    check_inertia(m, ixx, ixx, 0.3 * V * r * r, 3 * tol);
  }
  SECTION("Steinmetz solid: V = 16 r^3 / 3") {
    const double r = 0.9;
    const Solid st = cylinder(r) & cylinder(r).rotate(vec3(0, 1, 0), pi / 2);
    const auto m = mass_properties(st, ms);
    CHECK(m.volume == Approx(16 * r * r * r / 3).epsilon(tol));
    test::require_near(m.centroid, vec3(0), 1e-4);
  }
  SECTION("the adaptive depth follows the tolerance") {
    MassSettings coarse;
    coarse.tolerance = 1e-2;
    const auto a = mass_properties(sphere(1.0), coarse);
    const auto b = mass_properties(sphere(1.0), ms);
    CHECK(a.depth <= b.depth);
    CHECK(a.volume == Approx(4.0 / 3 * pi).epsilon(1e-2));
  }
}

TEST_CASE("mass properties: settings, progress, cancel and errors", "[implicit]") {
  MassSettings ms;
  ms.bounds = Box3(vec3(-1), vec3(1));
  const auto h = mass_properties(half_space(vec3(0, 0, 1), 0.0), ms);  // lower half of the cube
  CHECK(h.volume == Approx(4.0).epsilon(1e-9));
  test::require_near(h.centroid, vec3(0, 0, -0.5), 1e-9);
  const auto empty = mass_properties(sphere(1.0) & sphere(1.0, vec3(5, 0, 0)));
  CHECK(empty.volume == 0.0);
  int calls = 0;
  MassSettings p;
  p.progress = [&](const ProgressInfo&) { ++calls; return true; };
  (void)mass_properties(sphere(1.0), p);
  CHECK(calls > 0);
  MassSettings c;
  c.cancel.cancel();
  CHECK_GEOM_ERROR(mass_properties(sphere(1.0), c), Cancelled, "");
  MassSettings stop;
  stop.progress = [](const ProgressInfo&) { return false; };
  CHECK_GEOM_ERROR(mass_properties(sphere(1.0), stop), Cancelled, "");
  MassSettings bad;
  bad.tolerance = 0;
  CHECK_GEOM_ERROR(mass_properties(sphere(1.0), bad), InvalidArgument, "mass_properties: tolerance must be positive");
  bad.tolerance = 1e-3;
  bad.max_depth = 13;
  CHECK_GEOM_ERROR(mass_properties(sphere(1.0), bad), InvalidArgument,
                   "mass_properties: max_depth must be in [1, 12], got 13");
  CHECK_GEOM_ERROR(mass_properties(half_space(vec3(0, 0, 1), 0.0)), InvalidArgument,
                   "mass_properties: the solid is unbounded; intersect it with a bounded solid or give bounds");
  MassSettings infb;
  infb.bounds = Box3(vec3(-1), vec3(1, 1, INFINITY));
  CHECK_GEOM_ERROR(mass_properties(sphere(1.0), infb), InvalidArgument, "mass_properties: bounds must be finite");
}
