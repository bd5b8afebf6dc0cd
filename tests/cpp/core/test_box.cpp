#include <geom/core/box.hpp>

#include <limits>

#include "support/test_support.hpp"

using geom::Box3;
using geom::vec3;

TEST_CASE("Box3: the default box is empty and the identity of unite", "[core]") {
  const Box3 e;
  CHECK(e.is_empty());
  CHECK_FALSE(e.is_finite());
  CHECK(e.volume() == 0.0);
  CHECK(e.size() == vec3(0.0));
  const Box3 b(vec3(0), vec3(1, 2, 3));
  CHECK(unite(e, b) == b);
  CHECK(unite(b, e) == b);
  CHECK(intersection(e, b).is_empty());
  CHECK(b.contains(e));
  CHECK_FALSE(e.contains(vec3(0)));
}

TEST_CASE("Box3: expand, center, size, volume", "[core]") {
  Box3 b;
  b.expand(vec3(1, -1, 2)).expand(vec3(-1, 3, 0));
  CHECK(b.min == vec3(-1, -1, 0));
  CHECK(b.max == vec3(1, 3, 2));
  CHECK(b.center() == vec3(0, 1, 1));
  CHECK(b.size() == vec3(2, 4, 2));
  CHECK(b.volume() == 16.0);
  CHECK(b.longest_axis() == 1);
  CHECK(b.is_finite());
  CHECK(b.diagonal() == Approx(std::sqrt(24.0)));
  const Box3 point(vec3(1), vec3(1));
  CHECK_FALSE(point.is_empty());
  CHECK(point.volume() == 0.0);
  CHECK(b.padded(1).min == vec3(-2, -2, -1));
  CHECK(Box3(vec3(0), vec3(1)).padded(-0.6).is_empty());
  for (int i = 0; i < 8; ++i) CHECK(b.contains(b.corner(i)));
}

TEST_CASE("Box3: union and intersection agree with point membership", "[core]") {
  for (int trial = 0; trial < 500; ++trial) {
    Box3 a, b;
    a.expand(test::uniform3(-2, 2)).expand(test::uniform3(-2, 2));
    b.expand(test::uniform3(-2, 2)).expand(test::uniform3(-2, 2));
    const Box3 u = unite(a, b), i = intersection(a, b);
    CHECK(u.contains(a));
    CHECK(u.contains(b));
    CHECK(a.contains(i));
    CHECK(b.contains(i));
    CHECK(a.intersects(b) == !i.is_empty());
    for (int k = 0; k < 20; ++k) {
      const vec3 p = test::uniform3(-2.5, 2.5);
      CHECK(i.contains(p) == (a.contains(p) && b.contains(p)));
      if (a.contains(p) || b.contains(p)) CHECK(u.contains(p));
    }
  }
}

TEST_CASE("Box3: everything is infinite and contains any finite point", "[core]") {
  const Box3 all = Box3::everything();
  CHECK_FALSE(all.is_empty());
  CHECK_FALSE(all.is_finite());
  CHECK(all.contains(vec3(1e300, -1e300, 0)));
}
