// The C++ sample program, compiled and checked here so that it keeps working.
#define LIBGEOM_SAMPLE_NO_MAIN
#include "../../../samples/implicit/part_volume.cpp"

#include <cmath>
#include <numbers>

#include "implicit_helpers.hpp"

TEST_CASE("sample part_volume.cpp: volume, bounds, ray hit, lattice count", "[implicit]") {
  const sample::PartReport r = sample::part_report(50);
  // Box minus sphere (box ∩ sphere by 2-D quadrature below) plus the pin.
  double inter = 0.0;
  const int n = 2000;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = -1 + 2 * (i + 0.5) / n, y = -1 + 2 * (j + 0.5) / n;
      inter += 2 * std::min(1.0, std::sqrt(std::max(0.0, 1.69 - x * x - y * y))) * (4.0 / n / n);
    }
  const double expected = 8 - inter + std::numbers::pi * 0.16 * 3;
  CHECK(r.volume == Approx(expected).epsilon(1e-3));
  test::require_near(r.centroid, geom::vec3(0.0), 1e-3);
  CHECK(r.bounds.contains(geom::Box3(geom::vec3(-1, -1, -1.5), geom::vec3(1, 1, 1.5))));
  CHECK(r.ray_t == Approx(3.5).margin(1e-9));
  CHECK(r.lattice == 50 * 50 * 50);
  // The lattice count equals a direct count with the part's formula.
  std::size_t inside = 0;
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j)
      for (int k = 0; k < 50; ++k) {
        const geom::vec3 p = geom::vec3(-1.6) + 3.2 * (geom::vec3(i, j, k) + 0.5) / 50.0;
        const bool in_box = std::fabs(p.x) < 1 && std::fabs(p.y) < 1 && std::fabs(p.z) < 1;
        const bool in_pin = std::hypot(p.x, p.y) < 0.4 && std::fabs(p.z) < 1.5;
        inside += ((in_box && glm::length(p) > 1.3) || in_pin) ? 1 : 0;
      }
  CHECK(r.inside == inside);
}
