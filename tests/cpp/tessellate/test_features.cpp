#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>

#include <geom/implicit/implicit.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/mesh_ops.hpp>
#include <geom/scene/scene.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "support/tessellate_settings.hpp"
#include "support/test_support.hpp"

using namespace geom;

namespace {

// Exact distance from p to triangle abc (closest-point regions, Ericson).
double point_triangle_distance(const vec3& p, const vec3& a, const vec3& b, const vec3& c) {
  const vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return glm::length(ap);
  const vec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return glm::length(bp);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return glm::length(p - (a + d1 / (d1 - d3) * ab));
  const vec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return glm::length(cp);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return glm::length(p - (a + d2 / (d2 - d6) * ac));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return glm::length(p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b)));
  const double den = 1.0 / (va + vb + vc);
  return glm::length(p - (a + ab * (vb * den) + ac * (vc * den)));
}


double nearest_vertex(const Mesh& m, const vec3& p) {
  double best = 1e300;
  for (const vec3& v : m.positions) best = std::min(best, glm::length(v - p));
  return best;
}

// Distance from p to the nearest mesh edge (segment).
double nearest_edge(const Mesh& m, const vec3& p) {
  double best = 1e300;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const vec3 a = m.positions[t[k]], b = m.positions[t[(k + 1) % 3]];
      const vec3 d = b - a;
      const double s = std::clamp(glm::dot(p - a, d) / glm::dot(d, d), 0.0, 1.0);
      best = std::min(best, glm::length(a + s * d - p));
    }
  return best;
}

void require_valid(const Mesh& m) {
  const MeshReport r = check_mesh(m);
  INFO(r.summary());
  REQUIRE(r.closed);
  REQUIRE(r.edge_manifold);
  REQUIRE(r.vertex_manifold);
  REQUIRE(r.oriented);
  REQUIRE_FALSE(r.has_degenerate);
  REQUIRE_FALSE(r.self_intersecting);
}

Solid random_primitive(std::mt19937_64& g) {
  std::uniform_real_distribution<double> c(-0.6, 0.6), s(0.3, 0.9);
  switch (g() % 3) {
    case 0: return box(vec3(s(g), s(g), s(g)) * 1.5, vec3(c(g), c(g), c(g)));
    case 1: return sphere(s(g) * 0.8, vec3(c(g), c(g), c(g)));
    default: return cylinder(s(g) * 0.5, s(g) * 2).rotate(vec3(c(g), c(g), 1.0), c(g)).translate(vec3(c(g), c(g), c(g)));
  }
}

Solid random_tree(std::mt19937_64& g, int depth) {
  if (depth == 0) return random_primitive(g);
  const Solid a = random_tree(g, depth - 1), b = random_tree(g, depth - 1);
  switch (g() % 3) {
    case 0: return a | b;
    case 1: return a - b;
    default: return (a | b) & box(vec3(2.0));
  }
}

}  // namespace

TEST_CASE("features: box corners and edges are exact at any cell size", "[tessellate]") {
  const int res = GENERATE(7, 10, 17, 32);
  TessellateSettings s;
  s.resolution = res;
  s.features = true;
  TessellateStats st;
  const Mesh m = tessellate(box(vec3(2.0)), s, &st);
  INFO(st.summary());
  require_valid(m);
  CHECK(signed_volume(m) == Approx(8.0).epsilon(1e-12));
  CHECK(st.feature_vertices > 0);
  for (int c = 0; c < 8; ++c) {
    const vec3 corner((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
    CHECK(nearest_vertex(m, corner) < 1e-9);
  }
  // Points along the 12 edges lie on mesh edges.
  for (int axis = 0; axis < 3; ++axis)
    for (int q = 0; q < 4; ++q)
      for (double t : {-0.77, -0.31, 0.05, 0.52, 0.93}) {
        vec3 p;
        p[axis] = t;
        p[(axis + 1) % 3] = (q & 1) ? 1 : -1;
        p[(axis + 2) % 3] = (q & 2) ? 1 : -1;
        CHECK(nearest_edge(m, p) < 1e-9);
      }
  // Plain marching cubes bevels the same corners by a fraction of a cell.
  s.features = false;
  const Mesh plain = tessellate(box(vec3(2.0)), s);
  CHECK(nearest_vertex(plain, vec3(1.0)) > 0.1 * st.cell);
}

TEST_CASE("features: rotated box corners are exact, the mesh stays valid", "[tessellate]") {
  TessellateSettings s;
  s.resolution = 40;
  s.features = true;
  const double angle = 0.7;
  const vec3 axis = glm::normalize(vec3(1, 2, 3));
  const Solid b = box(vec3(2.0)).rotate(axis, angle);
  const Mesh m = tessellate(b, s);
  require_valid(m);
  const mat4 R = glm::rotate(mat4(1.0), angle, axis);
  for (int c = 0; c < 8; ++c) {
    const vec3 corner((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
    CHECK(nearest_vertex(m, vec3(R * vec4(corner, 1.0))) < 1e-9);
  }
  CHECK(signed_volume(m) == Approx(8.0).epsilon(0.002));
}

TEST_CASE("features: box minus sphere keeps the box corners and stays valid", "[tessellate]") {
  TessellateSettings s;
  s.cell = 2.0 / 32;
  s.features = true;
  const Mesh m = tessellate(box(vec3(2.0)) - sphere(1.3), s);
  require_valid(m);
  for (int c = 0; c < 8; ++c) {
    const vec3 corner((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
    CHECK(nearest_vertex(m, corner) < 1e-9);
  }
}

TEST_CASE("features: random CSG trees give valid meshes in both modes", "[tessellate]") {
  std::mt19937_64 g(20261213);
  for (int trial = 0; trial < 24; ++trial) {
    const Solid s = random_tree(g, 2);
    for (bool features : {false, true}) {
      TessellateSettings set;
      set.bounds = Box3(vec3(-1.6), vec3(1.6));
      set.resolution = 24;
      set.features = features;
      INFO("trial " << trial << " features " << features);
      require_valid(tessellate(s, set));
    }
  }
}

TEST_CASE("features: smooth solids are unchanged", "[tessellate]") {
  TessellateSettings s;
  s.resolution = 32;
  const Mesh a = tessellate(sphere(1.0), s);
  s.features = true;
  TessellateStats st;
  const Mesh b = tessellate(sphere(1.0), s, &st);
  CHECK(st.feature_vertices == 0);
  CHECK(a.triangles == b.triangles);
  // Without normals the feature mode (which needs them) hands back none and
  // holds no memory for them.
  s.normals = false;
  const Mesh c = tessellate(sphere(1.0), s);
  CHECK(c.triangles == a.triangles);
  CHECK(c.normals.empty());
  CHECK(c.normals.capacity() == 0);
  s.normals = true;
  s.feature_angle = 0.0;
  CHECK_GEOM_ERROR(tessellate(sphere(1.0), s), InvalidArgument, "feature_angle");
}

TEST_CASE("features: points on a curved concave edge are re-linearized onto it", "[tessellate]") {
  // Box minus a sphere centred at a corner: three concave circles of radius
  // 1.2 in the faces x, y, z = 1. The feature vertices on them used to sit
  // about kappa h^2 / 8 off (the loop's tangent planes are up to a cell away).
  const Solid part = difference(box(vec3(2.0)), sphere(1.2, vec3(1.0)));
  for (int cells : {32, 64}) {
    INFO(cells << " cells");
    TessellateSettings s;
    const double h = 2.0 / cells;
    s.cell = h;
    s.bounds = Box3(vec3(-1.05), vec3(1.05));
    s.features = true;
    const Mesh m = tessellate(part, s);
    require_valid(m);
    std::vector<double> near;
    for (const vec3& p : m.positions) {
      const vec3 w = p - vec3(1.0);
      double d = 1e300;
      for (int a = 0; a < 3; ++a) {
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        d = std::min(d, std::hypot(w[a], std::hypot(w[b], w[c]) - 1.2));
      }
      if (d < 0.1 * h) near.push_back(d);
    }
    REQUIRE(near.size() >= static_cast<std::size_t>(cells * 3 / 2));
    std::sort(near.begin(), near.end());
    CHECK(near[near.size() / 2] < 1e-4 * (32.0 / cells));  // median: on the circle to 1e-4 at 1/32
    {
      // The target: every point of the three circles within 1e-4 of the mesh
      // at a cell of 1/32 of the part (exact distance to the triangles), and
      // at finer cells too (the chain of feature vertices has no gaps).
      double worst = 0.0;
      for (int a = 0; a < 3; ++a)
        for (int i = 1; i < 200; ++i) {
          const double t = M_PI + 0.5 * M_PI * i / 200.0;
          vec3 q(1.0);
          q[(a + 1) % 3] = 1.0 + 1.2 * std::cos(t);
          q[(a + 2) % 3] = 1.0 + 1.2 * std::sin(t);
          double best = 1e300;
          for (const auto& tri : m.triangles)
            if (glm::length(m.positions[tri[0]] - q) < 2.0 * h)
              best = std::min(best, point_triangle_distance(q, m.positions[tri[0]], m.positions[tri[1]], m.positions[tri[2]]));
          worst = std::max(worst, best);
        }
      CHECK(worst < 1e-4);
    }
  }
}

namespace {

TessellateSettings feature_settings(double cell, const Box3& bounds) {
  return test::tessellate_settings(cell, bounds, true);
}

}  // namespace

TEST_CASE("features: vertices on curved convex edges off the grid lie on the surface", "[tessellate]") {
  // Where a curved sharp edge runs past a cell's face or corner, its point
  // cannot be found inside the cell; the planes' point there used to sit up
  // to 0.018 h off the surface (a sphere cut by a tilted plane: 5.6e-4 at
  // 1/32; a rotated cylinder: 17 of 352 feature vertices more than 2e-4 h
  // off). Such points are projected onto the surface within the cell now.
  const Solid cut = sphere(1.0) & half_space(vec3(0.3, 0.2, 1.0), -0.3);
  const Solid can = cylinder(0.6, 1.0).rotate(vec3(1.0, 1.0, 0.0), 0.37);
  const Solid part = (difference(box(vec3(2.0)), sphere(1.2, vec3(1.0))) - cylinder(0.4)).rotate(vec3(0.2, 1.0, 0.4), 0.6);
  for (const auto& [name, solid, half] : {std::tuple{"cut sphere", cut, 1.1}, std::tuple{"rotated cylinder", can, 1.1},
                                          std::tuple{"rotated part", part, 1.9}}) {
    const Tape t = compile(solid.field());
    PointEvaluator pe(t);
    GradientEvaluator ge(t);
    for (const double h : {1.0 / 32, 1.0 / 64}) {
      INFO(name << " at h = " << h);
      TessellateSettings s = feature_settings(h, Box3(vec3(-half), vec3(half)));
      TessellateStats st;
      const Mesh m = tessellate(solid, s, &st);
      require_valid(m);
      REQUIRE(st.feature_vertices >= 200);
      std::vector<double> v(m.positions.size());
      std::vector<vec3> g(m.positions.size());
      pe.eval(m.positions, v);
      ge.eval(m.positions, {}, g);
      // (A rare point whose fan would fold anywhere on the surface in its
      // cell keeps the planes' point: up to 0.01 h off.)
      double worst = 0.0;
      std::size_t off = 0;
      for (std::size_t i = 0; i < v.size(); ++i) {
        const double e = std::fabs(v[i]) / glm::length(g[i]);
        worst = std::max(worst, e);
        off += e > 2e-4 * h ? 1 : 0;
      }
      CHECK(off * 100 <= st.feature_vertices);
      CHECK(worst < 0.01 * h);
    }
  }
}

TEST_CASE("features: a cube with a cylinder hole keeps its corners and the hole's rims", "[tessellate]") {
  const Solid part = box(vec3(2.0)) - cylinder(0.5, 4.0);
  for (int cells : {16, 32}) {
    INFO(cells << " cells");
    const double h = 2.0 / cells;
    const Mesh m = tessellate(part, feature_settings(h, Box3(vec3(-1.3), vec3(1.3))));
    require_valid(m);
    const MeshReport r = check_mesh(m);
    CHECK(r.components == 1);
    CHECK(r.genus == 1);
    for (double x : {-1.0, 1.0})
      for (double y : {-1.0, 1.0})
        for (double z : {-1.0, 1.0}) CHECK(nearest_vertex(m, vec3(x, y, z)) < 1e-9);
    const double exact = 8.0 - M_PI * 0.25 * 2.0;
    CHECK(std::fabs(r.volume - exact) < (cells == 16 ? 5e-3 : 1e-3) * exact);
    // The two circular rims lie on the mesh: feature vertices on the rim,
    // and where a rim clips the corner of a cell (no usable feature point
    // there) its crossings of the cell's faces.
    std::vector<double> d;
    for (double z : {-1.0, 1.0})
      for (int i = 0; i < 200; ++i) {
        const double t = 2.0 * M_PI * i / 200.0;
        const vec3 q(0.5 * std::cos(t), 0.5 * std::sin(t), z);
        double best = 1e300;
        for (const auto& tri : m.triangles)
          if (glm::length(m.positions[tri[0]] - q) < 2.0 * h)
            best = std::min(best, point_triangle_distance(q, m.positions[tri[0]], m.positions[tri[1]], m.positions[tri[2]]));
        d.push_back(best);
      }
    std::sort(d.begin(), d.end());
    CHECK(d[d.size() / 2] < 1e-9);
    CHECK(d.back() < 1e-4);
  }
}

TEST_CASE("features: two boxes sharing a face mesh as one solid, a step keeps its edges", "[tessellate]") {
  const Box3 region(vec3(-1.3), vec3(1.3));
  for (int cells : {16, 32}) {
    INFO(cells << " cells");
    const double h = 2.0 / cells;
    // Side by side: one box, no inner wall.
    const Solid two = box(vec3(1.0, 2.0, 2.0), vec3(-0.5, 0.0, 0.0)) | box(vec3(1.0, 2.0, 2.0), vec3(0.5, 0.0, 0.0));
    const Mesh m = tessellate(two, feature_settings(h, region));
    require_valid(m);
    const MeshReport r = check_mesh(m);
    CHECK(r.components == 1);
    CHECK(r.volume == Approx(8.0).epsilon(1e-12));
    for (double x : {-1.0, 1.0})
      for (double y : {-1.0, 1.0})
        for (double z : {-1.0, 1.0}) CHECK(nearest_vertex(m, vec3(x, y, z)) < 1e-9);
    // Every vertex on the outer box (an inner wall at x = 0 would not be).
    double off = 0.0;
    for (const vec3& p : m.positions)
      off = std::max(off, std::min({std::fabs(std::fabs(p.x) - 1.0), std::fabs(std::fabs(p.y) - 1.0),
                                    std::fabs(std::fabs(p.z) - 1.0)}));
    CHECK(off < 1e-9);
    // A smaller box on the shared face: a step with concave edges.
    const Solid step = box(vec3(1.0, 2.0, 2.0), vec3(-0.5, 0.0, 0.0)) | box(vec3(1.0), vec3(0.5, 0.0, 0.0));
    const Mesh s = tessellate(step, feature_settings(h, region));
    require_valid(s);
    CHECK(check_mesh(s).volume == Approx(5.0).epsilon(1e-12));
    for (double y : {-0.5, 0.5})
      for (double z : {-0.5, 0.5}) {
        CHECK(nearest_vertex(s, vec3(0.0, y, z)) < 1e-9);  // concave corners of the step
        CHECK(nearest_vertex(s, vec3(1.0, y, z)) < 1e-9);
      }
  }
}

TEST_CASE("features: a plate one cell thick and a cone apex", "[tessellate]") {
  for (int cells : {16, 32}) {
    INFO(cells << " cells");
    const double h = 2.0 / cells;
    // Both faces of the plate fall in one layer of cells.
    const Mesh p = tessellate(box(vec3(2.0, 2.0, h)), feature_settings(h, Box3(vec3(-1.3), vec3(1.3))));
    require_valid(p);
    CHECK(check_mesh(p).volume == Approx(4.0 * h).epsilon(1e-9));
    for (double x : {-1.0, 1.0})
      for (double y : {-1.0, 1.0})
        for (double z : {-0.5 * h, 0.5 * h}) CHECK(nearest_vertex(p, vec3(x, y, z)) < 1e-9);
    // A capped cone: the apex is a corner of rank 3.
    const Mesh c = tessellate(cone(1.0, 1.5), feature_settings(h, Box3(vec3(-1.2, -1.2, -0.2), vec3(1.2, 1.2, 1.7))));
    require_valid(c);
    CHECK(nearest_vertex(c, vec3(0.0, 0.0, 1.5)) < 1e-9);
    CHECK(check_mesh(c).volume == Approx(M_PI / 3.0 * 1.5).epsilon(cells == 16 ? 0.03 : 0.005));
  }
}

namespace {

SceneObject sample_object(const std::string& file, const std::string& object) {
  const Scene s = Scene::load(LIBGEOM_SOURCE_DIR "/samples/scenes/" + file);
  for (const SceneObject& o : s.objects())
    if (o.name == object) return o;
  FAIL("no object " << object << " in " << file);
  return {};
}

// Distance from q to the mesh (its triangles within `reach` of q).
double distance_to_mesh(const Mesh& m, const vec3& q, double reach) {
  double best = 1e300;
  for (const auto& tri : m.triangles)
    if (glm::length(m.positions[tri[0]] - q) < reach)
      best = std::min(best, point_triangle_distance(q, m.positions[tri[0]], m.positions[tri[1]], m.positions[tri[2]]));
  return best;
}

}  // namespace

TEST_CASE("features: the machined sample keeps its box corners, edges and dimple rim", "[tessellate]") {
  // samples/scenes/machined.json: a 40 x 30 x 15 box, a spherical dimple
  // (r = 10, centre (-8, -1.5, 12.5): a concave sphere face meeting the top
  // in a circle of radius sqrt(75)), a boss blended into the top, a torus
  // handle. Cells from 1/32 of the part's length down.
  const Solid part = *sample_object("machined.json", "machined").solid;
  const double R = std::sqrt(75.0);
  for (double h : {1.25, 0.8, 0.55}) {
    INFO("cell " << h);
    TessellateSettings s;
    s.cell = h;
    s.features = true;
    TessellateStats st;
    const Mesh m = tessellate(part, s, &st);
    require_valid(m);
    const MeshReport r = check_mesh(m);
    CHECK(r.components == 1);
    CHECK(r.genus == 1);  // the handle
    for (int c = 0; c < 8; ++c)
      CHECK(nearest_vertex(m, vec3((c & 1) ? 20 : -20, (c & 2) ? 15 : -15, (c & 4) ? 7.5 : -7.5)) < 1e-9);
    const vec3 half(20.0, 15.0, 7.5);
    for (int axis = 0; axis < 3; ++axis)
      for (int q = 0; q < 4; ++q)
        for (double t : {-0.83, -0.4, 0.11, 0.62, 0.95}) {
          vec3 p;
          p[axis] = t * half[axis];
          p[(axis + 1) % 3] = ((q & 1) ? 1 : -1) * half[(axis + 1) % 3];
          p[(axis + 2) % 3] = ((q & 2) ? 1 : -1) * half[(axis + 2) % 3];
          CHECK(nearest_edge(m, p) < 1e-9);
        }
    // The dimple's rim: between the feature vertices (on the circle) the
    // mesh may follow its chords, so the bound is the sagitta of a one-cell
    // chord, h^2 / (8 R); in fact the rim lies on the mesh to a small part
    // of it (before the gaps of the chain were closed, 4-9 % of the rim was
    // off by up to 12 sagittas).
    Mesh rim;  // the triangles near the rim
    rim.positions = m.positions;
    for (const auto& tri : m.triangles) {
      const vec3& p = m.positions[tri[0]];
      if (std::fabs(std::hypot(p.x + 8.0, p.y + 1.5) - R) < 3.0 * h && std::fabs(p.z - 7.5) < 3.0 * h)
        rim.triangles.push_back(tri);
    }
    std::vector<double> d;
    for (int i = 0; i < 400; ++i) {
      const double t = 2.0 * M_PI * i / 400.0;
      d.push_back(distance_to_mesh(rim, vec3(-8.0 + R * std::cos(t), -1.5 + R * std::sin(t), 7.5), 3.0 * h));
    }
    const double sagitta = h * h / (8.0 * R);
    const auto within = [&](double bound) {
      return static_cast<double>(std::count_if(d.begin(), d.end(), [&](double x) { return x <= bound; })) / 400.0;
    };
    CHECK(within(0.01 * sagitta) >= 0.98);
    CHECK(*std::max_element(d.begin(), d.end()) < 0.05 * sagitta);
    CHECK(st.feature_gap_vertices > 0);
    if (h < 0.6) {  // the same mesh from one and two threads
      TessellateSettings one = s, two = s;
      one.threads = 1;
      two.threads = 2;
      const Mesh a = tessellate(part, one), b = tessellate(part, two);
      CHECK(a.positions == b.positions);
      CHECK(a.triangles == b.triangles);
      CHECK(a.positions == m.positions);
    }
  }
}

TEST_CASE("features: sample parts rotated by random angles stay valid solids with exact corners", "[tessellate]") {
  // The features are then not aligned with the lattice. Feature mode and
  // adaptive coarsening together, checked with the CGAL-backed check_mesh
  // (self-intersections included).
  std::mt19937_64 g(424242);
  std::uniform_real_distribution<double> u(-1.0, 1.0), angle(0.2, 3.0);
  struct Case {
    const char* file;
    const char* object;
    double cell, max_error;
  };
  for (const Case& c : {Case{"machined.json", "machined", 0.9, 0.05}, Case{"csg_part.json", "csg", 0.08, 0.004},
                        Case{"drill.json", "drill", 0.4, 0.02}}) {
    const SceneObject o = sample_object(c.file, c.object);
    const Solid part = *o.solid;
    TessellateSettings s;
    s.cell = c.cell;
    s.bounds = o.mesh.bounds;  // the drill's are in its scene (half-spaces and quadrics)
    const double volume = check_mesh(tessellate(part, s), {.self_intersections = false}).volume;
    for (int k = 0; k < 2; ++k) {
      vec3 axis(u(g), u(g), u(g));
      if (glm::length(axis) < 0.1) axis = vec3(1.0, 2.0, 3.0);
      axis = glm::normalize(axis);
      const double a = angle(g);
      INFO(c.file << " rotated by " << a << " about " << axis.x << " " << axis.y << " " << axis.z);
      s.features = true;
      s.max_error = c.max_error;
      if (!o.mesh.bounds.is_empty()) {  // the box around the rotated bounds
        const mat4 Rb = glm::rotate(mat4(1.0), a, axis);
        Box3 b;
        for (int q = 0; q < 8; ++q)
          b.expand(vec3(Rb * vec4((q & 1) ? o.mesh.bounds.max.x : o.mesh.bounds.min.x,
                                  (q & 2) ? o.mesh.bounds.max.y : o.mesh.bounds.min.y,
                                  (q & 4) ? o.mesh.bounds.max.z : o.mesh.bounds.min.z, 1.0)));
        s.bounds = b;
      }
      TessellateStats st;
      const Mesh m = tessellate(part.rotate(axis, a), s, &st);
      require_valid(m);
      CHECK(st.feature_vertices > 0);
      CHECK(m.num_triangles() * 3 < st.triangles_before_coarsening);
      CHECK(signed_volume(m) == Approx(volume).epsilon(0.01));
      if (std::string(c.file) == "machined.json") {
        const mat4 Rm = glm::rotate(mat4(1.0), a, axis);
        for (int q = 0; q < 8; ++q) {
          const vec3 corner((q & 1) ? 20 : -20, (q & 2) ? 15 : -15, (q & 4) ? 7.5 : -7.5);
          CHECK(nearest_vertex(m, vec3(Rm * vec4(corner, 1.0))) < 1e-9);
        }
      }
    }
  }
}
