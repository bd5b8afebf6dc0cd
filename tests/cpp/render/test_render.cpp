#include <geom/render/render.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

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

// Orthographic front camera on the unit sphere at the origin: 100 pixels per
// unit in a 300 x 300 picture.
Camera front_ortho() {
  return Camera(vec3(0, -5, 0), vec3(0.0), vec3(0, 0, 1), 30.0, Projection::Orthographic, 3.0, 1.0, 10.0);
}

RenderSettings small(int w, int h) {
  RenderSettings s;
  s.width = w;
  s.height = h;
  return s;
}

double luminance(const vec4& c) { return c.r + c.g + c.b; }

// Pixel (x, y) with the largest value of `f`.
template <class F>
std::pair<int, int> argmax(const Image& img, F&& f) {
  double best = -1e300;
  std::pair<int, int> at{0, 0};
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      if (const double v = f(img.at(x, y)); v > best) {
        best = v;
        at = {x, y};
      }
  return at;
}

}  // namespace

TEST_CASE("render: orthographic sphere silhouette covers pi r^2 pixels", "[render]") {
  const geom::Mesh sphere = rtest::icosphere(1.0, vec3(0.0), 5);
  RenderSettings s = small(300, 300);
  s.transparent_background = true;
  const double exact = std::numbers::pi * 100.0 * 100.0;
  for (auto f : {geom::FilterKind::Box, geom::FilterKind::Lanczos3}) {
    s.filter = f;
    const Image img = geom::render(sphere, front_ortho(), s);
    REQUIRE(img.channels() == 4);
    // Coverage (alpha) integrates to the projected area; the inscribed
    // polyhedron is a hair smaller than the sphere (level 5: 0.05 %).
    CHECK(rtest::channel_sum(img, 3) == Approx(exact).epsilon(2e-3));
    int count = 0;
    for (int y = 0; y < 300; ++y)
      for (int x = 0; x < 300; ++x) count += img.at(x, y).a > 0.5;
    CHECK(count == Approx(exact).epsilon(3e-3));
  }
  // The ray cast analytic sphere: the same, tighter.
  s.filter = geom::FilterKind::Box;
  const Image rc = geom::render_hits(rtest::sphere_hits(vec3(0.0), 1.0), geom::Box3(vec3(-1), vec3(1)),
                                     front_ortho(), s);
  CHECK(rtest::channel_sum(rc, 3) == Approx(exact).epsilon(5e-4));
}

TEST_CASE("render: the brightest pixel lies where the light's reflection predicts", "[render]") {
  const geom::Mesh sphere = rtest::icosphere(1.0, vec3(0.0), 5);
  const Camera cam = front_ortho();
  const vec3 l = glm::normalize(vec3(1.0, -1.0, 1.2));
  const vec3 v = -cam.forward();
  for (auto model : {geom::SpecularModel::Blinn, geom::SpecularModel::Phong}) {
    RenderSettings s = small(300, 300);
    s.background = vec3(0.0);
    s.lights = {Light::directional(l, 1.0)};
    s.material = {vec3(1.0), 0.0, 0.0, 1.0, 300.0, model};
    // Specular only: the peak is where the mirror direction of the light
    // points at the viewer, i.e. the normal is the halfway vector.
    const vec3 n = glm::normalize(l + v);
    const double ex = 150.0 + 100.0 * glm::dot(n, cam.right());
    const double ey = 150.0 - 100.0 * glm::dot(n, cam.true_up());
    for (const Image& img : {geom::render(sphere, cam, s),
                             geom::render_hits(rtest::sphere_hits(vec3(0.0), 1.0),
                                               geom::Box3(vec3(-1), vec3(1)), cam, s)}) {
      const auto [x, y] = argmax(img, luminance);
      CHECK(x + 0.5 == Approx(ex).margin(1.5));
      CHECK(y + 0.5 == Approx(ey).margin(1.5));
    }
  }
  // Diffuse only: the peak is where the normal points at the light.
  RenderSettings s = small(300, 300);
  s.background = vec3(0.0);
  s.lights = {Light::directional(l, 1.0)};
  s.material = {vec3(1.0), 0.0, 1.0, 0.0, 1.0, geom::SpecularModel::Blinn};
  const Image img = geom::render(sphere, cam, s);
  const auto [x, y] = argmax(img, luminance);
  CHECK(x + 0.5 == Approx(150.0 + 100.0 * glm::dot(l, cam.right())).margin(3.0));
  CHECK(y + 0.5 == Approx(150.0 - 100.0 * glm::dot(l, cam.true_up())).margin(3.0));
}

TEST_CASE("render: rasterized mesh and ray-cast solid of the same part agree", "[render]") {
  const vec3 c(0.3, -0.2, 0.5);
  const geom::Mesh mesh = rtest::icosphere(1.0, c, 5);
  const geom::Box3 box(c - vec3(1.0), c + vec3(1.0));
  RenderSettings s = small(200, 150);
  s.transparent_background = true;
  s.lights.push_back(Light::point(c + vec3(-2, -3, 3), 0.4));
  for (auto proj : {Projection::Perspective, Projection::Orthographic}) {
    const Camera cam = Camera::framing(box, View::ThreeQuarter, proj, 200.0 / 150.0);
    const Image a = geom::render(mesh, cam, s);
    const Image b = geom::render_hits(rtest::sphere_hits(c, 1.0), box, cam, s);
    double sum = 0.0, worst = 0.0;
    int n = 0;
    for (int y = 3; y < 147; ++y)
      for (int x = 3; x < 197; ++x) {
        // Away from the silhouette: the 7 x 7 neighbourhood is fully covered.
        bool inside = true;
        for (int dy = -3; dy <= 3 && inside; ++dy)
          for (int dx = -3; dx <= 3 && inside; ++dx) inside = b.at(x + dx, y + dy).a > 0.999;
        if (!inside) continue;
        const vec4 d = glm::abs(a.at(x, y) - b.at(x, y));
        const double e = std::max({d.r, d.g, d.b});
        sum += e;
        worst = std::max(worst, e);
        ++n;
      }
    REQUIRE(n > 2500);
    CHECK(sum / n < 2e-3);
    CHECK(worst < 0.02);
  }
}

TEST_CASE("render: the same picture for any number of threads", "[render]") {
  const geom::Mesh mesh = rtest::icosphere(1.0, vec3(0.0), 3);
  RenderSettings s = small(97, 61);
  s.samples = {3, geom::SampleLayout::Jittered, 5};
  s.wireframe = true;
  s.ground_shadow = true;
  const Image a = geom::render(mesh, s);
  s.threads = 1;
  const Image b = geom::render(mesh, s);
  CHECK(std::equal(a.data().begin(), a.data().end(), b.data().begin()));
  const geom::Box3 box(vec3(-1), vec3(1));
  const Camera cam = Camera::framing(box, View::Iso, Projection::Perspective, 97.0 / 61.0);
  const Image c = geom::render_hits(rtest::sphere_hits(vec3(0.0), 1.0), box, cam, s);
  s.threads = 0;
  const Image d = geom::render_hits(rtest::sphere_hits(vec3(0.0), 1.0), box, cam, s);
  CHECK(std::equal(c.data().begin(), c.data().end(), d.data().begin()));
}

TEST_CASE("render: no cracks and no double coverage between triangles", "[render]") {
  // A square of 2 x 2 units cut into 2 * 37^2 thin triangles, seen
  // orthographically at 100 pixels per unit with one sample per pixel.
  const geom::Mesh quad = rtest::grid_quad(-1.0, 1.0, -1.0, 1.0, 0.0, 37);
  const Camera cam(vec3(0.013, 0.007, 5), vec3(0.013, 0.007, 0), vec3(0, 1, 0), 30.0,
                   Projection::Orthographic, 3.0, 1.0, 10.0);
  RenderSettings s = small(300, 300);
  s.samples = {1};
  s.filter = geom::FilterKind::Box;
  s.transparent_background = true;
  const Image img = geom::render(quad, cam, s);
  int covered = 0;
  for (int y = 0; y < 300; ++y)
    for (int x = 0; x < 300; ++x) {
      const double a = img.at(x, y).a;
      CHECK((a == 0.0 || a == 1.0));
      covered += a == 1.0;
    }
  // Every pixel centre in the square and no other: 200 x 200 pixels.
  CHECK(covered == 200 * 200);
}

TEST_CASE("render: back-face culling", "[render]") {
  const geom::Mesh sphere = rtest::icosphere(1.0, vec3(0.0), 3);
  RenderSettings s = small(120, 90);
  const Image a = geom::render(sphere, s);
  s.cull_back_faces = true;
  const Image b = geom::render(sphere, s);
  // A closed mesh looks the same with culling.
  CHECK(std::equal(a.data().begin(), a.data().end(), b.data().begin()));
  // One triangle facing away from the camera disappears with culling.
  geom::Mesh tri;
  tri.positions = {{-1, 0, -1}, {1, 0, -1}, {0, 0, 1}};
  tri.triangles = {{0, 2, 1}};  // normal +y: away from the front camera at -y
  const Camera cam = Camera::framing(geom::Box3(vec3(-1, 0, -1), vec3(1, 0, 1)), View::Front);
  s.transparent_background = true;
  CHECK(rtest::channel_sum(geom::render(tri, cam, s), 3) == 0.0);
  s.cull_back_faces = false;
  const Image seen = geom::render(tri, cam, s);
  CHECK(rtest::channel_sum(seen, 3) > 100.0);
  // Without culling the back face is lit from the viewer's side.
  CHECK(seen.at(60, 45).r > 0.1);
  tri.triangles = {{0, 1, 2}};
  s.cull_back_faces = true;
  CHECK(rtest::channel_sum(geom::render(tri, cam, s), 3) == Approx(rtest::channel_sum(seen, 3)));
}

TEST_CASE("render: triangles crossing the near plane are clipped", "[render]") {
  // A large floor; the eye stands above it looking at the horizon, so most
  // floor triangles have vertices behind the camera.
  const geom::Mesh floor = rtest::grid_quad(-100, 100, -100, 100, 0.0, 4);
  const Camera cam(vec3(0, 0, 1), vec3(0, 10, 1), vec3(0, 0, 1), 60.0, Projection::Perspective, 2.0, 0.05, 500.0);
  RenderSettings s = small(160, 120);
  s.transparent_background = true;
  const Image img = geom::render(floor, cam, s);
  for (int x = 0; x < 160; ++x) {
    CHECK(img.at(x, 119).a == Approx(1.0).margin(1e-4));  // floor right below the horizon
    CHECK(img.at(x, 0).a == Approx(0.0).margin(1e-4));    // sky
  }
  // The floor's far edge at y = 100 is seen 1 unit below eye level:
  // 60 rows * (1/100) / tan(30 deg) below the centre row.
  const double edge_row = 60.0 + 60.0 * (1.0 / 100.0) / std::tan(std::numbers::pi / 6);
  CHECK(img.at(80, static_cast<int>(edge_row) + 2).a > 0.99);
  CHECK(img.at(80, static_cast<int>(edge_row) - 2).a < 0.01);
}

TEST_CASE("render: flat shading is constant on a face, Phong shading is not", "[render]") {
  geom::Mesh tri;
  tri.positions = {{-1, 0, -1}, {1, 0, -1}, {0, 0, 1}};
  tri.normals = {glm::normalize(vec3(-1, -1, 0)), glm::normalize(vec3(1, -1, 0)), vec3(0, -1, 0)};
  tri.triangles = {{0, 1, 2}};
  const Camera cam(vec3(0, -5, 0), vec3(0.0), vec3(0, 0, 1), 30.0, Projection::Orthographic, 2.5, 1.0, 10.0);
  RenderSettings s = small(100, 100);
  s.lights = {Light::directional(vec3(0.3, -1, 0.2))};
  s.shading = geom::Shading::Flat;
  const Image flat = geom::render(tri, cam, s);
  s.shading = geom::Shading::Phong;
  const Image phong = geom::render(tri, cam, s);
  CHECK(flat.at(35, 60).r == Approx(flat.at(65, 60).r).margin(1e-6));
  CHECK(std::fabs(phong.at(35, 60).r - phong.at(65, 60).r) > 0.02);
}

TEST_CASE("render: wireframe overdraws the visible edges", "[render]") {
  const geom::Mesh quad = rtest::grid_quad(-1, 1, -1, 1, 0, 1);  // two triangles, diagonal y = x
  const Camera cam(vec3(0, 0, 5), vec3(0.0), vec3(0, 1, 0), 30.0, Projection::Orthographic, 3.0, 1.0, 10.0);
  RenderSettings s = small(150, 150);
  s.wireframe = true;
  s.wire_width = 2.0;
  s.wire_color = vec3(1, 0, 0);
  s.lights = {Light::directional(vec3(0, 0, 1))};
  s.material.color = vec3(0, 0, 1);
  s.material.specular = 0.0;
  const Image img = geom::render(quad, cam, s);
  // On the diagonal: red; halfway between diagonal and border: blue.
  CHECK(img.at(75, 74).r > 0.6);
  CHECK(img.at(75, 74).b < 0.3);
  CHECK(img.at(60, 40).r < 0.05);
  CHECK(img.at(60, 40).b > 0.5);
  s.wireframe = false;
  CHECK(geom::render(quad, cam, s).at(75, 74).r < 0.05);
}

TEST_CASE("render: ground shadow below the object, and ray-cast shadows", "[render]") {
  const vec3 c(0, 0, 1);
  const geom::Mesh sphere = rtest::icosphere(1.0, c, 4);
  const geom::Box3 box(c - vec3(1.0), c + vec3(1.0));
  const Camera top(vec3(0, 0, 8), vec3(0.0), vec3(0, 1, 0), 30.0, Projection::Orthographic, 6.0, 1.0, 20.0);
  RenderSettings s = small(120, 120);  // 20 pixels per unit, origin at (60, 60)
  s.lights = {Light::directional(vec3(1, 0, 1))};
  s.ground_shadow = true;
  // The shadow of the sphere on z = 0 is the ellipse centred at x = -1 with
  // semi-axes sqrt(2) (x) and 1 (y): x = -1.8 is in it, x = +1.8 is not.
  const int in_x = 60 - 36, out_x = 60 + 36;
  for (const Image& img : {geom::render(sphere, top, s), geom::render_hits(rtest::sphere_hits(c, 1.0), box, top, s)}) {
    CHECK(img.at(in_x, 60).r == Approx(1.0 - s.shadow_strength).margin(0.02));
    CHECK(img.at(out_x, 60).r == Approx(1.0).margin(1e-3));
  }
  s.ground_shadow = false;
  CHECK(geom::render(sphere, top, s).at(in_x, 60).r == Approx(1.0).margin(1e-3));
  // Ray casting: a small sphere above the big one shadows its top.
  const auto two = rtest::spheres_hits({{vec3(0.0), 1.0}, {vec3(0, 0, 2), 0.5}});
  const Camera front = front_ortho();
  RenderSettings r = small(300, 300);
  r.lights = {Light::directional(vec3(0, 0, 1))};
  const geom::Box3 both(vec3(-1), vec3(1, 1, 2.5));
  const vec3 p = glm::normalize(vec3(0, -0.3, 0.95));
  const vec3 q = front.project(p, 300, 300);
  const Image lit = [&] {
    r.shadows = false;
    return geom::render_hits(two, both, front, r);
  }();
  r.shadows = true;
  const Image shadowed = geom::render_hits(two, both, front, r);
  const int px = static_cast<int>(q.x), py = static_cast<int>(q.y);
  CHECK(shadowed.at(px, py).r < 0.5 * lit.at(px, py).r);
  // Away from the shadow both agree.
  CHECK(shadowed.at(150, 200).r == Approx(lit.at(150, 200).r).margin(1e-6));
}

TEST_CASE("render: empty mesh, progress and cancellation", "[render]") {
  RenderSettings s = small(40, 30);
  s.background = vec3(0.5);
  const Image img = geom::render(geom::Mesh{}, s);
  CHECK(img.at(10, 10).r == Approx(geom::srgb_decode(0.5)).margin(1e-5));
  int calls = 0;
  s.progress = [&](const geom::ProgressInfo& info) {
    ++calls;
    CHECK(info.fraction >= 0.0);
    CHECK(info.fraction <= 1.0);
    return true;
  };
  (void)geom::render(rtest::icosphere(1, vec3(0.0), 2), s);
  CHECK(calls >= 2);
  s.progress = [](const geom::ProgressInfo&) { return false; };
  CHECK_GEOM_ERROR((void)geom::render(rtest::icosphere(1, vec3(0.0), 2), s), Cancelled, "");
  s.progress = nullptr;
  s.cancel.cancel();
  CHECK_GEOM_ERROR((void)geom::render(rtest::icosphere(1, vec3(0.0), 2), s), Cancelled, "");
  CHECK_GEOM_ERROR((void)geom::render_hits(rtest::sphere_hits(vec3(0.0), 1.0), geom::Box3(vec3(-1), vec3(1)),
                                           front_ortho(), s),
                   Cancelled, "");
}

TEST_CASE("render: invalid settings and inputs are rejected with a message", "[render]") {
  const geom::Mesh m = rtest::icosphere(1, vec3(0.0), 1);
  auto bad = [&](auto&& edit) {
    RenderSettings s = small(10, 10);
    edit(s);
    return s;
  };
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.width = 0; })), InvalidArgument,
                   "RenderSettings: width and height must be in [1, 16384] (got 0x10)");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.samples.k = 0; })), InvalidArgument,
                   "k must be in [1, 16]");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.background = vec3(2, 0, 0); })), InvalidArgument,
                   "background components must be in [0, 1]");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.material.shininess = 0.5; })), InvalidArgument,
                   "material.shininess must be >= 1 (got 0.5");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.material.diffuse = -1; })), InvalidArgument,
                   "material.diffuse must be finite and >= 0");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.wire_width = 0; })), InvalidArgument,
                   "wire_width must be positive");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.shadow_strength = 2; })), InvalidArgument,
                   "shadow_strength must be in [0, 1]");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.threads = -2; })), InvalidArgument,
                   "threads must be in [0, 1024] (got -2)");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.lights = {Light::directional(vec3(0.0))}; })),
                   InvalidArgument, "lights[0]: a directional light needs a nonzero direction");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.lights = {Light::point(vec3(0.0), -1.0)}; })),
                   InvalidArgument, "lights[0]: intensity and color must be >= 0");
  CHECK_GEOM_ERROR((void)geom::render(m, bad([](auto& s) { s.width = s.height = 16384; s.samples.k = 2; })),
                   InvalidArgument, "at most 2^28 samples");
  geom::Mesh broken = m;
  broken.triangles.push_back({0, 1, 999});
  CHECK_GEOM_ERROR((void)geom::render(broken, small(10, 10)), InvalidArgument, "triangle index out of range");
  const Camera cam = front_ortho();
  CHECK_GEOM_ERROR((void)geom::render_hits({}, geom::Box3(vec3(-1), vec3(1)), cam, small(10, 10)),
                   InvalidArgument, "render_hits: make_hit must be a callable");
  CHECK_GEOM_ERROR((void)geom::render_hits(rtest::sphere_hits(vec3(0.0), 1.0), geom::Box3(), cam, small(10, 10)),
                   InvalidArgument, "render_hits: bounds must be finite and not empty");
}
