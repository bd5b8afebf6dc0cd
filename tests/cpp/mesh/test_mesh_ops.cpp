#include <geom/mesh/mesh_ops.hpp>

#include <numbers>

#include <glm/gtc/matrix_transform.hpp>

#include "mesh/mesh_fixtures.hpp"
#include "support/test_support.hpp"

using namespace geom;

TEST_CASE("mesh_ops: unit cube volume, area, bounds, inertia", "[mesh]") {
  const Mesh m = fixture::cube();
  CHECK(surface_area(m) == Approx(6.0).epsilon(1e-15));
  CHECK(signed_volume(m) == Approx(1.0).epsilon(1e-15));
  CHECK(bounds(m) == Box3(vec3(0.0), vec3(1.0)));
  const MassProperties mp = mass_properties(m);
  CHECK(mp.volume == Approx(1.0));
  test::require_near(mp.centroid, vec3(0.5), 1e-15);
  // Unit cube about its centre: I = diag(1/6) (m (a² + b²) / 12).
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) CHECK(mp.inertia[i][j] == Approx(i == j ? 1.0 / 6.0 : 0.0).margin(1e-15));
  // About the origin (corner): parallel axis, diag 1/6 + 1/2 = 2/3, off-diagonal -1/4.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      CHECK(mp.inertia_origin[i][j] == Approx(i == j ? 2.0 / 3.0 : -0.25).margin(1e-14));
  CHECK(genus(m) == 0);
  CHECK(euler_characteristic(m) == 2);
}

TEST_CASE("mesh_ops: tetrahedron mass properties match the closed form", "[mesh]") {
  const Mesh m = fixture::tetrahedron();
  const MassProperties mp = mass_properties(m);
  CHECK(mp.volume == Approx(1.0 / 6.0).epsilon(1e-14));
  test::require_near(mp.centroid, vec3(0.25), 1e-15);
  // Corner tetrahedron: ∫x² dV = 1/60, ∫xy dV = 1/120 about the origin.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      CHECK(mp.inertia_origin[i][j] == Approx(i == j ? 2.0 / 60.0 : -1.0 / 120.0).margin(1e-15));
  CHECK(surface_area(m) == Approx(1.5 + std::sqrt(3.0) / 2.0).epsilon(1e-14));
}

TEST_CASE("mesh_ops: fine sphere approaches the analytic volume, area and inertia", "[mesh]") {
  const double r = 2.0;
  const Mesh m = fixture::sphere(r, 200, 400);
  const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
  CHECK(signed_volume(m) == Approx(v).epsilon(2e-4));
  CHECK(surface_area(m) == Approx(4 * std::numbers::pi * r * r).epsilon(2e-4));
  const MassProperties mp = mass_properties(m);
  const double I = 0.4 * v * r * r;  // 2/5 m r²
  for (int i = 0; i < 3; ++i) CHECK(mp.inertia[i][i] == Approx(I).epsilon(5e-4));
  CHECK(std::fabs(mp.inertia[0][1]) < 1e-9 * I);
  test::require_near(mp.centroid, vec3(0.0), 1e-12);
  CHECK(genus(m) == 0);
}

TEST_CASE("mesh_ops: mass properties are translation invariant far from the origin", "[mesh]") {
  const Mesh m = fixture::cube(vec3(1e6), vec3(1e6 + 1));
  const MassProperties mp = mass_properties(m);
  CHECK(mp.volume == Approx(1.0).epsilon(1e-9));
  CHECK(mp.inertia[0][0] == Approx(1.0 / 6.0).epsilon(1e-9));
}

TEST_CASE("mesh_ops: components and genus of tori and cubes", "[mesh]") {
  const Mesh t = fixture::torus(2.0, 0.5, 24, 12);
  CHECK(genus(t) == 1);
  CHECK(euler_characteristic(t) == 0);
  Mesh two = concatenate({t, transformed(t, glm::translate(mat4(1.0), vec3(10, 0, 0))), fixture::cube()});
  const Components c = connected_components(two);
  CHECK(c.count == 3);
  CHECK(c.triangle_component.front() == 0);
  CHECK(c.triangle_component.back() == 2);
  CHECK(genus(two) == 2);
  const auto info = component_info(two);
  REQUIRE(info.size() == 3);
  CHECK(info[0].genus == 1);
  CHECK(info[2].genus == 0);
  CHECK(info[2].triangles == 12);
  CHECK(info[2].closed);
  // Cube with one face removed: a disk (χ = 1, one boundary loop, genus 0).
  Mesh open = fixture::cube();
  open.triangles.resize(10);
  const auto oi = component_info(open);
  CHECK(oi[0].boundary_edges == 4);
  CHECK(oi[0].boundary_loops == 1);
  CHECK(oi[0].euler_characteristic == 1);
  CHECK(oi[0].genus == 0);
  CHECK_FALSE(oi[0].closed);
}

TEST_CASE("mesh_ops: weld merges equal and nearby vertices", "[mesh]") {
  const Mesh c = fixture::cube();
  Mesh soup;
  for (const auto& t : c.triangles) {
    const auto b = static_cast<index_t>(soup.positions.size());
    for (int k = 0; k < 3; ++k) soup.positions.push_back(c.positions[t[static_cast<std::size_t>(k)]]);
    soup.triangles.push_back({b, b + 1, b + 2});
  }
  const Mesh w = weld_vertices(soup);
  CHECK(w.num_vertices() == 8);
  CHECK(w.num_triangles() == 12);
  CHECK(genus(w) == 0);
  CHECK(signed_volume(w) == Approx(1.0));
  // Perturbed copies weld with a tolerance, not without.
  Mesh noisy = soup;
  for (std::size_t i = 0; i < noisy.positions.size(); ++i) noisy.positions[i] += vec3(1e-9 * static_cast<double>(i % 5));
  CHECK(weld_vertices(noisy).num_vertices() > 8);
  CHECK(weld_vertices(noisy, 1e-7).num_vertices() == 8);
  // -0 and +0 are the same position.
  Mesh z;
  z.positions = {vec3(0.0), vec3(-0.0, 0, 0), vec3(1, 0, 0), vec3(0, 1, 0)};
  z.triangles = {{0, 2, 3}, {1, 2, 3}};
  CHECK(weld_vertices(z).num_vertices() == 3);
  // Triangles that collapse are dropped.
  Mesh tiny;
  tiny.positions = {vec3(0), vec3(1e-12, 0, 0), vec3(0, 1, 0)};
  tiny.triangles = {{0, 1, 2}};
  CHECK(weld_vertices(tiny, 1e-9).num_triangles() == 0);
  CHECK_GEOM_ERROR(weld_vertices(soup, -1.0), InvalidArgument, "weld_vertices: tolerance must be finite and >= 0 (tolerance=-1)");
  // (A tiny value shows as itself, not as -0.000000.)
  CHECK_GEOM_ERROR(weld_vertices(soup, -1e-9), InvalidArgument, "(tolerance=-1e-09)");
}

TEST_CASE("mesh_ops: angle-weighted normals of a cube corner and flip", "[mesh]") {
  const Mesh c = fixture::cube();
  const auto n = vertex_normals(c);
  REQUIRE(n.size() == 8);
  // Each corner has three right-angle fans of total angle pi/2 per face
  // direction, so the normal is the diagonal regardless of the split.
  test::require_near(n[0], glm::normalize(vec3(-1, -1, -1)), 1e-12);
  test::require_near(n[7], glm::normalize(vec3(1, 1, 1)), 1e-12);
  const Mesh f = flipped(with_normals(c));
  CHECK(signed_volume(f) == Approx(-1.0));
  test::require_near(f.normals[7], -n[7], 1e-15);
  Mesh bad = c;
  bad.triangles[0][0] = 99;
  CHECK_GEOM_ERROR(vertex_normals(bad), InvalidArgument, "triangles[0][0]=99 >= 8 vertices");
  CHECK_GEOM_ERROR(connected_components(bad), InvalidArgument, "connected_components: triangle index out of range");
}

TEST_CASE("mesh_ops: transform with a mirror keeps the mesh outward", "[mesh]") {
  const Mesh c = with_normals(fixture::cube());
  const Mesh m = transformed(c, glm::scale(mat4(1.0), vec3(-2, 1, 1)));
  CHECK(signed_volume(m) == Approx(2.0));
  test::require_near(m.normals[1], glm::normalize(vec3(-0.5, -1, -1)), 1e-12);
  Mesh extra = c;
  extra.positions.push_back(vec3(5));
  extra.normals.push_back(vec3(1, 0, 0));
  CHECK(remove_unreferenced_vertices(extra).num_vertices() == 8);
}
