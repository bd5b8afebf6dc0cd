// Adaptive resolution (TessellateSettings::max_error): fewer triangles at the
// same error, sharp features kept, still closed, manifold and free of
// self-intersections.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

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

// Largest |f| / |∇f| over the vertices, edge midpoints and random points of
// every triangle: the distance to the true surface for a distance field.
double max_error(const Solid& s, const Mesh& m, int random_points = 3, std::uint64_t seed = 1) {
  const Tape t = compile(s.field());
  PointEvaluator pe(t);
  GradientEvaluator ge(t);
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<vec3> pts;
  for (const auto& tri : m.triangles) {
    const vec3 a = m.positions[tri[0]], b = m.positions[tri[1]], c = m.positions[tri[2]];
    pts.insert(pts.end(), {a, 0.5 * (a + b), 0.5 * (b + c), 0.5 * (c + a), (a + b + c) / 3.0});
    for (int k = 0; k < random_points; ++k) {
      double x = u(g), y = u(g);
      if (x + y > 1) x = 1 - x, y = 1 - y;
      pts.push_back(a + x * (b - a) + y * (c - a));
    }
  }
  std::vector<double> v(pts.size());
  std::vector<vec3> gr(pts.size());
  pe.eval(pts, v);
  ge.eval(pts, {}, gr);
  double e = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) e = std::max(e, std::fabs(v[i]) / std::max(glm::length(gr[i]), 1e-12));
  return e;
}

// Largest |f| / |∇f| on a barycentric grid of spacing about `step` on
// every triangle (long triangles: far denser than max_error's points).
double dense_error(const Solid& s, const Mesh& m, double step) {
  const Tape t = compile(s.field());
  PointEvaluator pe(t);
  GradientEvaluator ge(t);
  double e = 0.0;
  std::vector<vec3> pts;
  for (const auto& tri : m.triangles) {
    const vec3 a = m.positions[tri[0]], b = m.positions[tri[1]], c = m.positions[tri[2]];
    const double len = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
    const int g = std::max(2, static_cast<int>(std::ceil(len / step)));
    pts.clear();
    for (int i = 0; i <= g; ++i)
      for (int j = 0; i + j <= g; ++j) pts.push_back(a + (double(i) / g) * (b - a) + (double(j) / g) * (c - a));
    std::vector<double> v(pts.size());
    std::vector<vec3> gr(pts.size());
    pe.eval(pts, v);
    ge.eval(pts, {}, gr);
    for (std::size_t i = 0; i < pts.size(); ++i) e = std::max(e, std::fabs(v[i]) / std::max(glm::length(gr[i]), 1e-12));
  }
  return e;
}

void require_valid(const Mesh& m) {
  const MeshReport r = check_mesh(m);
  INFO(r.summary());
  REQUIRE(r.is_valid_solid());
}

TessellateSettings settings(double cell, const Box3& b, bool features, double err) {
  return test::tessellate_settings(cell, b, features, err);
}

}  // namespace

TEST_CASE("adaptive: a box coarsens to its 12 triangles with exact corners", "[tessellate]") {
  const Solid b = box(vec3(2.0, 1.5, 1.0));
  const Box3 region(vec3(-1.1), vec3(1.1));
  TessellateStats st;
  const Mesh m = tessellate(b, settings(1.0 / 32, region, true, 1e-3), &st);
  require_valid(m);
  CHECK(m.num_triangles() == 12);
  CHECK(m.num_vertices() == 8);
  for (const vec3& p : m.positions)
    for (int k = 0; k < 3; ++k) CHECK(std::fabs(std::fabs(p[k]) - 0.5 * vec3(2.0, 1.5, 1.0)[k]) < 1e-9);
  CHECK(st.triangles_before_coarsening > 20000);
  CHECK(st.flat_nodes + st.collapses > 100);  // whole flat bricks, then collapses
  CHECK(m.has_normals());
}

TEST_CASE("adaptive: bricks along sharp edges are re-triangulated patch by patch", "[tessellate]") {
  // The bricks holding the box's edges and corners are cut along their sharp
  // chains into flat patches and re-triangulated before the collapses (they
  // used to stay fine: at this cell 11840 triangles were left for the
  // collapses, 6852 of them in edge bricks, then about 2000; rotated by 0.7,
  // 20836 and 12452); rotated, the chains cross the lattice at every angle.
  // Since a dropped vertex where a run bends round the end of a chain may be
  // covered by the brick across, 300 are left (3258 rotated). Closed,
  // manifold, no self-intersections, corners exact.
  const vec3 size(2.0, 1.5, 1.0);
  for (const double angle : {0.0, 0.7}) {
    INFO("angle " << angle);
    const vec3 axis = glm::normalize(vec3(1.0, 2.0, 3.0));
    const Solid b = box(size).rotate(axis, angle);
    TessellateStats st;
    const Mesh m = tessellate(b, settings(1.0 / 64, Box3(vec3(-1.45), vec3(1.45)), true, 8e-3), &st);
    require_valid(m);
    // Each face is one plane: re-triangulated whole from its boundary after
    // the flat nodes, before the collapses.
    CHECK(st.planar_regions >= 6);
    // (Rotated, fewer patches pass: the chains zigzag within the error.)
    CHECK(st.triangles_after_flattening * (angle == 0.0 ? 300 : 40) < st.triangles_before_coarsening);
    if (angle == 0.0) CHECK(m.num_triangles() <= 40);
    CHECK(m.num_triangles() * 50 < st.triangles_before_coarsening);
    // Every corner of the box is a vertex of the mesh.
    const mat4 R = glm::rotate(mat4(1.0), angle, axis);
    for (int c = 0; c < 8; ++c) {
      const vec3 corner(R * vec4(0.5 * size * vec3(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1), 1.0));
      double best = INFINITY;
      for (const vec3& p : m.positions) best = std::min(best, glm::length(p - corner));
      CHECK(best < 1e-9);
    }
  }
}

TEST_CASE("adaptive: bricks cut by one plane keep only their polygon's vertices on their faces", "[tessellate]") {
  // Boxes at random rotations: the bricks holding one face (and nothing
  // else) are reduced to ears of the polygon before the merge. The stats
  // still count the fine mesh (the same as the feature mode's without
  // coarsening); the result is valid and on the box's faces.
  std::mt19937_64 g(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.2, 1.4);
  const Box3 region(vec3(-1.45), vec3(1.45));
  const Solid flat = box(vec3(2.0, 1.5, 1.0));
  for (int trial = 0; trial < 3; ++trial) {
    const vec3 axis = glm::normalize(vec3(n01(g), n01(g), n01(g)));
    const double angle = u(g);
    INFO("trial " << trial);
    const Solid b = flat.rotate(axis, angle);
    TessellateStats st;
    const Mesh m = tessellate(b, settings(1.0 / 32, region, true, 1e-2), &st);
    require_valid(m);
    CHECK(st.planar_bricks * 2 > st.bricks);   // most bricks hold one face
    CHECK(st.planar_bricks < st.bricks);       // not those at the edges
    CHECK(st.triangles_before_coarsening == tessellate(b, settings(1.0 / 32, region, true, 0.0)).num_triangles());
    // Every vertex on the surface (the error is the limit's, at the edges).
    const Tape t = compile(b.field());
    PointEvaluator pe(t);
    std::vector<double> v(m.positions.size());
    pe.eval(m.positions, v);
    for (const double f : v) CHECK(std::fabs(f) < 1e-9);
    CHECK(max_error(b, m) <= 2.0 * 1e-2);  // (pessimistic where the max switches face)
    // The same mesh on one thread; and without feature vertices (smooth
    // mode), planar bricks too, still valid.
    TessellateSettings one = settings(1.0 / 32, region, true, 1e-2);
    one.threads = 1;
    const Mesh m1 = tessellate(b, one);
    CHECK(m1.positions == m.positions);
    CHECK(m1.triangles == m.triangles);
    TessellateStats ss;
    require_valid(tessellate(b, settings(1.0 / 32, region, false, 1e-2), &ss));
    CHECK(ss.planar_bricks == st.planar_bricks);
  }
  // Planes through lattice corners (values exactly 0 there, crossings kept
  // 2^-32 cells off them): a box whose faces are lattice planes, and a
  // diagonal plane through lattice corners cutting a box. (The lattice has
  // half a cell to spare: its corners are at -1 - 1/64 + k / 32 here.)
  for (const Solid& aligned :
       {box(vec3(2.0 * (-1.015625 + 54.0 / 32))), box(vec3(1.5)) & half_space(vec3(1.0, 1.0, 0.0), -2.0 * (-1.015625 + 40.0 / 32))}) {
    TessellateStats sa;
    const Mesh m = tessellate(aligned, settings(1.0 / 32, Box3(vec3(-1.0), vec3(1.0)), true, 1e-2), &sa);
    require_valid(m);
    CHECK(sa.planar_bricks > 0);
    CHECK(max_error(aligned, m) <= 2e-2);
  }
  // No false positives on a curved surface.
  TessellateStats st;
  const Mesh m = tessellate(sphere(1.0), settings(1.0 / 32, Box3(vec3(-1.2), vec3(1.2)), true, 1e-3), &st);
  require_valid(m);
  CHECK(st.planar_bricks == 0);
}

TEST_CASE("adaptive: bricks whose field has a plane's sign are built from the plane, counted exactly", "[tessellate]") {
  // A sphere cut by a tilted half-space, a box (near a face its exact
  // distance has that face's sign) and the box rotated: their plane bricks
  // are built without evaluating their corners, yet the fine mesh they stand
  // for is counted exactly (cells, triangles), and the result is valid with
  // every vertex on the surface (the feature vertices on the cut sphere's
  // circle to 1e-3, 0.03 cells: the point of the tangent planes is off a
  // curved edge; the feature mode alone places them so too).
  // With bounds away from the solid, and with the default ones (a cell
  // beyond it: the bricks of its faces then reach the bounds' planes, which
  // join the field, and must be found to lie outside them).
  const vec3 n = glm::normalize(vec3(0.3, 0.5, 0.8));
  const Solid flat = box(vec3(2.0, 1.5, 1.0));
  int i = 0;
  for (const Solid& s : {sphere(1.0) & half_space(n, 0.2), flat, flat.rotate(n, 0.7)}) {
    const bool curved = i == 0;
    INFO("solid " << i++);
    for (int run = 0; run < 4; ++run) {
      const bool features = run % 2 == 1;
      const Box3 region = run < 2 ? Box3(vec3(-1.45), vec3(1.45)) : Box3();
      INFO("features " << features << ", default bounds " << region.is_empty());
      TessellateStats fine_st, st;
      const Mesh fine = tessellate(s, settings(1.0 / 32, region, features, 0.0), &fine_st);
      const Mesh m = tessellate(s, settings(1.0 / 32, region, features, 1e-2), &st);
      require_valid(m);
      CHECK(st.planar_bricks > 0);
      CHECK(st.corner_evaluations + 729 * st.planar_bricks / 2 < fine_st.corner_evaluations);
      CHECK(st.surface_cells == fine_st.surface_cells);
      CHECK(st.triangles_before_coarsening == fine.num_triangles());
      const Tape t = compile(s.field());
      PointEvaluator pe(t);
      std::vector<double> v(m.positions.size());
      pe.eval(m.positions, v);
      for (const double f : v) CHECK(std::fabs(f) < (curved && features ? 1e-3 : 1e-9));
    }
  }
  // Clipped by the bounds: the bounds' planes are the surface there (they
  // dominate the solid's field in the bricks at its faces).
  for (const bool features : {false, true}) {
    INFO("clipped, features " << features);
    const Box3 clip(vec3(-0.8), vec3(0.8));
    TessellateStats fine_st, st;
    const Mesh fine = tessellate(box(vec3(2.0)), settings(1.0 / 32, clip, features, 0.0), &fine_st);
    const Mesh m = tessellate(box(vec3(2.0)), settings(1.0 / 32, clip, features, 1e-2), &st);
    require_valid(m);
    CHECK(st.clipped);
    CHECK(st.corner_evaluations + 729 * st.planar_bricks / 2 < fine_st.corner_evaluations);
    CHECK(st.surface_cells == fine_st.surface_cells);
    CHECK(st.triangles_before_coarsening == fine.num_triangles());
    if (features) CHECK(m.num_triangles() == 12);
  }
}

TEST_CASE("adaptive: plane faces with holes are re-triangulated whole, genus kept", "[tessellate]") {
  // A cube with a cylinder hole: its top and bottom faces are planar regions
  // with a hole each (annular loops), its four sides plain ones. The
  // re-triangulation keeps every boundary vertex, so the mesh stays closed,
  // of genus 1, with exact corners and the volume of the fine mesh.
  const Solid part = box(vec3(2.0)) - cylinder(0.5, 4.0);
  const Box3 region(vec3(-1.3), vec3(1.3));
  const Mesh fine = tessellate(part, settings(2.0 / 32, region, true, 0.0));
  TessellateStats st;
  const Mesh m = tessellate(part, settings(2.0 / 32, region, true, 0.01), &st);
  require_valid(m);
  const MeshReport r = check_mesh(m);
  CHECK(r.components == 1);
  CHECK(r.genus == 1);
  CHECK(st.planar_regions >= 6);
  CHECK(m.num_triangles() * 20 < fine.num_triangles());
  for (double x : {-1.0, 1.0})
    for (double y : {-1.0, 1.0})
      for (double z : {-1.0, 1.0}) {
        double best = INFINITY;
        for (const vec3& p : m.positions) best = std::min(best, glm::length(p - vec3(x, y, z)));
        CHECK(best < 1e-9);
      }
  CHECK(std::fabs(signed_volume(m) - signed_volume(fine)) < 0.01 * 24.0);  // within max_error over the area
  CHECK(max_error(part, m) <= 1.05 * 0.01);
}

TEST_CASE("adaptive: at most the plain error with at least 3x fewer triangles", "[tessellate]") {
  const Solid part = difference(box(vec3(2.0)), sphere(1.2, vec3(1.0))) - cylinder(0.4);
  const Box3 region(vec3(-1.05), vec3(1.05));
  for (double cell : {1.0 / 24, 1.0 / 40}) {
    INFO("cell " << cell);
    const Mesh plain = tessellate(part, settings(cell, region, false, 0.0));
    const double e_plain = max_error(part, plain, 48);  // dense: the plain mesh's own worst error
    const Mesh adaptive = tessellate(part, settings(cell, region, true, e_plain));
    require_valid(adaptive);
    const double e_adaptive = max_error(part, adaptive);
    CHECK(e_adaptive <= 1.05 * e_plain);
    CHECK(adaptive.num_triangles() * 3 <= plain.num_triangles());
    // Smooth mode (no feature vertices) also coarsens and stays valid.
    const Mesh smooth = tessellate(part, settings(cell, region, false, e_plain));
    require_valid(smooth);
    CHECK(smooth.num_triangles() * 3 <= plain.num_triangles());
    CHECK(max_error(part, smooth) <= 1.05 * e_plain);
  }
}

TEST_CASE("adaptive: long triangles across a crease below the feature angle stay within the error", "[tessellate]") {
  // A cylinder along x with its top cut flat: two straight creases of 20 and
  // 15 degrees, not features. The collapses make long triangles along x;
  // sample points (at most eight to a side) could miss the crease running
  // near and along an edge (1.06 E here before the triangles carried the
  // surface points they replace, from a 0.25-cell grid on every triangle).
  for (const double d : {0.94, 0.966}) {
    const Solid s = cylinder(1.0, 4.0).rotate(vec3(0.0, 1.0, 0.0), M_PI / 2) & half_space(vec3(0.0, 0.0, 1.0), -d);
    const Box3 region(vec3(-2.1, -1.1, -1.1), vec3(2.1, 1.1, 1.1));
    for (const double cell : {1.0 / 24, 1.0 / 32}) {
      INFO("cut at z = " << d << ", cell " << cell);
      const Mesh plain = tessellate(s, settings(cell, region, false, 0.0));
      const double e_plain = max_error(s, plain, 12);
      const Mesh adaptive = tessellate(s, settings(cell, region, true, e_plain));
      require_valid(adaptive);
      CHECK(adaptive.num_triangles() * 100 <= plain.num_triangles());
      CHECK(dense_error(s, adaptive, 0.25 * cell) <= e_plain);
    }
  }
}

TEST_CASE("adaptive: max_cell bounds the edge length", "[tessellate]") {
  const Solid b = box(vec3(2.0, 1.5, 1.0));
  TessellateSettings s = settings(1.0 / 16, Box3(vec3(-1.1), vec3(1.1)), true, 1e-3);
  s.max_cell = 0.3;
  const Mesh m = tessellate(b, s);
  require_valid(m);
  double longest = 0.0;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) longest = std::max(longest, glm::length(m.positions[t[k]] - m.positions[t[(k + 1) % 3]]));
  CHECK(longest <= 0.3 + 1e-12);
  CHECK(m.num_triangles() > 12);
  CHECK(m.num_triangles() < 2000);
}

TEST_CASE("adaptive: random CSG trees stay closed, manifold and free of self-intersections", "[tessellate]") {
  std::mt19937_64 g(20261213);
  std::uniform_real_distribution<double> c(-0.5, 0.5), s(0.2, 0.6), a(0.0, 3.0);
  const auto prim = [&]() -> Solid {
    switch (g() % 3) {
      case 0: return box(vec3(s(g), s(g), s(g)) * 2.0, vec3(c(g), c(g), c(g)));
      case 1: return sphere(s(g), vec3(c(g), c(g), c(g)));
      default: return cylinder(s(g) * 0.6, s(g) * 2.5).rotate(vec3(c(g), c(g), 1.0), a(g)).translate(vec3(c(g), c(g), c(g)));
    }
  };
  int meshed = 0, flattened = 0, rechecked = 0;
  for (int i = 0; i < 200; ++i) {
    Solid t = prim();
    for (int k = 0; k < 3; ++k) {
      const Solid o = prim();
      t = g() % 3 == 0 ? unite(t, o) : g() % 2 ? intersect(t, o) : difference(t, o);
    }
    t = t.rotate(vec3(c(g), c(g), c(g) + 1.0), a(g));
    INFO("tree " << i);
    TessellateStats st;
    TessellateSettings ts = settings(0.05, Box3(vec3(-1.6), vec3(1.6)), i % 2 == 0, 0.01);
    const Mesh m = tessellate(t, ts, &st);
    if (m.triangles.empty()) continue;
    require_valid(m);
    ++meshed;
    flattened += st.flat_nodes > 0 ? 1 : 0;
    // With max_error the fine feature mesh is first taken unchecked; when
    // the coarse result's check has to fall back to it, the checked feature
    // rounds run and the coarsening is redone (feature_rounds > 0).
    rechecked += st.feature_rounds > 0 ? 1 : 0;
    if (st.fragments_removed > 0) {
      // Again with the pieces of thin parts kept (they make that path more
      // likely: one of these trees takes it only with them).
      ts.remove_fragments = false;
      const Mesh k = tessellate(t, ts, &st);
      require_valid(k);
      rechecked += st.feature_rounds > 0 ? 1 : 0;
    }
  }
  CHECK(meshed >= 120);
  CHECK(rechecked >= 1);  // that path is taken by some of these trees
  CHECK(flattened >= meshed / 2);  // the flat-brick stage took part
}

TEST_CASE("adaptive: flat bricks of a sphere are re-triangulated without cracks, within the error", "[tessellate]") {
  // Every brick of a sphere is a curved disc: bricks (or their octants) flat
  // within max_error get a triangulation of their boundary loop, the others
  // stay fine; the mesh stays a closed manifold (a crack or T-junction would
  // leave edges with one triangle) at the requested error, for any threads.
  const Solid s = sphere(1.0);
  const Box3 region(vec3(-1.1), vec3(1.1));
  for (double err : {2e-3, 1e-2}) {
    INFO("max_error " << err);
    TessellateSettings set = settings(1.0 / 48, region, false, err);
    TessellateStats st;
    const Mesh m = tessellate(s, set, &st);
    require_valid(m);
    CHECK(st.flat_nodes > 100);
    CHECK(st.planar_regions == 0);  // nothing on a sphere lies in one plane
    CHECK(m.num_triangles() * 10 < st.triangles_before_coarsening);
    CHECK(max_error(s, m, 24) <= 1.05 * err);
    CHECK(std::fabs(signed_volume(m) - 4.0 / 3.0 * M_PI) < 4.0 * M_PI * err);  // within err of the area
    set.threads = 1;
    const Mesh one = tessellate(s, set);
    CHECK(one.positions == m.positions);
    CHECK(one.triangles == m.triangles);
  }
}

TEST_CASE("adaptive: settings are validated", "[tessellate]") {
  const Solid b = box(vec3(1.0));
  TessellateSettings s = settings(0.1, Box3(vec3(-1), vec3(1)), false, -1.0);
  CHECK_GEOM_ERROR(tessellate(b, s), InvalidArgument, "max_error must be a number >= 0");
  s.max_error = 0.01;
  s.max_cell = 0.05;
  // (Numbers in the shortest form that reads back: 0.1, not 0.10000000000000001.)
  CHECK_GEOM_ERROR(tessellate(b, s), InvalidArgument, "max_cell (0.05) must not be smaller than the cell (0.1)");
  s.max_cell = NAN;
  CHECK_GEOM_ERROR(tessellate(b, s), InvalidArgument, "max_cell must be a number >= 0");
  s.max_error = 0.0;  // (max_cell alone would be ignored)
  s.max_cell = 0.5;
  CHECK_GEOM_ERROR(tessellate(b, s), InvalidArgument, "max_cell (0.5) limits the adaptive mode's triangles: it needs max_error > 0");
}

TEST_CASE("adaptive: random CSG trees that once gave non-manifold meshes are valid solids", "[tessellate]") {
  // Found by scripts/stress_tessellate.py (random trees of seven kinds of
  // primitive, rotated, with smooth unions, at coarse errors and max_cell):
  // a feature node whose loop ran twice between the same kept vertices (its
  // chord doubled a sharp edge), a planar region's diagonal that was already
  // an edge round its boundary, and collapses in two slabs that each joined
  // the same two cut vertices. Each gave an edge of four triangles, and the
  // coarsening threw. In the last two a piece thinner than max_error folded
  // through itself, inside out. Now every one is a closed, manifold solid,
  // oriented outward, free of self-intersections, within the error of the
  // fine mesh's volume.
  std::ifstream in(test::test_data("adaptive_regressions.txt"));
  REQUIRE(in);
  std::string line;
  int cases = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double cell = 0.0, err = 0.0, max_cell = 0.0;
    ls >> cell >> err >> max_cell;
    std::string text;
    std::getline(ls, text);
    const Solid s(parse_expression(text));
    INFO("case " << cases << ": cell " << cell << ", max_error " << err << ", max_cell " << max_cell);
    TessellateSettings ts = settings(cell, Box3(vec3(-2.2), vec3(2.2)), true, err);
    ts.max_cell = max_cell;
    TessellateStats st;
    const Mesh m = tessellate(s, ts, &st);
    require_valid(m);
    CHECK(st.flat_nodes > 0);
    CHECK(m.num_triangles() * 2 < st.triangles_before_coarsening);
    const Mesh fine = tessellate(s, settings(cell, Box3(vec3(-2.2), vec3(2.2)), true, 0.0));
    CHECK(std::fabs(signed_volume(m) - signed_volume(fine)) <= err * surface_area(fine));
    ++cases;
  }
  CHECK(cases == 12);
}

TEST_CASE("adaptive: a cascade of failing flat nodes ends in one valid mesh for any number of threads", "[tessellate]") {
  // The drill part at a cell of 0.28 with max_error 0.0492: a node that
  // fails makes its neighbours keep the vertices they share with it, and
  // some of them fail in turn, for dozens of rounds (36 when written). The
  // rounds after the sixth only revisit what changed; debug builds check
  // each of them against the full computation (kept vertices, untested
  // nodes, covering counts, repeated edges) and throw Internal on a
  // difference.
  const Scene scene = Scene::load(std::string(LIBGEOM_SOURCE_DIR) + "/samples/scenes/drill.json");
  const Solid& drill = *scene.object("drill").solid;
  TessellateSettings s = settings(0.28, Box3(vec3(-6.5, -6.5, -11.0), vec3(6.5, 6.5, 61.0)), true, 0.0492);
  TessellateStats st;
  s.threads = 2;
  const Mesh two = tessellate(drill, s, &st);
  CHECK(st.flatten_rounds >= 20);
  CHECK(st.flat_nodes > 1000);
  CHECK(two.num_triangles() * 10 < st.triangles_before_coarsening);
  require_valid(two);
  s.threads = 1;
  const Mesh one = tessellate(drill, s);
  CHECK(one.positions == two.positions);
  CHECK(one.triangles == two.triangles);
}
