#include <geom/render/camera.hpp>

#include <cmath>

#include "support/test_support.hpp"

using geom::Box3;
using geom::Camera;
using geom::Projection;
using geom::vec3;
using geom::View;

TEST_CASE("Camera: frame is orthonormal and right-handed", "[render]") {
  const Camera c(vec3(3, -4, 2), vec3(0, 0, 0.5), vec3(0, 0, 1), 40.0);
  CHECK(glm::length(c.forward()) == Approx(1.0));
  CHECK(glm::dot(c.right(), c.forward()) == Approx(0.0).margin(1e-15));
  CHECK(glm::dot(c.true_up(), c.forward()) == Approx(0.0).margin(1e-15));
  test::require_near(glm::cross(c.right(), c.true_up()), -c.forward(), 1e-14);
  CHECK(c.true_up().z > 0.0);
  // view_matrix maps the eye to the origin and the centre onto -z.
  const geom::vec4 e = c.view_matrix() * geom::vec4(c.eye(), 1.0);
  test::require_near(vec3(e), vec3(0.0), 1e-12);
  const geom::vec4 q = c.view_matrix() * geom::vec4(c.center(), 1.0);
  CHECK(q.z == Approx(-glm::length(c.center() - c.eye())));
}

TEST_CASE("Camera: project inverts ray for both projections", "[render]") {
  for (auto proj : {Projection::Perspective, Projection::Orthographic}) {
    const Camera c(vec3(2, -5, 3), vec3(0.2, 0.1, 0.0), vec3(0, 0, 1), 35.0, proj, 3.0, 0.1, 100.0);
    for (int i = 0; i < 20; ++i) {
      const double px = test::uniform(0, 640), py = test::uniform(0, 480), t = test::uniform(1, 8);
      const geom::Ray r = c.ray(px, py, 640, 480);
      CHECK(glm::length(r.direction) == Approx(1.0));
      const vec3 q = c.project(r.at(t), 640, 480);
      CHECK(q.x == Approx(px).margin(1e-9));
      CHECK(q.y == Approx(py).margin(1e-9));
    }
    // The image centre looks at the centre of interest; y grows downwards.
    const geom::Ray mid = c.ray(320, 240, 640, 480);
    test::require_near(mid.direction, c.forward(), 1e-12);
    CHECK(c.project(c.center() + c.true_up(), 640, 480).y < 240.0);
    CHECK(c.project(c.center() + c.right(), 640, 480).x > 320.0);
    if (proj == Projection::Orthographic) {
      // Rays are parallel and the ortho height spans the image height.
      test::require_near(c.ray(0, 0, 640, 480).direction, c.forward(), 1e-15);
      const vec3 top = c.project(c.center() + 1.5 * c.true_up(), 640, 480);
      CHECK(top.y == Approx(0.0).margin(1e-9));
    } else {
      // fov_y spans the image height.
      const geom::Ray top = c.ray(320, 0, 640, 480);
      CHECK(std::acos(glm::dot(top.direction, c.forward())) * 180 / 3.14159265358979323846 ==
            Approx(17.5));
    }
  }
}

TEST_CASE("Camera: standard views and names", "[render]") {
  CHECK(geom::view_direction(View::Front) == vec3(0, -1, 0));
  CHECK(geom::view_direction(View::Top) == vec3(0, 0, 1));
  CHECK(geom::view_direction(View::Right) == vec3(1, 0, 0));
  test::require_near(geom::view_direction(View::Iso), glm::normalize(vec3(1, -1, 1)), 1e-15);
  for (View v : {View::Front, View::Back, View::Left, View::Right, View::Top, View::Bottom, View::Iso,
                 View::ThreeQuarter}) {
    CHECK(geom::parse_view(geom::to_string(v)) == v);
    const Camera c = Camera::framing(Box3(vec3(-1), vec3(1)), v);
    test::require_near(c.forward(), -geom::view_direction(v), 1e-12);
  }
  CHECK(geom::parse_view("SIDE") == View::Right);
  CHECK(geom::parse_view("default") == View::ThreeQuarter);
  CHECK(geom::parse_projection("ortho") == Projection::Orthographic);
  CHECK_GEOM_ERROR((void)geom::parse_view("diagonal"), InvalidArgument, "unknown view 'diagonal'");
  CHECK_GEOM_ERROR((void)geom::parse_projection("fisheye"), InvalidArgument,
                   "unknown projection 'fisheye' (expected perspective or orthographic)");
  // Top view: +y is up in the picture.
  const Camera top = Camera::framing(Box3(vec3(-1), vec3(1)), View::Top);
  CHECK(top.project(vec3(0, 1, 0), 400, 300).y < 150.0);
}

TEST_CASE("Camera::framing keeps the whole box in the picture", "[render]") {
  const Box3 box(vec3(-2, 1, 0), vec3(3, 2, 0.5));
  for (auto proj : {Projection::Perspective, Projection::Orthographic})
    for (double aspect : {0.5, 1.0, 16.0 / 9.0})
      for (View v : {View::Front, View::Top, View::Iso, View::ThreeQuarter}) {
        const int h = 300, w = static_cast<int>(std::lround(300 * aspect));
        const Camera c = Camera::framing(box, v, proj, static_cast<double>(w) / h);
        for (int i = 0; i < 8; ++i) {
          const vec3 q = c.project(box.corner(i), w, h);
          CHECK(q.x > 0.0);
          CHECK(q.x < w);
          CHECK(q.y > 0.0);
          CHECK(q.y < h);
          CHECK(q.z > c.near());
          CHECK(q.z < c.far());
        }
      }
}

TEST_CASE("Camera: invalid arguments", "[render]") {
  const vec3 o(0.0), z(0, 0, 1);
  CHECK_GEOM_ERROR(Camera(o, o, z), InvalidArgument, "eye must differ from center");
  CHECK_GEOM_ERROR(Camera(o, vec3(0, 0, 5), z), InvalidArgument, "up must not be zero or parallel");
  CHECK_GEOM_ERROR(Camera(o, vec3(1, 0, 0), vec3(0.0)), InvalidArgument, "up must not be zero");
  CHECK_GEOM_ERROR(Camera(o, vec3(1, 0, 0), z, 180.0), InvalidArgument, "fov_y must be in (0, 180) degrees (got 180");
  CHECK_GEOM_ERROR(Camera(o, vec3(1, 0, 0), z, 30.0, Projection::Orthographic, -1.0), InvalidArgument,
                   "ortho_height must be positive");
  CHECK_GEOM_ERROR(Camera(o, vec3(1, 0, 0), z, 30.0, Projection::Perspective, 1.0, 2.0, 1.0),
                   InvalidArgument, "need 0 < near < far (got near=2");
  CHECK_GEOM_ERROR(Camera(vec3(NAN), vec3(1, 0, 0), z), InvalidArgument, "must be finite");
  CHECK_GEOM_ERROR((void)Camera::framing(Box3()), InvalidArgument, "box must be finite and not empty");
  CHECK_GEOM_ERROR((void)Camera::framing(Box3(o, z), View::Iso, Projection::Perspective, 0.0),
                   InvalidArgument, "aspect must be positive");
}
