#include <geom/mesh/openmesh.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/decimate.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include <OpenMesh/Core/System/omstream.hh>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "mesh/mesh_fixtures.hpp"
#include "support/test_support.hpp"

using namespace geom;

TEST_CASE("openmesh: round trip keeps positions, triangles, normals and uvs", "[mesh]") {
  Mesh m = with_normals(fixture::torus(2, 0.5, 20, 10));
  for (std::size_t i = 0; i < m.positions.size(); ++i) m.uvs.emplace_back(0.5 * static_cast<double>(i), 0.25);
  const TriMesh om = to_openmesh(m);
  CHECK(om.n_vertices() == m.num_vertices());
  CHECK(om.n_faces() == m.num_triangles());
  CHECK(om.n_edges() == 3 * m.num_triangles() / 2);
  const auto p = om.point(OpenMesh::VertexHandle(7));
  CHECK(vec3(p[0], p[1], p[2]) == m.positions[7]);
  const Mesh back = from_openmesh(om);
  CHECK(back.positions == m.positions);
  CHECK(back.triangles == m.triangles);
  CHECK(back.normals == m.normals);
  CHECK(back.uvs == m.uvs);
  // Normals are computed by OpenMesh when the input has none.
  const TriMesh om2 = to_openmesh(fixture::cube());
  const auto n = om2.normal(OpenMesh::VertexHandle(7));
  CHECK(n[0] > 0.5);
  const auto fnorm = om2.normal(OpenMesh::FaceHandle(0));
  CHECK(fnorm[2] == Approx(-1.0));
}

TEST_CASE("openmesh: non-manifold input is rejected without printing", "[mesh]") {
  Mesh m = weld_vertices(concatenate({fixture::cube(), fixture::cube(vec3(1, 1, 0), vec3(2, 2, 1))}));
  std::ostringstream captured;
  auto* old = std::cerr.rdbuf(captured.rdbuf());
  CHECK_GEOM_ERROR((void)to_openmesh(m), InvalidTopology, "to_openmesh: OpenMesh rejects triangle");
  std::cerr.rdbuf(old);
  CHECK(captured.str().empty());
  Mesh bad = fixture::cube();
  bad.triangles[0][0] = 100;
  CHECK_GEOM_ERROR((void)to_openmesh(bad), InvalidArgument, "triangles[0][0]=100");
}

TEST_CASE("openmesh: threads convert meshes at once, rejected ones too, without printing", "[mesh]") {
  // OpenMesh's error stream is global: the coarsening converts its slabs in
  // parallel, and a race on the stream crashed the CLI now and then. Four
  // threads, each converting good and non-manifold meshes in turn; every
  // result as on one thread, nothing printed, and the stream on afterwards.
  const Mesh good = fixture::torus(2, 0.5, 20, 10);
  const Mesh bad = weld_vertices(concatenate({fixture::cube(), fixture::cube(vec3(1, 1, 0), vec3(2, 2, 1))}));
  std::ostringstream captured;
  auto* old = std::cerr.rdbuf(captured.rdbuf());
  std::atomic<int> converted{0}, rejected{0};
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&] {
      for (int i = 0; i < 50; ++i) {
        if (to_openmesh(good).n_faces() == good.num_triangles()) ++converted;
        try {
          (void)to_openmesh(bad);
        } catch (const Error&) {
          ++rejected;
        }
      }
    });
  for (auto& t : threads) t.join();
  std::cerr.rdbuf(old);
  CHECK(converted == 200);
  CHECK(rejected == 200);
  CHECK(captured.str().empty());
  CHECK(::omerr().is_enabled());
}

// Conversion speed is measured in bench/mesh (no timed tests).
TEST_CASE("openmesh: a large mesh converts both ways unchanged", "[mesh]") {
  const Mesh m = fixture::sphere(1.0, 100, 200);
  const TriMesh om = to_openmesh(m);
  const Mesh back = from_openmesh(om);
  CHECK(back.triangles == m.triangles);
  CHECK(back.positions == m.positions);
}

TEST_CASE("decimate: a fine sphere keeps its shape and stays a closed manifold", "[mesh]") {
  const Mesh m = fixture::sphere(1.0, 60, 120);
  DecimateOptions o;
  o.max_error = 1e-3;
  const Mesh d = decimate(m, o);
  CHECK(d.num_triangles() < m.num_triangles() / 4);
  const MeshReport r = check_mesh(d);
  CHECK(r.is_valid_solid());
  CHECK(r.genus == 0);
  CHECK(signed_volume(d) == Approx(signed_volume(m)).epsilon(0.01));
  for (const auto& p : d.positions) CHECK(glm::length(p) == Approx(1.0).margin(5e-3));
}

TEST_CASE("decimate: thin features and a torus stay closed with their genus", "[mesh]") {
  // A thin slab (1 × 1 × 0.01), finely tessellated on its big faces, and a
  // thin torus: collapses must not punch through or fold the thin parts.
  Mesh slab = fixture::sphere(1.0, 40, 80);
  for (auto& p : slab.positions) p = vec3(p.x, p.y, 0.01 * p.z);
  const Mesh torus = fixture::torus(1.0, 0.02, 120, 12);
  for (const Mesh& m : {slab, torus}) {
    const int g = genus(m);
    for (const std::size_t target : {std::size_t{200}, std::size_t{50}}) {
      DecimateOptions o;
      o.max_error = std::numeric_limits<double>::infinity();
      o.target_triangles = target;
      const Mesh d = decimate(m, o);
      INFO("target " << target << " got " << d.num_triangles());
      const MeshReport r = check_mesh(d, CheckOptions{false, 0.0, 10});
      CHECK(r.closed);
      CHECK(r.edge_manifold);
      CHECK(r.vertex_manifold);
      CHECK(r.oriented);
      CHECK(r.genus == g);
      CHECK(d.num_triangles() <= std::max<std::size_t>(target + 2, m.num_triangles() / 2));
    }
  }
}

TEST_CASE("decimate: open meshes keep their boundary; options are checked", "[mesh]") {
  Mesh half = fixture::sphere(1.0, 30, 60);
  half.triangles.resize(half.triangles.size() / 2);
  half = remove_unreferenced_vertices(half);
  const MeshReport before = check_mesh(half, CheckOptions{false, 0.0, 1000});
  DecimateOptions o;
  o.max_error = 1e-2;
  const Mesh d = decimate(half, o);
  const MeshReport after = check_mesh(d, CheckOptions{false, 0.0, 1000});
  CHECK(after.num_boundary_edges == before.num_boundary_edges);
  CHECK(d.num_triangles() < half.num_triangles());
  o.max_error = -1;
  CHECK_GEOM_ERROR((void)decimate(half, o), InvalidArgument, "decimate: max_error must be >= 0 (max_error=-1");
  DecimateOptions c;
  c.cancel.cancel();
  CHECK_GEOM_ERROR((void)decimate(fixture::sphere(1.0, 60, 120), c), Cancelled, "cancel");
}

TEST_CASE("smooth: Taubin keeps the volume, Laplacian shrinks, topology unchanged", "[mesh]") {
  Mesh m = fixture::sphere(1.0, 30, 60);
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    m.positions[i] *= 1.0 + 0.02 * ((i * 7919) % 13 == 0 ? 1.0 : -0.3);
  const double v0 = signed_volume(m);
  SmoothOptions t;
  t.iterations = 20;
  const Mesh ts = smooth(m, t);
  SmoothOptions l = t;
  l.method = SmoothMethod::Laplacian;
  const Mesh ls = smooth(m, l);
  CHECK(ts.triangles == m.triangles);
  CHECK(std::fabs(signed_volume(ts) - v0) < 0.03 * v0);
  CHECK(signed_volume(ls) < 0.9 * v0);
  // Smoother: the radius varies less after Taubin smoothing.
  const auto spread = [](const Mesh& x) {
    double lo = 1e9, hi = 0;
    for (const auto& p : x.positions) {
      lo = std::min(lo, glm::length(p));
      hi = std::max(hi, glm::length(p));
    }
    return hi - lo;
  };
  CHECK(spread(ts) < 0.5 * spread(m));
  CHECK(check_mesh(ts).is_valid_solid());
  SmoothOptions bad;
  bad.mu = -0.1;
  CHECK_GEOM_ERROR((void)smooth(m, bad), InvalidArgument, "smooth: Taubin needs mu < -lambda (mu=-0.1");
  bad = {};
  bad.iterations = -2;
  CHECK_GEOM_ERROR((void)smooth(m, bad), InvalidArgument, "iterations must be >= 0 (iterations=-2)");
  bad = {};
  bad.lambda = 2;
  CHECK_GEOM_ERROR((void)smooth(m, bad), InvalidArgument, "lambda must be in (0, 1] (lambda=2");
}
