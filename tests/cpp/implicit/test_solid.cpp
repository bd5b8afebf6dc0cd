// Solids: every primitive against its analytic field, exact distances
// against brute force, transforms, CSG truth tables, blends, skeletons and
// the errors of the builders.
#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include <geom/implicit/implicit.hpp>

#include "implicit_helpers.hpp"

using namespace geom;
using std::numbers::pi;

namespace {

double value(const Solid& s, const vec3& p) { return PointEvaluator(compile(s.field())).eval(p); }

void check_field(const Solid& s, const std::function<double(const vec3&)>& ref, double lo = -3,
                 double hi = 3, double tol = 1e-12) {
  PointEvaluator ev(compile(s.field()));
  for (int i = 0; i < 500; ++i) {
    const vec3 p = test::uniform3(lo, hi);
    const double r = ref(p);
    INFO("at (" << p.x << ", " << p.y << ", " << p.z << ")");
    REQUIRE(ev.eval(p) == Approx(r).epsilon(tol).margin(tol));
  }
}

// Brute-force check of an exact signed distance: |f(q)| equals the distance
// from q to a dense sample of the surface (which overestimates it by at most
// `spacing`), and the sign follows `inside`.
void check_exact_sdf(const Solid& s, const std::vector<vec3>& surface,
                     const std::function<bool(const vec3&)>& inside, double spacing,
                     double lo = -2.5, double hi = 2.5, int queries = 120) {
  PointEvaluator ev(compile(s.field()));
  for (int i = 0; i < queries; ++i) {
    const vec3 q = test::uniform3(lo, hi);
    double d = INFINITY;
    for (const vec3& p : surface) d = std::min(d, glm::length(p - q));
    const double f = ev.eval(q);
    INFO("at (" << q.x << ", " << q.y << ", " << q.z << "): field " << f << ", sampled distance "
                << d);
    REQUIRE(std::fabs(f) <= d + 1e-12);
    REQUIRE(std::fabs(f) >= d - spacing);
    if (d > spacing) REQUIRE((f < 0) == inside(q));
  }
}

// Samples of an axis box surface with half extents h, spacing about `step`.
std::vector<vec3> box_surface(const vec3& h, double step) {
  std::vector<vec3> s;
  for (int axis = 0; axis < 3; ++axis) {
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const int nu = int(std::ceil(2 * h[u] / step)) + 1, nv = int(std::ceil(2 * h[v] / step)) + 1;
    for (double side : {-1.0, 1.0})
      for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nv; ++j) {
          vec3 p;
          p[axis] = side * h[axis];
          p[u] = -h[u] + 2 * h[u] * i / (nu - 1);
          p[v] = -h[v] + 2 * h[v] * j / (nv - 1);
          s.push_back(p);
        }
  }
  return s;
}

// Signed distance to a point set's convex hull surface is not needed: for
// Minkowski sums (rounded box, capsule) the exact field is the distance to
// the core minus r, and the core distance is brute-forced.
double brute_distance(const std::vector<vec3>& pts, const vec3& q) {
  double d = INFINITY;
  for (const vec3& p : pts) d = std::min(d, glm::length(p - q));
  return d;
}

}  // namespace

TEST_CASE("primitives: fields match their formulas", "[implicit]") {
  check_field(half_space(vec3(1, 2, 2), -3.0),
              [](const vec3& p) { return (p.x + 2 * p.y + 2 * p.z - 3) / 3; });
  check_field(sphere(1.5, vec3(0.5, -0.2, 0.1)),
              [](const vec3& p) { return glm::length(p - vec3(0.5, -0.2, 0.1)) - 1.5; });
  check_field(ellipsoid(vec3(2, 1, 0.5)), [](const vec3& p) {
    return p.x * p.x / 4 + p.y * p.y + p.z * p.z / 0.25 - 1;
  });
  check_field(ellipsoid_distance(vec3(2, 1, 0.5)), [](const vec3& p) {
    const double k0 = glm::length(p / vec3(2, 1, 0.5)), k1 = glm::length(p / vec3(4, 1, 0.25));
    return k0 * (k0 - 1) / k1;
  });
  check_field(box(vec3(2, 1, 3), vec3(0.1, 0.2, 0.3)), [](const vec3& p) {
    const vec3 q = glm::abs(p - vec3(0.1, 0.2, 0.3)) - vec3(1, 0.5, 1.5);
    return glm::length(glm::max(q, vec3(0.0))) + std::min(std::max({q.x, q.y, q.z}), 0.0);
  });
  check_field(rounded_box(vec3(2, 1, 3), 0.25), [](const vec3& p) {
    const vec3 q = glm::abs(p) - vec3(0.75, 0.25, 1.25);
    return glm::length(glm::max(q, vec3(0.0))) + std::min(std::max({q.x, q.y, q.z}), 0.0) - 0.25;
  });
  check_field(cylinder(0.7), [](const vec3& p) { return std::hypot(p.x, p.y) - 0.7; });
  check_field(cylinder(0.7, 2.0), [](const vec3& p) {
    const double a = std::hypot(p.x, p.y) - 0.7, b = std::fabs(p.z) - 1.0;
    return std::min(std::max(a, b), 0.0) + std::hypot(std::max(a, 0.0), std::max(b, 0.0));
  });
  check_field(cone(0.4), [](const vec3& p) {
    return std::hypot(p.x, p.y) * std::cos(0.4) - std::fabs(p.z) * std::sin(0.4);
  });
  check_field(cone(1.0, 2.0), [](const vec3& p) {
    const double l = std::hypot(1.0, 2.0);
    return std::max((std::hypot(p.x, p.y) * 2 + (p.z - 2) * 1) / l, -p.z);
  });
  check_field(capsule(vec3(-1, 0, 0), vec3(1, 1, 0), 0.3), [](const vec3& p) {
    const vec3 a(-1, 0, 0), ba = vec3(2, 1, 0);
    const double t = std::clamp(glm::dot(p - a, ba) / glm::dot(ba, ba), 0.0, 1.0);
    return glm::length(p - a - t * ba) - 0.3;
  });
  check_field(torus(1.2, 0.4), [](const vec3& p) {
    return std::hypot(std::hypot(p.x, p.y) - 1.2, p.z) - 0.4;
  });
  mat3 m(0.0);
  m[0][0] = 1;
  m[1][1] = 2;
  m[2][2] = -1;
  m[1][0] = 0.5;  // column 1, row 0: only the symmetric part counts
  check_field(quadric(m, vec3(0.1, -0.2, 0.3), -0.5), [](const vec3& p) {
    return p.x * p.x + 2 * p.y * p.y - p.z * p.z + 0.5 * p.x * p.y + 0.1 * p.x - 0.2 * p.y +
           0.3 * p.z - 0.5;
  });
  check_field(superellipsoid(vec3(1, 2, 0.5), 3.0, 1.5), [](const vec3& p) {
    return std::pow(std::fabs(p.x), 3) + std::pow(std::fabs(p.y / 2), 3) +
           std::pow(std::fabs(p.z / 0.5), 3) - 1.5;
  }, -3, 3, 1e-11);
  check_field(superquadric(vec3(1, 2, 0.5), 0.5, 1.5), [](const vec3& p) {
    const double xy = std::pow(std::pow(std::fabs(p.x), 2 / 1.5) + std::pow(std::fabs(p.y / 2), 2 / 1.5),
                               1.5 / 0.5);
    return xy + std::pow(std::fabs(p.z / 0.5), 2 / 0.5) - 1;
  }, -3, 3, 1e-11);
  const double w = 2 * pi / 1.7;
  check_field(gyroid(1.7, 0.2), [w](const vec3& p) {
    const double g = std::sin(w * p.x) * std::cos(w * p.y) + std::sin(w * p.y) * std::cos(w * p.z) +
                     std::sin(w * p.z) * std::cos(w * p.x);
    return std::fabs(g) - 0.2;
  });
  check_field(tpms(Tpms::SchwarzP, 1.7, 0.0), [w](const vec3& p) {
    return std::cos(w * p.x) + std::cos(w * p.y) + std::cos(w * p.z);
  });
  check_field(tpms(Tpms::Diamond, 1.7, 0.1), [w](const vec3& p) {
    const double sx = std::sin(w * p.x), sy = std::sin(w * p.y), sz = std::sin(w * p.z);
    const double cx = std::cos(w * p.x), cy = std::cos(w * p.y), cz = std::cos(w * p.z);
    return std::fabs(sx * sy * sz + sx * cy * cz + cx * sy * cz + cx * cy * sz) - 0.1;
  });
}

TEST_CASE("primitives: exact distances against brute force", "[implicit]") {
  SECTION("sphere") {
    std::vector<vec3> s;
    const int n = 300;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; j < 2 * n; ++j) {
        const double th = pi * i / n, ph = pi * j / n;
        s.push_back(vec3(0.2, 0, 0) + 1.2 * vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
      }
    check_exact_sdf(sphere(1.2, vec3(0.2, 0, 0)), s,
                    [](const vec3& q) { return glm::length(q - vec3(0.2, 0, 0)) < 1.2; }, 0.02);
  }
  SECTION("box") {
    const vec3 h(1, 0.5, 0.75);
    check_exact_sdf(box(2.0 * h), box_surface(h, 0.02),
                    [h](const vec3& q) { return glm::all(glm::lessThan(glm::abs(q), h)); }, 0.02);
  }
  SECTION("rounded box: core box distance minus r") {
    const vec3 h(1, 0.5, 0.75);
    const double r = 0.3;
    const auto core_surface = box_surface(h - vec3(r), 0.02);
    const Solid s = rounded_box(2.0 * h, r);
    PointEvaluator ev(compile(s.field()));
    for (int i = 0; i < 120; ++i) {
      const vec3 q = test::uniform3(-2, 2);
      const bool in_core = glm::all(glm::lessThan(glm::abs(q), h - vec3(r)));
      const double dc = brute_distance(core_surface, q);
      const double ref = (in_core ? -dc : dc) - r;
      REQUIRE(ev.eval(q) == Approx(ref).margin(0.02));
    }
  }
  SECTION("capped cylinder") {
    const double r = 0.8, hh = 0.6;
    std::vector<vec3> s;
    for (int i = 0; i < 320; ++i) {
      const double a = 2 * pi * i / 320;
      for (int j = 0; j <= 80; ++j) s.push_back(vec3(r * std::cos(a), r * std::sin(a), -hh + 2 * hh * j / 80));
      for (int j = 0; j <= 50; ++j)
        for (double z : {-hh, hh}) s.push_back(vec3(r * j / 50 * std::cos(a), r * j / 50 * std::sin(a), z));
    }
    check_exact_sdf(cylinder(r, 2 * hh), s,
                    [&](const vec3& q) { return std::hypot(q.x, q.y) < r && std::fabs(q.z) < hh; },
                    0.025);
  }
  SECTION("capsule: segment distance minus r") {
    const vec3 a(-0.5, -0.3, 0.2), b(0.7, 0.4, -0.1);
    std::vector<vec3> seg;
    for (int i = 0; i <= 4000; ++i) seg.push_back(a + (b - a) * (i / 4000.0));
    PointEvaluator ev(compile(capsule(a, b, 0.4).field()));
    for (int i = 0; i < 300; ++i) {
      const vec3 q = test::uniform3(-2, 2);
      REQUIRE(ev.eval(q) == Approx(brute_distance(seg, q) - 0.4).margin(1e-3));
    }
  }
  SECTION("torus") {
    const double R = 1.0, r = 0.35;
    std::vector<vec3> s;
    for (int i = 0; i < 600; ++i)
      for (int j = 0; j < 200; ++j) {
        const double u = 2 * pi * i / 600, v = 2 * pi * j / 200;
        s.push_back(vec3((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)));
      }
    check_exact_sdf(torus(R, r), s,
                    [&](const vec3& q) { return std::hypot(std::hypot(q.x, q.y) - R, q.z) < r; },
                    0.015);
  }
  SECTION("half-space") {
    const vec3 n = glm::normalize(vec3(1, -2, 0.5));
    const vec3 u = glm::normalize(glm::cross(n, vec3(0, 0, 1))), v = glm::cross(n, u);
    std::vector<vec3> s;
    for (int i = -300; i <= 300; ++i)
      for (int j = -300; j <= 300; ++j) s.push_back(-0.4 * n + (i * 0.02) * u + (j * 0.02) * v);
    check_exact_sdf(half_space(vec3(1, -2, 0.5) * 3.0, 0.4 * 3.0 * glm::length(vec3(1, -2, 0.5))), s,
                    [&](const vec3& q) { return glm::dot(n, q) + 0.4 < 0; }, 0.015, -1.5, 1.5);
  }
  SECTION("infinite cylinder") {
    std::vector<vec3> s;
    for (int i = 0; i < 400; ++i)
      for (int j = -300; j <= 300; ++j)
        s.push_back(vec3(0.6 * std::cos(2 * pi * i / 400), 0.6 * std::sin(2 * pi * i / 400), j * 0.02));
    check_exact_sdf(cylinder(0.6), s, [](const vec3& q) { return std::hypot(q.x, q.y) < 0.6; },
                    0.015, -1.5, 1.5);
  }
  SECTION("infinite cone") {
    const double a = 0.5;
    std::vector<vec3> s;
    for (int i = 0; i < 500; ++i)
      for (int j = -400; j <= 400; ++j) {
        const double z = j * 0.01, rho = std::fabs(z) * std::tan(a), u = 2 * pi * i / 500;
        s.push_back(vec3(rho * std::cos(u), rho * std::sin(u), z));
      }
    check_exact_sdf(cone(a), s,
                    [a](const vec3& q) { return std::hypot(q.x, q.y) < std::fabs(q.z) * std::tan(a); },
                    0.015, -1.2, 1.2);
  }
}

TEST_CASE("transforms: the inverse map is applied to the coordinates", "[implicit]") {
  const Solid b = box(vec3(2, 1, 0.5));
  const auto bf = [](const vec3& p) {
    const vec3 q = glm::abs(p) - vec3(1, 0.5, 0.25);
    return glm::length(glm::max(q, vec3(0.0))) + std::min(std::max({q.x, q.y, q.z}), 0.0);
  };
  check_field(b.translate(vec3(1, 2, 3)), [&](const vec3& p) { return bf(p - vec3(1, 2, 3)); });
  // Rotation by 90° about z maps x to y: the rotated box is long along y.
  check_field(b.rotate(vec3(0, 0, 2), pi / 2), [&](const vec3& p) { return bf(vec3(p.y, -p.x, p.z)); },
              -3, 3, 1e-12);
  // The same rotation as a quaternion (w, x, y, z) and as Euler angles.
  const double c = std::cos(pi / 4), s = std::sin(pi / 4);
  check_field(b.rotate(vec4(c, 0, 0, s) * 3.0), [&](const vec3& p) { return bf(vec3(p.y, -p.x, p.z)); });
  check_field(b.rotate_euler(vec3(0, 0, pi / 2)), [&](const vec3& p) { return bf(vec3(p.y, -p.x, p.z)); });
  // Euler angles: x first, then y, then z (extrinsic).
  const Solid e = b.rotate_euler(vec3(0.3, -0.5, 1.1));
  const Solid chain = b.rotate(vec3(1, 0, 0), 0.3).rotate(vec3(0, 1, 0), -0.5).rotate(vec3(0, 0, 1), 1.1);
  check_field(e, [&](const vec3& p) { return value(chain, p); });
  // Uniform scale keeps a distance exact.
  check_field(b.scale(2.5), [&](const vec3& p) { return 2.5 * bf(p / 2.5); });
  // Non-uniform scale: f(p / s) · min(s), never more than the distance.
  check_field(b.scale(vec3(2, 1, 0.5)), [&](const vec3& p) { return 0.5 * bf(p / vec3(2, 1, 0.5)); });
  check_field(sphere(1, vec3(1, 0, 0)).mirror(vec3(2, 0, 0), 0.0),
              [](const vec3& p) { return glm::length(p - vec3(-1, 0, 0)) - 1; });
  check_field(sphere(1).mirror(vec3(0, 0, 1), 2.0),
              [](const vec3& p) { return glm::length(p - vec3(0, 0, 4)) - 1; });
  mat4 m(1.0);
  m[0][0] = 2;   // x stretched by 2
  m[1][0] = 0.5; // shear: x += 0.5 y
  m[3] = vec4(1, -1, 0.5, 1);
  const mat4 inv = glm::inverse(m);
  check_field(b.transform(m), [&](const vec3& p) { return bf(vec3(inv * vec4(p, 1.0))); });
  // The bounds hint follows the transforms.
  const Box3 h = b.translate(vec3(1, 0, 0)).scale(2.0).bounds_hint();
  test::require_near(h.min, vec3(0, -1, -0.5), 1e-12);
  test::require_near(h.max, vec3(4, 1, 0.5), 1e-12);
  CHECK(b.rotate(vec3(0, 0, 1), 0.3).bounds_hint().contains(Box3(vec3(-1, -0.5, -0.25), vec3(1, 0.5, 0.25))));
  // Offsets and shells.
  check_field(sphere(1).offset(0.25), [](const vec3& p) { return glm::length(p) - 1.25; });
  check_field(sphere(1).offset(-0.25), [](const vec3& p) { return glm::length(p) - 0.75; });
  check_field(sphere(1).shell(0.2), [](const vec3& p) { return std::fabs(glm::length(p) - 1) - 0.1; });
}

TEST_CASE("CSG: truth tables on labelled points and De Morgan identities", "[implicit]") {
  const Solid A = sphere(1.0, vec3(-0.5, 0, 0)), B = sphere(1.0, vec3(0.5, 0, 0));
  // Labelled points: in A only, in B only, in both, in neither.
  struct Label {
    vec3 p;
    bool a, b;
  };
  const Label pts[] = {{vec3(-1.2, 0, 0), true, false},
                       {vec3(1.2, 0, 0), false, true},
                       {vec3(0, 0, 0), true, true},
                       {vec3(0, 2, 0), false, false},
                       {vec3(3, 0, 0), false, false}};
  const auto in = [](const Solid& s, const vec3& p) { return value(s, p) < 0; };
  for (const Label& l : pts) {
    CHECK(in(A, l.p) == l.a);
    CHECK(in(B, l.p) == l.b);
    CHECK(in(A | B, l.p) == (l.a || l.b));
    CHECK(in(A & B, l.p) == (l.a && l.b));
    CHECK(in(A - B, l.p) == (l.a && !l.b));
    CHECK(in(B - A, l.p) == (l.b && !l.a));
    CHECK(in(~A, l.p) == !l.a);
    CHECK(in(unite(A, B), l.p) == (l.a || l.b));
    CHECK(in(intersect(A, B), l.p) == (l.a && l.b));
    CHECK(in(difference(A, B), l.p) == (l.a && !l.b));
  }
  // De Morgan: ~(A | B) == ~A & ~B and ~(A & B) == ~A | ~B, value for value;
  // A - B == A & ~B.
  PointEvaluator e1(compile((~(A | B)).field())), e2(compile((~A & ~B).field()));
  PointEvaluator e3(compile((~(A & B)).field())), e4(compile((~A | ~B).field()));
  PointEvaluator e5(compile((A - B).field())), e6(compile((A & ~B).field()));
  for (int i = 0; i < 1000; ++i) {
    const vec3 p = test::uniform3(-2, 2);
    REQUIRE(e1.eval(p) == e2.eval(p));
    REQUIRE(e3.eval(p) == e4.eval(p));
    REQUIRE(e5.eval(p) == e6.eval(p));
  }
  // n-ary forms equal the nested binary ones.
  std::vector<Solid> many;
  for (int i = 0; i < 13; ++i) many.push_back(sphere(0.4, test::uniform3(-1, 1)));
  Solid nested_u = many[0], nested_i = many[0];
  for (std::size_t i = 1; i < many.size(); ++i) {
    nested_u = nested_u | many[i];
    nested_i = nested_i & many[i];
  }
  PointEvaluator nu(compile(unite(many).field())), bu(compile(nested_u.field()));
  PointEvaluator ni(compile(intersect(many).field())), bi(compile(nested_i.field()));
  for (int i = 0; i < 300; ++i) {
    const vec3 p = test::uniform3(-1.5, 1.5);
    REQUIRE(nu.eval(p) == bu.eval(p));
    REQUIRE(ni.eval(p) == bi.eval(p));
  }
  // Bounds hints: union covers both, intersection the overlap, complement all.
  CHECK((A | B).bounds_hint().contains(Box3(vec3(-1.5, -1, -1), vec3(1.5, 1, 1))));
  CHECK((A & B).bounds_hint() == Box3(vec3(-0.5, -1, -1), vec3(0.5, 1, 1)));
  CHECK(!(~A).bounds_hint().is_finite());
}

TEST_CASE("blends: smooth Booleans differ from sharp ones only near both surfaces", "[implicit]") {
  const Solid A = sphere(1.0, vec3(-0.6, 0, 0)), B = box(vec3(1.2)).translate(vec3(0.6, 0, 0));
  const double r = 0.3;
  PointEvaluator fa(compile(A.field())), fb(compile(B.field()));
  PointEvaluator su(compile(smooth_union(A, B, r).field()));
  PointEvaluator si(compile(smooth_intersection(A, B, r).field()));
  PointEvaluator sd(compile(smooth_difference(A, B, r).field()));
  for (int i = 0; i < 2000; ++i) {
    const vec3 p = test::uniform3(-2, 2);
    const double a = fa.eval(p), b = fb.eval(p);
    const double u = su.eval(p), n = si.eval(p), d = sd.eval(p);
    // Below the sharp result by at most r/4, equal where |a − b| >= r.
    REQUIRE(u <= std::min(a, b) + 1e-12);
    REQUIRE(u >= std::min(a, b) - r / 4 - 1e-12);
    REQUIRE(n >= std::max(a, b) - 1e-12);
    REQUIRE(n <= std::max(a, b) + r / 4 + 1e-12);
    REQUIRE(d >= std::max(a, -b) - 1e-12);
    if (std::fabs(a - b) >= r) {
      REQUIRE(u == Approx(std::min(a, b)).margin(1e-12));
      REQUIRE(n == Approx(std::max(a, b)).margin(1e-12));
    }
  }
  // The blend is smooth: the gradient is continuous across a == b.
  test::check_evaluators(smooth_union(A, B, r).field(), test::random_points(200, -2, 2));
  CHECK(smooth_min(Expr(1.0), Expr(1.0), 0.4).value() == Approx(0.9));
  CHECK(smooth_max(Expr(1.0), Expr(1.0), 0.4).value() == Approx(1.1));
}

TEST_CASE("arrays: linear and polar copies", "[implicit]") {
  const Solid s = sphere(0.2);
  const Solid la = linear_array(s, 5, vec3(1, 0, 0));
  for (int i = 0; i < 5; ++i) CHECK(value(la, vec3(i, 0, 0)) == Approx(-0.2));
  CHECK(value(la, vec3(0.5, 0, 0)) == Approx(0.3));
  CHECK(value(la, vec3(5, 0, 0)) == Approx(0.8));
  const Solid pa = polar_array(sphere(0.2, vec3(1, 0, 0)), 6, vec3(0, 0, 1));
  for (int i = 0; i < 6; ++i)
    CHECK(value(pa, vec3(std::cos(pi * i / 3), std::sin(pi * i / 3), 0)) == Approx(-0.2).margin(1e-12));
  CHECK(value(pa, vec3(std::cos(pi / 6), std::sin(pi / 6), 0)) > 0.0);
  const Solid half = polar_array(sphere(0.2, vec3(1, 0, 0)), 3, vec3(0, 0, 1), pi);
  CHECK(value(half, vec3(0, 1, 0)) > 0.0);  // copies at 0, 60°, 120°
  CHECK(value(half, vec3(std::cos(pi / 3), std::sin(pi / 3), 0)) == Approx(-0.2).margin(1e-12));
}

TEST_CASE("skeletons: distances, falloffs and blobby solids", "[implicit]") {
  // Distances to a point, a segment and a triangle.
  check_field(Solid(skeleton_distance(Skeleton::point(vec3(1, 2, 3), 1))),
              [](const vec3& p) { return glm::length(p - vec3(1, 2, 3)); });
  const vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  std::vector<vec3> tri;
  const int n = 400;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) tri.push_back(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
  PointEvaluator td(compile(skeleton_distance(Skeleton::triangle(a, b, c, 1))));
  for (int i = 0; i < 150; ++i) {
    const vec3 q = test::uniform3(-1.5, 2);
    REQUIRE(td.eval(q) == Approx(brute_distance(tri, q)).margin(4e-3));
  }
  // A degenerate triangle falls back to the longest edge.
  PointEvaluator dd(compile(skeleton_distance(Skeleton::triangle(a, b, vec3(0.5, 0, 0), 1))));
  CHECK(dd.eval(vec3(0.5, 1, 0)) == Approx(1.0));
  CHECK(dd.eval(vec3(2, 0, 0)) == Approx(1.0));
  // Falloffs: F(0) = 1, F(R) = 0, Wyvill's polynomial in between.
  const Skeleton p = Skeleton::point(vec3(0), 2.0);
  const auto density = [&](Falloff f, double r, double B = 1.0) {
    return blobby_density(std::span(&p, 1), f, B).evaluate(vec3(r, 0, 0));
  };
  for (double r : {0.0, 0.3, 1.0, 1.7, 2.0, 2.5}) {
    const double s = std::min(r * r / 4, 1.0);
    CHECK(density(Falloff::Wyvill, r) ==
          Approx(-4.0 / 9 * s * s * s + 17.0 / 9 * s * s - 22.0 / 9 * s + 1).margin(1e-14));
    CHECK(density(Falloff::Blinn, r, 1.5) == Approx(std::exp(-1.5 * r * r / 4)));
    const double t = r / 2;
    const double meta = t <= 1.0 / 3 ? 1 - 3 * t * t : t <= 1 ? 1.5 * (1 - t) * (1 - t) : 0.0;
    CHECK(density(Falloff::Metaball, r) == Approx(meta).margin(1e-14));
  }
  // Two point blobs whose spheres of influence overlap join in the middle.
  const Skeleton two[] = {Skeleton::point(vec3(-0.6, 0, 0), 1.0), Skeleton::point(vec3(0.6, 0, 0), 1.0)};
  const Solid joined = blobby(two, Falloff::Wyvill, 0.2);
  CHECK(value(joined, vec3(0, 0, 0)) < 0);
  const Solid apart = blobby(two, Falloff::Wyvill, 0.9);
  CHECK(value(apart, vec3(0, 0, 0)) > 0);
  CHECK(value(apart, vec3(0.6, 0, 0)) < 0);
  // Negative weights carve; Booleans apply to blobby fields.
  const Skeleton carve[] = {Skeleton::point(vec3(0), 1.0), Skeleton::point(vec3(0), 0.5, -2.0)};
  CHECK(value(blobby(carve, Falloff::Wyvill, 0.1), vec3(0, 0, 0)) > 0);
  CHECK(value(blobby(carve, Falloff::Wyvill, 0.1), vec3(0.7, 0, 0)) < 0);
  const Solid cut = joined - box(vec3(4), vec3(2, 0, 0));
  CHECK(value(cut, vec3(-0.6, 0, 0)) < 0);
  CHECK(value(cut, vec3(0.6, 0, 0)) > 0);
  // Bounds hints hold the whole solid (Wyvill support R; Blinn where the
  // density can still reach iso).
  const Solid bl = blobby(two, Falloff::Blinn, 0.5, 1.0);
  const Box3 h = bl.bounds_hint();
  PointEvaluator be(compile(bl.field()));
  for (int i = 0; i < 2000; ++i) {
    const vec3 q = test::uniform3(-4, 4);
    if (!h.contains(q)) REQUIRE(be.eval(q) >= 0.0);
  }
  CHECK(h.is_finite());
  test::check_evaluators(joined.field(), test::random_points(200, -2, 2));
}

TEST_CASE("ellipsoid_distance is negative at the center", "[implicit]") {
  const Solid e = ellipsoid_distance(vec3(2, 1, 0.5));
  CHECK(value(e, vec3(0.0)) < 0.0);
  CHECK(value(e, vec3(1e-200, 0, 0)) < 0.0);
  CHECK(value(e, vec3(2, 0, 0)) == Approx(0.0).margin(1e-15));
  CHECK(value(e, vec3(3, 0, 0)) == Approx(1.0));  // along an axis: the distance
}

TEST_CASE("solid builders: errors name the builder, condition and values", "[implicit]") {
  const Solid s = sphere(1.0);
  CHECK_GEOM_ERROR(sphere(-1.0), InvalidArgument, "sphere: radius must be a positive number, got -1");
  CHECK_GEOM_ERROR(sphere(1.0, vec3(NAN, 0, 0)), InvalidArgument, "sphere: center must be finite");
  CHECK_GEOM_ERROR(ellipsoid(vec3(1, 0, 1)), InvalidArgument, "ellipsoid: radii must be positive, got (1, 0, 1)");
  CHECK_GEOM_ERROR(ellipsoid_distance(vec3(1, -1, 1)), InvalidArgument, "ellipsoid_distance: radii must be positive");
  CHECK_GEOM_ERROR(box(vec3(1, 1, -2)), InvalidArgument, "box: size must be positive, got (1, 1, -2)");
  CHECK_GEOM_ERROR(box(vec3(1), vec3(INFINITY, 0, 0)), InvalidArgument, "box: center must be finite");
  CHECK_GEOM_ERROR(rounded_box(vec3(1, 2, 3), 0.6), InvalidArgument,
                   "rounded_box: radius must be at most half the smallest size (0.5), got 0.6");
  CHECK_GEOM_ERROR(rounded_box(vec3(1, 2, 3), 0.0), InvalidArgument, "rounded_box: radius must be a positive number, got 0");
  CHECK_GEOM_ERROR(rounded_box(vec3(0, 2, 3), 0.1), InvalidArgument, "rounded_box: size must be positive");
  CHECK_GEOM_ERROR(cylinder(0.0), InvalidArgument, "cylinder: radius must be a positive number, got 0");
  CHECK_GEOM_ERROR(cylinder(1.0, -2.0), InvalidArgument, "cylinder: height must be a positive number, got -2");
  CHECK_GEOM_ERROR(cone(2.0), InvalidArgument, "cone: the half-angle must be in (0, pi/2) radians, got 2");
  CHECK_GEOM_ERROR(cone(-1.0, 1.0), InvalidArgument, "cone: radius must be a positive number, got -1");
  CHECK_GEOM_ERROR(cone(1.0, 0.0), InvalidArgument, "cone: height must be a positive number, got 0");
  CHECK_GEOM_ERROR(capsule(vec3(0), vec3(1), 0.0), InvalidArgument, "capsule: radius must be a positive number");
  CHECK_GEOM_ERROR(capsule(vec3(NAN), vec3(1), 1.0), InvalidArgument, "capsule: a must be finite");
  CHECK_GEOM_ERROR(capsule(vec3(0), vec3(INFINITY), 1.0), InvalidArgument, "capsule: b must be finite");
  CHECK_GEOM_ERROR(torus(1.0, 1.5), InvalidArgument,
                   "torus: the minor radius must be smaller than the major radius (r=1.5, R=1)");
  CHECK_GEOM_ERROR(torus(-1.0, 0.5), InvalidArgument, "torus: major radius must be a positive number, got -1");
  CHECK_GEOM_ERROR(torus(1.0, 0.0), InvalidArgument, "torus: minor radius must be a positive number, got 0");
  mat3 bad(1.0);
  bad[1][2] = NAN;
  CHECK_GEOM_ERROR(quadric(bad, vec3(0), 0), InvalidArgument, "quadric: matrix entries must be finite, got nan");
  CHECK_GEOM_ERROR(quadric(mat3(1.0), vec3(NAN), 0), InvalidArgument, "quadric: b must be finite");
  CHECK_GEOM_ERROR(quadric(mat3(1.0), vec3(0), INFINITY), InvalidArgument, "quadric: d must be finite, got inf");
  CHECK_GEOM_ERROR(superellipsoid(vec3(1), 0.0), InvalidArgument, "superellipsoid: exponent must be a positive number, got 0");
  CHECK_GEOM_ERROR(superellipsoid(vec3(-1), 2.0), InvalidArgument, "superellipsoid: radii must be positive");
  CHECK_GEOM_ERROR(superellipsoid(vec3(1), 2.0, -1.0), InvalidArgument, "superellipsoid: level must be a positive number, got -1");
  CHECK_GEOM_ERROR(superquadric(vec3(1), 0.0, 1.0), InvalidArgument, "superquadric: e1 must be a positive number, got 0");
  CHECK_GEOM_ERROR(superquadric(vec3(1), 1.0, -1.0), InvalidArgument, "superquadric: e2 must be a positive number, got -1");
  CHECK_GEOM_ERROR(superquadric(vec3(0), 1.0, 1.0), InvalidArgument, "superquadric: radii must be positive");
  CHECK_GEOM_ERROR(half_space(vec3(0), 1.0), InvalidArgument, "half_space: the normal must not be zero");
  CHECK_GEOM_ERROR(half_space(vec3(NAN), 1.0), InvalidArgument, "half_space: normal must be finite");
  CHECK_GEOM_ERROR(half_space(vec3(1), NAN), InvalidArgument, "half_space: offset must be finite, got nan");
  CHECK_GEOM_ERROR(gyroid(0.0, 0.1), InvalidArgument, "tpms: period must be a positive number, got 0");
  CHECK_GEOM_ERROR(tpms(Tpms::SchwarzP, 1.0, -0.1), InvalidArgument,
                   "tpms: thickness must be a non-negative number, got -0.1");
  CHECK_GEOM_ERROR(s.translate(vec3(NAN)), InvalidArgument, "Solid::translate: offset must be finite");
  CHECK_GEOM_ERROR(s.rotate(vec3(0), 1.0), InvalidArgument, "Solid::rotate: the axis must not be zero");
  CHECK_GEOM_ERROR(s.rotate(vec3(NAN), 1.0), InvalidArgument, "Solid::rotate: axis must be finite");
  CHECK_GEOM_ERROR(s.rotate(vec3(1, 0, 0), INFINITY), InvalidArgument, "Solid::rotate: angle must be finite, got inf");
  CHECK_GEOM_ERROR(s.rotate(vec4(0)), InvalidArgument, "Solid::rotate: quaternion must not be zero");
  CHECK_GEOM_ERROR(s.rotate(vec4(NAN)), InvalidArgument, "Solid::rotate: quaternion must be finite");
  CHECK_GEOM_ERROR(s.rotate_euler(vec3(NAN)), InvalidArgument, "Solid::rotate_euler: angles must be finite");
  CHECK_GEOM_ERROR(s.scale(0.0), InvalidArgument, "Solid::scale: the factor must be a positive number, got 0");
  CHECK_GEOM_ERROR(s.scale(vec3(1, -1, 1)), InvalidArgument, "Solid::scale: the factors must be positive, got (1, -1, 1)");
  CHECK_GEOM_ERROR(s.mirror(vec3(0), 0.0), InvalidArgument, "Solid::mirror: the normal must not be zero");
  CHECK_GEOM_ERROR(s.mirror(vec3(NAN), 0.0), InvalidArgument, "Solid::mirror: normal must be finite");
  CHECK_GEOM_ERROR(s.mirror(vec3(1), NAN), InvalidArgument, "Solid::mirror: offset must be finite");
  mat4 m(1.0);
  m[0][3] = 1.0;
  CHECK_GEOM_ERROR(s.transform(m), InvalidArgument, "Solid::transform: the last row must be (0, 0, 0, 1), got (1, 0, 0, 1)");
  mat4 sing(1.0);
  sing[2][2] = 0.0;
  CHECK_GEOM_ERROR(s.transform(sing), InvalidArgument, "Solid::transform: the 3x3 part must be invertible (determinant 0)");
  mat4 inf(1.0);
  inf[1][1] = INFINITY;
  CHECK_GEOM_ERROR(s.transform(inf), InvalidArgument, "Solid::transform: the matrix must be finite");
  CHECK_GEOM_ERROR(s.offset(NAN), InvalidArgument, "Solid::offset: the distance must be finite, got nan");
  CHECK_GEOM_ERROR(s.shell(0.0), InvalidArgument, "Solid::shell: the thickness must be a positive number, got 0");
  CHECK_GEOM_ERROR(unite(std::span<const Solid>()), InvalidArgument, "unite: needs at least one solid");
  CHECK_GEOM_ERROR(intersect(std::span<const Solid>()), InvalidArgument, "intersect: needs at least one solid");
  CHECK_GEOM_ERROR(smooth_union(s, s, 0.0), InvalidArgument, "smooth_union: the blend radius must be a positive number, got 0");
  CHECK_GEOM_ERROR(smooth_intersection(s, s, -1.0), InvalidArgument, "smooth_intersection: the blend radius must be a positive number, got -1");
  CHECK_GEOM_ERROR(smooth_difference(s, s, NAN), InvalidArgument, "smooth_difference: the blend radius must be a positive number, got nan");
  CHECK_GEOM_ERROR(smooth_min(x(), y(), 0.0), InvalidArgument, "smooth_min: the blend radius must be a positive number, got 0");
  CHECK_GEOM_ERROR(linear_array(s, 0, vec3(1)), InvalidArgument, "linear_array: count must be in [1, 100000], got 0");
  CHECK_GEOM_ERROR(linear_array(s, 100001, vec3(1)), InvalidArgument, "count must be in [1, 100000], got 100001");
  CHECK_GEOM_ERROR(linear_array(s, 2, vec3(NAN)), InvalidArgument, "linear_array: step must be finite");
  CHECK_GEOM_ERROR(polar_array(s, -1, vec3(0, 0, 1)), InvalidArgument, "polar_array: count must be in [1, 100000], got -1");
  CHECK_GEOM_ERROR(polar_array(s, 3, vec3(0, 0, 1), NAN), InvalidArgument, "polar_array: angle must be finite, got nan");
  CHECK_GEOM_ERROR(polar_array(s, 3, vec3(0)), InvalidArgument, "Solid::rotate: the axis must not be zero");
  const Skeleton ok = Skeleton::point(vec3(0), 1.0);
  CHECK_GEOM_ERROR(blobby(std::span<const Skeleton>()), InvalidArgument, "blobby: needs at least one skeleton");
  CHECK_GEOM_ERROR(blobby(std::span(&ok, 1), Falloff::Wyvill, 0.0), InvalidArgument, "blobby: iso level must be a positive number, got 0");
  CHECK_GEOM_ERROR(blobby(std::span(&ok, 1), Falloff::Blinn, 0.5, -1.0), InvalidArgument, "blobby: blobbiness must be a positive number, got -1");
  const Skeleton bad_sk[] = {ok, Skeleton::segment(vec3(0), vec3(1), -2.0)};
  CHECK_GEOM_ERROR(blobby(bad_sk), InvalidArgument, "blobby: skeleton 1: radius must be a positive number, got -2");
  const Skeleton bad_w[] = {Skeleton::point(vec3(0), 1.0, NAN)};
  CHECK_GEOM_ERROR(blobby(bad_w), InvalidArgument, "blobby: skeleton 0: weight must be finite, got nan");
  const Skeleton bad_p[] = {Skeleton::triangle(vec3(0), vec3(1), vec3(INFINITY), 1.0)};
  CHECK_GEOM_ERROR(blobby(bad_p), InvalidArgument, "blobby: skeleton 0: c must be finite");
}
