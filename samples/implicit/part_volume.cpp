// Sample: build the benchmark part with the C++ API, evaluate it in parallel
// at many points, and print its volume, centroid, bounds and a ray hit.
//
// Build against an installed libgeom:
//   c++ -std=c++20 samples/implicit/part_volume.cpp $(pkg-config ...) -lgeom
// or with CMake: find_package(libgeom) + target_link_libraries(... libgeom::geom).
// The test suite compiles this file too (tests/cpp/implicit/test_samples.cpp),
// so it cannot rot.
#include <cstdio>
#include <vector>

#include <geom/implicit/implicit.hpp>

namespace sample {

struct PartReport {
  double volume = 0.0;
  geom::vec3 centroid{0.0};
  geom::Box3 bounds;
  double ray_t = 0.0;                // first hit of the ray from (0, 0, 5) down the z axis
  std::size_t inside = 0;            // lattice points inside, of `lattice`
  std::size_t lattice = 0;
};

inline PartReport part_report(int lattice_n = 50) {
  using namespace geom;
  // box [-1,1]^3 minus a sphere of radius 1.3, union a pin r = 0.4, |z| <= 1.5
  const Solid part = (box(vec3(2.0)) - sphere(1.3)) | cylinder(0.4, 3.0);
  const Tape tape = compile(part.field());

  // Batch evaluation of a lattice, in parallel, one evaluator per thread.
  std::vector<vec3> points;
  for (int i = 0; i < lattice_n; ++i)
    for (int j = 0; j < lattice_n; ++j)
      for (int k = 0; k < lattice_n; ++k)
        points.push_back(vec3(-1.6) + 3.2 * (vec3(i, j, k) + 0.5) / double(lattice_n));
  std::vector<double> values(points.size());
  evaluate_parallel(tape, points, values);

  PartReport r;
  r.lattice = points.size();
  for (double v : values) r.inside += v < 0.0 ? 1 : 0;
  MassSettings ms;
  ms.tolerance = 1e-3;
  const SolidMassProperties mp = mass_properties(part, ms);
  r.volume = mp.volume;
  r.centroid = mp.centroid;
  r.bounds = solid_bounds(part).box;
  RayCaster caster(tape, r.bounds);
  r.ray_t = caster.cast(vec3(0, 0, 5), vec3(0, 0, -1)).t;
  return r;
}

}  // namespace sample

#ifndef LIBGEOM_SAMPLE_NO_MAIN
int main() {
  const sample::PartReport r = sample::part_report();
  std::printf("volume %.6f (closed form 2.34093), centroid (%.2g, %.2g, %.2g)\n", r.volume,
              r.centroid.x, r.centroid.y, r.centroid.z);
  std::printf("bounds [%g, %g, %g] .. [%g, %g, %g]\n", r.bounds.min.x, r.bounds.min.y,
              r.bounds.min.z, r.bounds.max.x, r.bounds.max.y, r.bounds.max.z);
  std::printf("ray from (0, 0, 5) down: hit at t = %.9f\n", r.ray_t);
  std::printf("%zu of %zu lattice points inside\n", r.inside, r.lattice);
  return 0;
}
#endif
