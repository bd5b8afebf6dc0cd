#include <geom/render/render_solid.hpp>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>

#include <geom/implicit/solid.hpp>

#include "render_test_util.hpp"
#include "support/test_support.hpp"

using geom::Camera;
using geom::Image;
using geom::Light;
using geom::Projection;
using geom::RenderSettings;
using geom::vec3;
using geom::vec4;
using geom::View;

namespace {

RenderSettings small(int w, int h) {
  RenderSettings s;
  s.width = w;
  s.height = h;
  return s;
}

// The 12 triangles of the axis-aligned box [lo, hi], outward.
geom::Mesh box_mesh(const vec3& lo, const vec3& hi) {
  geom::Mesh m;
  for (int i = 0; i < 8; ++i) m.positions.push_back(geom::Box3(lo, hi).corner(i));
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

// Mean and worst channel difference over pixels whose 7 x 7 neighbourhood is
// fully covered in `cover` (away from silhouettes).
std::pair<double, double> interior_difference(const Image& a, const Image& b, const Image& cover,
                                              int min_pixels = 1000) {
  double sum = 0.0, worst = 0.0;
  int n = 0;
  for (int y = 3; y < a.height() - 3; ++y)
    for (int x = 3; x < a.width() - 3; ++x) {
      bool inside = true;
      for (int dy = -3; dy <= 3 && inside; ++dy)
        for (int dx = -3; dx <= 3 && inside; ++dx) inside = cover.at(x + dx, y + dy).a > 0.999;
      if (!inside) continue;
      const vec4 d = glm::abs(a.at(x, y) - b.at(x, y));
      const double e = std::max({d.r, d.g, d.b});
      sum += e;
      worst = std::max(worst, e);
      ++n;
    }
  REQUIRE(n > min_pixels);
  return {sum / n, worst};
}

}  // namespace

TEST_CASE("render(Solid): orthographic sphere silhouette covers pi r^2 pixels", "[render]") {
  const geom::Solid ball = geom::sphere(1.0);
  const Camera cam(vec3(0, -5, 0), vec3(0.0), vec3(0, 0, 1), 30.0, Projection::Orthographic, 3.0, 1.0, 10.0);
  RenderSettings s = small(240, 240);  // 80 pixels per unit
  s.transparent_background = true;
  s.filter = geom::FilterKind::Box;
  const double exact = std::numbers::pi * 80.0 * 80.0;
  for (bool adaptive : {true, false}) {
    s.adaptive = adaptive;
    const Image img = geom::render(ball, cam, s);
    CHECK(rtest::channel_sum(img, 3) == Approx(exact).epsilon(1e-3));
  }
}

TEST_CASE("render(Solid): ray-cast box and sphere agree with their rasterized meshes", "[render]") {
  RenderSettings s = small(160, 120);
  s.transparent_background = true;
  s.lights.push_back(Light::point(vec3(-3, -4, 5), 0.3));
  {
    const vec3 lo(-1.0, -0.6, -0.4), hi(0.8, 0.7, 0.5);
    const geom::Solid part = geom::box(hi - lo, 0.5 * (lo + hi));
    const geom::Mesh mesh = box_mesh(lo, hi);
    s.shading = geom::Shading::Flat;
    for (View v : {View::Iso, View::ThreeQuarter}) {
      const Camera cam = Camera::framing(geom::Box3(lo, hi), v, Projection::Perspective, 160.0 / 120.0);
      const Image rc = geom::render(part, cam, s);
      const Image ra = geom::render(mesh, cam, s);
      const auto [mean, worst] = interior_difference(ra, rc, rc);
      CHECK(mean < 1e-3);
      CHECK(worst < 0.01);
    }
  }
  {
    const vec3 c(0.2, 0.1, -0.3);
    s.shading = geom::Shading::Phong;
    const Camera cam = Camera::framing(geom::Box3(c - vec3(1.0), c + vec3(1.0)), View::ThreeQuarter,
                                       Projection::Orthographic, 160.0 / 120.0);
    const Image rc = geom::render(geom::sphere(1.0, c), cam, s);
    const Image ra = geom::render(rtest::icosphere(1.0, c, 5), cam, s);
    const auto [mean, worst] = interior_difference(ra, rc, rc);
    CHECK(mean < 3e-3);
    CHECK(worst < 0.03);
  }
}

TEST_CASE("render(Solid): CSG tapes shortened per tile give the exact picture", "[render]") {
  // Union of spheres: compare with the analytic ray caster of the same
  // spheres (every sample traced: no adaptive shortcut hides a difference).
  std::vector<std::pair<vec3, double>> balls = {
      {vec3(0, 0, 0), 0.8}, {vec3(1.1, 0.2, 0.1), 0.5}, {vec3(-0.9, -0.4, 0.3), 0.45}, {vec3(0.1, 0.3, 0.9), 0.4}};
  geom::Solid part = geom::sphere(balls[0].second, balls[0].first);
  geom::Box3 box;
  for (const auto& [c, r] : balls) {
    part = part | geom::sphere(r, c);
    box.expand(geom::Box3(c - vec3(r), c + vec3(r)));
  }
  RenderSettings s = small(120, 90);
  s.samples = {2};
  s.adaptive = false;
  s.transparent_background = true;
  const Camera cam = Camera::framing(box, View::ThreeQuarter, Projection::Perspective, 120.0 / 90.0);
  const Image a = geom::render(part, cam, s);
  const Image b = geom::render_hits(rtest::spheres_hits(balls), box, cam, s);
  // Same hits up to the hit tolerance; only silhouette samples can flip.
  const auto [mean, w] = interior_difference(a, b, b, 300);
  CHECK(mean < 1e-4);
  CHECK(w < 2e-3);
  CHECK(rtest::channel_sum(a, 3) == Approx(rtest::channel_sum(b, 3)).epsilon(1e-3));
}

TEST_CASE("render(Solid): hard shadows by shadow rays", "[render]") {
  // A ball above a slab, light from straight above: the slab's top is dark
  // right under the ball and lit elsewhere.
  const geom::Solid scene = geom::box(vec3(4, 4, 0.4), vec3(0, 0, -0.2)) | geom::sphere(0.5, vec3(0, 0, 1.0));
  const Camera top(vec3(0, -0.01, 8), vec3(0.0), vec3(0, 1, 0), 30.0, Projection::Orthographic, 5.0, 1.0, 20.0);
  RenderSettings s = small(100, 100);  // 20 pixels per unit
  s.lights = {Light::directional(vec3(0.3, 0, 1))};
  // Shadow of the ball on z = 0: the disc of radius ~0.52 around x = -0.3;
  // its part outside the ball's own disc (radius 0.5 around the origin) is
  // seen at x = -0.7, pixel 36; x = 1.5 is lit.
  const int in_x = 36, out_x = 80;
  const Image img = geom::render(scene, top, s);
  CHECK(img.at(in_x, 50).r < 0.5 * img.at(out_x, 50).r);
  s.shadows = false;
  const Image lit = geom::render(scene, top, s);
  CHECK(lit.at(in_x, 50).r == Approx(lit.at(out_x, 50).r).margin(1e-3));
}

TEST_CASE("render(Solid): default framing, empty and unbounded solids, errors", "[render]") {
  RenderSettings s = small(64, 48);
  const Image img = geom::render(geom::torus(1.0, 0.3), s, View::Iso);
  CHECK(img.width() == 64);
  // The centre of a torus is a hole: background (white) there, surface around.
  CHECK(img.at(32, 24).r == Approx(1.0).margin(1e-3));
  double dark = 1.0;
  for (float v : img.data()) dark = std::min(dark, double(v));
  CHECK(dark < 0.5);
  const geom::Solid nothing = geom::sphere(1.0) & geom::sphere(1.0, vec3(5, 0, 0));
  const Image empty = geom::render(nothing, s);
  CHECK(*std::min_element(empty.data().begin(), empty.data().end()) == Approx(1.0f));
  CHECK_GEOM_ERROR((void)geom::render(geom::half_space(vec3(0, 0, 1), 0.0), s), InvalidArgument,
                   "render: the solid must be bounded");
  CHECK_GEOM_ERROR((void)geom::solid_hits(geom::sphere(1.0), geom::Box3(), 1e-6), InvalidArgument,
                   "solid_hits: bounds must be finite and not empty");
  CHECK_GEOM_ERROR((void)geom::solid_hits(geom::sphere(1.0), geom::Box3(vec3(-1), vec3(1)), 0.0), InvalidArgument,
                   "solid_hits: tolerance must be positive (got 0");
  s.hit_tolerance = 0.5;
  CHECK_GEOM_ERROR((void)geom::render(geom::sphere(1.0), s), InvalidArgument,
                   "RenderSettings: hit_tolerance must be in (0, 0.1) (got 0.5)");
}

TEST_CASE("render_hits: a factory may prove regions empty", "[render]") {
  // A factory that answers "nothing here" for every region but the whole
  // bounds: the picture is background; the sphere factory is not.
  const geom::Box3 box(vec3(-1), vec3(1));
  int calls = 0;
  std::mutex m;
  const geom::HitFunctionFactory empty = [&](const geom::Box3&) {
    std::lock_guard<std::mutex> lock(m);
    ++calls;
    return geom::HitFunction();
  };
  RenderSettings s = small(40, 30);
  s.transparent_background = true;
  const Camera cam = Camera::framing(box, View::Iso, Projection::Perspective, 40.0 / 30.0);
  CHECK(rtest::channel_sum(geom::render_hits(empty, box, cam, s), 3) == 0.0);
  CHECK(calls > 6);  // tiles x slabs, at least one per tile
  CHECK(rtest::channel_sum(geom::render_hits(rtest::sphere_hits(vec3(0.0), 1.0), box, cam, s), 3) > 100.0);
}
