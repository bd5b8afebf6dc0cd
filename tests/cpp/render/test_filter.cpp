#include <geom/render/filter.hpp>

#include <cmath>
#include <vector>

#include "support/test_support.hpp"

using geom::FilterKind;
using geom::Image;
using geom::SampleLayout;
using geom::SamplePattern;
using geom::vec2;
using geom::vec4;

namespace {

const FilterKind kAll[] = {FilterKind::Box, FilterKind::Tent, FilterKind::CatmullRom,
                           FilterKind::Mitchell, FilterKind::Lanczos3};

// Half-plane edge through the image centre at 20 degrees from the vertical:
// white where n·(p - c) > 0.
vec4 edge_scene(const vec2& p, double w, double h) {
  const double a = 20.0 * 3.14159265358979323846 / 180.0;
  const vec2 n(std::cos(a), std::sin(a));
  return glm::dot(n, p - vec2(w / 2, h / 2)) > 0.0 ? vec4(1, 1, 1, 1) : vec4(0, 0, 0, 1);
}

double rms(const Image& a, const Image& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.data().size(); ++i) s += std::pow(a.data()[i] - b.data()[i], 2);
  return std::sqrt(s / static_cast<double>(a.data().size()));
}

}  // namespace

TEST_CASE("filters integrate to one, vanish outside their radius, are symmetric", "[render]") {
  for (FilterKind f : kAll) {
    INFO(geom::to_string(f));
    const double r = geom::filter_radius(f);
    // Composite Simpson on [-r, r]; the kernels are piecewise smooth with
    // breaks at integers and half-integers, so use many panels.
    const int n = 24000;
    const double h = 2 * r / n;
    double s = geom::filter_weight(f, -r) + geom::filter_weight(f, r - 1e-15);
    for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * geom::filter_weight(f, -r + i * h);
    CHECK(s * h / 3 == Approx(1.0).margin(1e-6));
    CHECK(geom::filter_weight(f, r) == 0.0);
    CHECK(geom::filter_weight(f, -r - 0.1) == 0.0);
    CHECK(geom::filter_weight(f, 2 * r) == 0.0);
    for (double x : test::linspace(0.01, r - 0.01, 37))
      CHECK(geom::filter_weight(f, x) == Approx(geom::filter_weight(f, -x)).margin(1e-15));
  }
  // Closed forms at the centre: Mitchell (6 - 2B)/6 with B = 1/3 is 8/9;
  // Catmull-Rom interpolates (1 at 0, 0 at the integers).
  CHECK(geom::filter_weight(FilterKind::Mitchell, 0.0) == Approx(8.0 / 9.0));
  CHECK(geom::filter_weight(FilterKind::CatmullRom, 0.0) == 1.0);
  CHECK(geom::filter_weight(FilterKind::CatmullRom, 1.0) == 0.0);
  CHECK(geom::filter_weight(FilterKind::Tent, 0.25) == 0.75);
  CHECK(geom::filter_weight(FilterKind::Lanczos3, 1.0) == Approx(0.0).margin(1e-15));
  // Lanczos-3 is scaled to unit integral: its raw integral is 0.99706.
  CHECK(geom::filter_weight(FilterKind::Lanczos3, 0.0) == Approx(1.0 / 0.99706).epsilon(1e-4));
}

TEST_CASE("parse_filter and to_string", "[render]") {
  for (FilterKind f : kAll) CHECK(geom::parse_filter(geom::to_string(f)) == f);
  CHECK(geom::parse_filter("Catmull_Rom") == FilterKind::CatmullRom);
  CHECK(geom::parse_filter("LANCZOS") == FilterKind::Lanczos3);
  CHECK_GEOM_ERROR((void)geom::parse_filter("gauss"), InvalidArgument,
                   "parse_filter: unknown filter 'gauss' (expected box, tent, catmull-rom, mitchell or lanczos3)");
}

TEST_CASE("SamplePattern: positions stay in their sub-cell; jitter is deterministic", "[render]") {
  const SamplePattern regular{4, SampleLayout::Regular, 0};
  CHECK(regular.position(0, 0) == vec2(0.125, 0.125));
  CHECK(regular.position(7, 2) == vec2(1.875, 0.625));
  const SamplePattern jit{3, SampleLayout::Jittered, 42};
  for (int sy = 0; sy < 9; ++sy)
    for (int sx = 0; sx < 9; ++sx) {
      const vec2 p = jit.position(sx, sy);
      CHECK(p.x >= sx / 3.0);
      CHECK(p.x < (sx + 1) / 3.0);
      CHECK(p.y >= sy / 3.0);
      CHECK(p.y < (sy + 1) / 3.0);
      CHECK(p == jit.position(sx, sy));
    }
  const SamplePattern other{3, SampleLayout::Jittered, 43};
  CHECK(other.position(1, 1) != jit.position(1, 1));
  CHECK_GEOM_ERROR(SamplePattern{17}.validate(), InvalidArgument, "k must be in [1, 16] (got 17)");
  CHECK_GEOM_ERROR(SamplePattern{0}.validate(), InvalidArgument, "(got 0)");
}

TEST_CASE("reconstruct: a constant stays constant for every filter and layout", "[render]") {
  for (FilterKind f : kAll)
    for (auto layout : {SampleLayout::Regular, SampleLayout::Jittered}) {
      const SamplePattern pat{3, layout, 7};
      const Image img = geom::supersample([](const vec2&) { return vec4(0.3, 0.6, 0.9, 0.5); }, 9, 7,
                                          pat, f, 4);
      for (int y = 0; y < 7; ++y)
        for (int x = 0; x < 9; ++x) {
          const vec4 c = img.at(x, y);
          CHECK(c.r == Approx(0.3).margin(1e-5));
          CHECK(c.a == Approx(0.5).margin(1e-5));
        }
    }
}

TEST_CASE("reconstruct: box filter with k x k regular samples is the pixel average", "[render]") {
  // Samples equal to their sample-grid x index: the box average of pixel x
  // with k = 4 is the mean of 4x..4x+3 = 4x + 1.5.
  const int w = 5, h = 3, k = 4;
  std::vector<float> s(static_cast<std::size_t>(w * k * h * k * 4));
  for (int sy = 0; sy < h * k; ++sy)
    for (int sx = 0; sx < w * k; ++sx)
      for (int c = 0; c < 4; ++c) s[static_cast<std::size_t>((sy * w * k + sx) * 4 + c)] = static_cast<float>(sx);
  const Image img = geom::reconstruct(s, w, h, {k, SampleLayout::Regular, 0}, FilterKind::Box, 3);
  for (int x = 0; x < w; ++x) CHECK(img.at(x, 1).r == Approx(4 * x + 1.5));
  CHECK_GEOM_ERROR((void)geom::reconstruct(std::vector<float>(10), w, h, {k}, FilterKind::Box),
                   InvalidArgument, "expected (width*k)*(height*k)*4 = 960 floats");
  CHECK_GEOM_ERROR((void)geom::reconstruct(s, w, h, {k}, FilterKind::Box, 2), InvalidArgument,
                   "channels must be 3 or 4 (got 2)");
  CHECK_GEOM_ERROR((void)geom::reconstruct(s, 0, h, {k}, FilterKind::Box), InvalidArgument,
                   "size must be at least 1x1");
}

TEST_CASE("antialiasing reduces the error against a 16x16-supersampled reference", "[render]") {
  const int w = 48, h = 32;
  auto scene = [&](const vec2& p) { return edge_scene(p, w, h); };
  const Image reference = geom::supersample(scene, w, h, {16, SampleLayout::Regular, 0}, FilterKind::Box);
  const Image aliased = geom::supersample(scene, w, h, {1, SampleLayout::Regular, 0}, FilterKind::Box);
  const double e1 = rms(aliased, reference);
  CHECK(e1 > 0.03);
  for (FilterKind f : kAll)
    for (auto layout : {SampleLayout::Regular, SampleLayout::Jittered}) {
      INFO(geom::to_string(f) << (layout == SampleLayout::Jittered ? " jittered" : " regular"));
      const Image aa = geom::supersample(scene, w, h, {4, layout, 3}, f);
      const double e = rms(aa, reference);
      // The wider filters blur more than the box reference does, but every
      // one of them removes most of the aliasing error.
      CHECK(e < 0.6 * e1);
      if (f == FilterKind::Box && layout == SampleLayout::Regular) CHECK(e < 0.3 * e1);
    }
}

TEST_CASE("resize: constants, exact box averages, and errors", "[render]") {
  Image img(8, 6, 3);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) img.set(x, y, vec4(x, y, 1.0, 1.0));
  // Halving with the box filter averages 2x2 blocks exactly.
  const Image half = geom::resize(img, 4, 3, FilterKind::Box);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) {
      CHECK(half.at(x, y).r == Approx(2 * x + 0.5));
      CHECK(half.at(x, y).g == Approx(2 * y + 0.5));
    }
  for (FilterKind f : kAll) {
    const Image up = geom::resize(img, 19, 13, f);
    CHECK(up.width() == 19);
    CHECK(up.height() == 13);
    for (int y = 0; y < 13; ++y)
      for (int x = 0; x < 19; ++x) CHECK(up.at(x, y).b == Approx(1.0).margin(1e-5));
    // A linear ramp is reproduced in the interior by the interpolating and
    // the symmetric filters (they have linear precision).
    const Image same = geom::resize(img, 8, 6, f);
    CHECK(same.at(4, 3).r == Approx(4.0).margin(1e-4));
  }
  CHECK_GEOM_ERROR((void)geom::resize(Image(), 3, 3), InvalidArgument, "resize: image must not be empty");
  CHECK_GEOM_ERROR((void)geom::resize(img, 0, 3), InvalidArgument, "resize: size must be at least 1x1");
}
