#include <geom/tessellate/tessellate.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include <geom/implicit/implicit.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include "support/mesh_checks.hpp"
#include "support/test_support.hpp"

using namespace geom;

namespace {

constexpr double kPi = std::numbers::pi;

// The part (b): box [−1,1]³ minus sphere r = 1.3, union cylinder
// r = 0.4 along z with |z| <= 1.5.
Solid part_b() { return (box(vec3(2.0)) - sphere(1.3)) | cylinder(0.4, 3.0); }

// Exact volume of part (b): box minus ball (the ball's caps outside the box
// removed), plus the cylinder outside the remaining solid.
double part_b_volume() {
  const double r = 1.3;
  // Volume of ball ∩ cube [−1,1]³ by the cap formula: the ball minus six caps
  // of height h = r − 1 (caps do not overlap: r < √2).
  const double h = r - 1.0;
  const double cap = kPi * h * h * (3 * r - h) / 3.0;
  const double ball_in_box = 4.0 / 3.0 * kPi * r * r * r - 6.0 * cap;
  const double box_minus_ball = 8.0 - ball_in_box;
  // The cylinder r = 0.4, |z| <= 1.5 lies inside the ball for |z| <= √(1.69 − 0.16)
  // = 1.2369..., i.e. it is removed there; it adds its full volume (3.0 length)
  // minus the part already in box-minus-ball (none: within r < 0.4 of the axis
  // the box points with |z| <= 1 are inside the ball since 0.16 + 1 < 1.69).
  const double cyl = kPi * 0.16 * 3.0;
  return box_minus_ball + cyl;
}

void check_solid_mesh(const Mesh& m, double volume, double rel_tol, std::size_t components,
                      int genus, bool self_intersections = true) {
  const MeshReport r = test::check_closed_outward(m, self_intersections);
  INFO(r.summary());
  CHECK_FALSE(r.has_degenerate);
  CHECK_FALSE(r.has_duplicates);
  if (self_intersections) CHECK_FALSE(r.self_intersecting);
  CHECK(r.components == components);
  CHECK(r.genus == genus);
  CHECK(r.volume == Approx(volume).epsilon(rel_tol));
}

// Every vertex within tol (relative to the cell) of the zero set: the field
// changes sign within tol·cell along the vertex's lattice axis.
void check_on_surface(const Mesh& m, const Solid& s, double cell, double tol) {
  PointEvaluator ev(compile(s.field()));
  std::size_t bad = 0;
  for (const vec3& p : m.positions) {
    bool ok = false;
    for (int a = 0; a < 3 && !ok; ++a) {
      vec3 lo = p, hi = p;
      lo[a] -= tol * cell;
      hi[a] += tol * cell;
      const double f0 = ev.eval(lo), f1 = ev.eval(hi), f = ev.eval(p);
      ok = f == 0.0 || (f0 < 0.0) != (f1 < 0.0) || (f0 < 0.0) != (f < 0.0);
    }
    if (!ok) ++bad;
  }
  CHECK(bad == 0);
}

}  // namespace

TEST_CASE("tessellate: sphere is closed, manifold, outward, on the surface", "[tessellate]") {
  const int res = GENERATE(16, 64, 128, 256);
  TessellateSettings s;
  s.resolution = res;
  TessellateStats st;
  const Solid ball = sphere(1.0);
  const Mesh m = tessellate(ball, s, &st);
  INFO(st.summary());
  // The bar: volume within 0.5 % at 128 cells, 0.1 % at 256.
  check_solid_mesh(m, 4.0 / 3.0 * kPi, res >= 256 ? 0.001 : res >= 128 ? 0.005 : 0.05, 1, 0, res <= 64);
  check_on_surface(m, ball, st.cell, 1e-9);
  REQUIRE(m.normals.size() == m.positions.size());
  for (std::size_t i = 0; i < m.positions.size(); i += 17)
    test::require_near(m.normals[i], glm::normalize(m.positions[i]), 1e-9);
  CHECK_FALSE(st.clipped);
}

TEST_CASE("tessellate: the CSG part (b) meets the quality bar", "[tessellate]") {
  const int res = GENERATE(64, 128, 256);
  TessellateSettings s;
  s.resolution = res;
  TessellateStats st;
  const Solid part = part_b();
  const Mesh m = tessellate(part, s, &st);
  INFO(st.summary());
  // Box minus ball is the frame of the cube's 12 edges (genus 5: the face
  // holes of radius √0.69 do not reach the edges); the cylinder passes
  // through the top and bottom holes without touching it: 2 components.
  check_solid_mesh(m, part_b_volume(), res >= 256 ? 0.001 : res >= 128 ? 0.005 : 0.02, 2, 5, res == 64);
  check_on_surface(m, part, st.cell, 1e-9);
  CHECK(st.nodes_culled > 0);
  CHECK(st.mean_leaf_tape_length < st.tape_length);
}

TEST_CASE("tessellate: identical for 1 and 2 threads", "[tessellate]") {
  TessellateSettings s;
  s.resolution = 96;
  s.threads = 1;
  const Mesh a = tessellate(part_b(), s);
  s.threads = 2;
  const Mesh b = tessellate(part_b(), s);
  REQUIRE(a.positions.size() == b.positions.size());
  REQUIRE(a.triangles.size() == b.triangles.size());
  CHECK(a.positions == b.positions);
  CHECK(a.triangles == b.triangles);
  CHECK(a.normals == b.normals);
}

TEST_CASE("tessellate: a solid crossing the bounds is cut and closed", "[tessellate]") {
  TessellateSettings s;
  s.bounds = Box3(vec3(-2, -2, -2), vec3(2, 2, 0.0));
  s.resolution = 64;
  TessellateStats st;
  const Mesh m = tessellate(sphere(1.0), s, &st);
  CHECK(st.clipped);
  check_solid_mesh(m, 2.0 / 3.0 * kPi, 0.01, 1, 0);
  // The cut face lies on z = 0.
  std::size_t on_plane = 0;
  for (const vec3& p : m.positions) on_plane += std::fabs(p.z) < 1e-12;
  CHECK(on_plane > 50);
}

TEST_CASE("tessellate: grid points exactly on the surface give no degenerate triangles",
          "[tessellate]") {
  // Bounds [−1, 1]³ at cell 0.125 puts lattice corners at odd multiples of
  // 1/16; a box of half size 1.0625 − 1/16·k has faces exactly on them.
  TessellateSettings s;
  s.cell = 0.125;
  s.bounds = Box3(vec3(-1.0), vec3(1.0));
  const Solid b = box(vec3(2 * 0.6875));  // faces at ±0.6875 = −1.0625 + 3·0.125
  const Mesh m = tessellate(b, s);
  // Marching cubes bevels each box edge by at most half a cell square per
  // unit length (sharp edges are issue 11's feature mode).
  const double a = 2 * 0.6875, bevel = 12 * a * 0.125 * 0.125 / 2;
  check_solid_mesh(m, a * a * a, bevel / (a * a * a), 1, 0);
  // A plane through many grid points, cut by the bounds: z < 0.3125.
  const Mesh h = tessellate(half_space(vec3(0, 0, 1), 0.6875 - 1.0), s);
  const double v = 4.0 * 1.3125, edges = 8 * 2.0 + 4 * 1.3125;
  check_solid_mesh(h, v, edges * 0.125 * 0.125 / 2 / v, 1, 0);
}

TEST_CASE("tessellate: touching spheres and thin walls stay manifold", "[tessellate]") {
  TessellateSettings s;
  s.resolution = 48;
  const Solid two = sphere(0.5, vec3(-0.5, 0, 0)) | sphere(0.5, vec3(0.5, 0, 0));
  const MeshReport r = check_mesh(tessellate(two, s));
  CHECK(r.closed);
  CHECK(r.edge_manifold);
  CHECK(r.vertex_manifold);
  CHECK(r.oriented);
  CHECK_FALSE(r.self_intersecting);
  // A wall half a cell thick: resolved or absent, never non-manifold.
  const double cell = 2.0 / 40;
  const Solid wall = box(vec3(1.0, 1.0, 0.5 * cell));
  const MeshReport w = check_mesh(tessellate(wall, s));
  CHECK(w.closed);
  CHECK(w.edge_manifold);
  CHECK(w.vertex_manifold);
  CHECK(w.oriented);
  CHECK_FALSE(w.has_degenerate);
}

TEST_CASE("tessellate: two loops of one cell whose fans would cross get centre vertices", "[tessellate]") {
  // After scripts/stress_tessellate.py --wide found the kind, a search over
  // gyroid sheets blended into a box found this small one. In one cell the corners alternate in sign (marching cubes'
  // case 13) and the surface is two hexagons, interlocked: a fan from an
  // apex on each would run its long diagonal under the other's, and the two
  // pieces would cross (4 intersecting pairs before). They get centre
  // vertices instead, polished onto the field. (Polishing makes it: the
  // crossings on the true field are not those of one trilinear patch; with
  // linear interpolation, polish=false, this cell's fans stay apart.)
  const Solid s = smooth_union(box(vec3(0.54, 1.17, 0.7)), gyroid(0.62, 0.14) & sphere(0.94), 0.17);
  TessellateSettings set;
  set.cell = 0.1;
  set.bounds = Box3(vec3(-1.1), vec3(1.1));
  const MeshReport r = check_mesh(tessellate(s, set));
  INFO(r.summary());
  CHECK(r.is_valid_solid());
  CHECK_FALSE(r.self_intersecting);
  set.features = true;
  CHECK(check_mesh(tessellate(s, set)).is_valid_solid());
  set.features = false;  // (adaptive: the fine mesh crossed, so its check fell back to it)
  set.max_error = 0.05;
  TessellateStats st;
  const Mesh coarse = tessellate(s, set, &st);
  CHECK(check_mesh(coarse).is_valid_solid());
  CHECK(coarse.num_triangles() * 3 < st.triangles_before_coarsening * 2);  // coarsened: no fallback
}

TEST_CASE("tessellate: ambiguous faces follow the true field, not the bilinear guess",
          "[tessellate]") {
  // A bar of radius 0.15 cells along a face diagonal of the lattice, through
  // lattice corners: those corners are inside, their face neighbours (0.71
  // cells from the axis) outside. On each face the bar crosses, the bilinear
  // interpolant separates the two inside corners (0.15^2 < 0.56^2); the true
  // field at the face's saddle (its centre) is inside the bar. Marching
  // cubes with the asymptotic decider gives one small closed piece per
  // corner; deciding by the field gives one bar.
  const double h = 0.1, r = 0.15 * h;
  const Expr d = sqrt((x() - y()) * (x() - y()) * Expr(0.5) + z() * z()) - Expr(r);
  const Solid bar(max(d, max(abs(x()), abs(y())) - Expr(0.5)));
  TessellateSettings s;
  s.cell = h;
  s.bounds = Box3(vec3(-0.65, -0.65, -0.05), vec3(0.65, 0.65, 0.05));  // lattice origin -0.7, -0.1
  TessellateStats st;
  const Mesh m = tessellate(bar, s, &st);
  const MeshReport rep = test::check_closed_outward(m, true);
  INFO(rep.summary());
  CHECK_FALSE(rep.self_intersecting);
  CHECK(rep.components == 1);
  CHECK(rep.genus == 0);
  // The same lattice values with the bilinear decider (the dense path, which
  // has no field to ask): one piece per inside corner on the diagonal.
  PointEvaluator ev(compile(max(bar.field(), Expr(-1.0))));
  const int n = st.nx + 1, nz = st.nz + 1;
  const vec3 origin = st.bounds.min - vec3(0.5 * h);
  std::vector<double> v(static_cast<std::size_t>(n) * n * nz);
  int inside = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double f = ev.eval(origin + h * vec3(i, j, k));
        v[static_cast<std::size_t>((k * n + j) * n + i)] = f;
        inside += f < 0.0 ? 1 : 0;
      }
  const MeshReport dense = check_mesh(marching_cubes(v, n, n, nz, vec3(h), origin, 0.0));
  CHECK(inside >= 9);
  CHECK(dense.components == static_cast<std::size_t>(inside));
}

TEST_CASE("tessellate: the dense path equals the octree path on the same lattice",
          "[tessellate]") {
  TessellateSettings s;
  s.resolution = 40;
  s.polish = false;
  s.normals = false;
  TessellateStats st;
  const Solid part = part_b();
  const Mesh a = tessellate(part, s, &st);
  // Sample the same (clipped) field at the same lattice corners.
  const Box3& B = st.bounds;
  const Expr clip = max(max(max(Expr(B.min.x) - x(), x() - Expr(B.max.x)),
                            max(Expr(B.min.y) - y(), y() - Expr(B.max.y))),
                        max(Expr(B.min.z) - z(), z() - Expr(B.max.z)));
  PointEvaluator ev(compile(max(part.field(), clip)));
  const int nx = st.nx + 1, ny = st.ny + 1, nz = st.nz + 1;
  const vec3 origin = B.min - vec3(0.5 * st.cell);
  std::vector<double> v(static_cast<std::size_t>(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        v[static_cast<std::size_t>((k * ny + j) * nx + i)] =
            ev.eval(origin + st.cell * vec3(i, j, k));
  const Mesh b = marching_cubes(v, nx, ny, nz, vec3(st.cell), origin, 0.0);
  REQUIRE(a.triangles.size() == b.triangles.size());
  REQUIRE(a.positions.size() == b.positions.size());
  // Same vertices in the same (edge-key) order; the same triangles, listed
  // in another order since the two paths cut the lattice into other blocks.
  const auto canonical = [](std::vector<Mesh::Triangle> t) {
    for (auto& tri : t) std::rotate(tri.begin(), std::min_element(tri.begin(), tri.end()), tri.end());
    std::sort(t.begin(), t.end());
    return t;
  };
  CHECK(canonical(a.triangles) == canonical(b.triangles));
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    REQUIRE(glm::length(a.positions[i] - b.positions[i]) < 1e-12);
}

TEST_CASE("marching_cubes: closes solids at the grid boundary and rejects bad input",
          "[tessellate]") {
  const int n = 20;
  std::vector<double> v(n * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) v[static_cast<std::size_t>((k * n + j) * n + i)] = k - 9.5;  // half-space
  const Mesh m = marching_cubes(v, n, n, n);
  const MeshReport r = check_mesh(m);
  CHECK(r.is_valid_solid());
  // Slab from z = −0.5 (cap) to z = 9.5, x, y from −0.5 to 19.5, with its
  // 12 edges bevelled by a right triangle of legs 1/2 (area 1/8) each.
  const double edges = 4 * 10.0 + 8 * 20.0;
  CHECK(r.volume == Approx(20.0 * 20.0 * 10.0 - edges / 8.0).epsilon(0.001));
  CHECK_GEOM_ERROR(marching_cubes(v, n, n, n - 1), InvalidArgument, "expected nx*ny*nz");
  CHECK_GEOM_ERROR(marching_cubes(v, 1, n * n, n), InvalidArgument, "at least 2");
  CHECK_GEOM_ERROR(marching_cubes(v, n, n, n, vec3(1, 0, 1)), InvalidArgument, "spacing");
  v[5] = std::nan("");
  CHECK_GEOM_ERROR(marching_cubes(v, n, n, n), InvalidArgument, "values[5]");
}

TEST_CASE("tessellate: bad settings are rejected with clear messages", "[tessellate]") {
  TessellateSettings s;
  s.cell = 0.1;
  s.resolution = 10;
  CHECK_GEOM_ERROR(tessellate(sphere(1), s), InvalidArgument, "either cell or resolution");
  s = {};
  s.cell = -1;
  CHECK_GEOM_ERROR(tessellate(sphere(1), s), InvalidArgument, "cell must be a positive");
  s = {};
  s.resolution = 2;
  CHECK_GEOM_ERROR(tessellate(sphere(1), s), InvalidArgument, "at least 4");
  s = {};
  CHECK_GEOM_ERROR(tessellate(gyroid(1.0, 0.1), s), InvalidArgument, "unbounded");
  s.cell = 1e-7;
  CHECK_GEOM_ERROR(tessellate(sphere(1), s), InvalidArgument, "use a larger cell");
}

TEST_CASE("tessellate: cancellation and progress", "[tessellate]") {
  TessellateSettings s;
  s.resolution = 64;
  int calls = 0;
  s.progress = [&](const ProgressInfo& i) {
    ++calls;
    return i.fraction < 0.2;
  };
  CHECK_GEOM_ERROR(tessellate(sphere(1), s), Cancelled, "cancelled");
  CHECK(calls > 0);
  s.progress = nullptr;
  s.cancel.cancel();
  CHECK_GEOM_ERROR(tessellate(sphere(1), s), Cancelled, "cancelled");
}

TEST_CASE("tessellate: an empty solid gives an empty mesh", "[tessellate]") {
  const Solid nothing = sphere(1.0) & sphere(1.0, vec3(5, 0, 0));
  const Mesh m = tessellate(nothing);
  CHECK(m.empty());
}

TEST_CASE("tessellate: a hollow ball has an inward cavity and passes the check", "[tessellate]") {
  TessellateSettings s;
  s.resolution = 40;
  const Mesh m = tessellate(sphere(1.0) - sphere(0.5), s);
  const MeshReport r = check_mesh(m);
  INFO(r.summary());
  CHECK(r.is_valid_solid());
  CHECK(r.components == 2);
  CHECK(r.volume == Approx(4.0 / 3.0 * kPi * (1.0 - 0.125)).epsilon(0.02));
  // Flipping the whole mesh turns the outer shell inward.
  const MeshReport f = check_mesh(flipped(m));
  CHECK_FALSE(f.outward);
  CHECK(f.inward_components.size() >= 1);  // the outer shell at least
}

namespace {

// A bar of radius 0.15 cells along the lattice's body diagonal from the
// origin (a lattice corner) to distance `length`: its lattice corners are
// inside, and no two of them share a cell face or edge, so marching cubes
// gives one small closed piece per corner.
Solid diagonal_bar(double h, double length) {
  const Expr t = (x() + y() + z()) * Expr(1.0 / std::sqrt(3.0));
  const Expr d2 = x() * x() + y() * y() + z() * z() - t * t;
  const Expr side = sqrt(max(d2, Expr(0.0))) - Expr(0.15 * h);
  return Solid(max(side, max(-t, t - Expr(length))));
}

}  // namespace

TEST_CASE("tessellate: pieces of a part thinner than a cell are removed, real small bodies kept",
          "[tessellate]") {
  const double h = 0.1;
  TessellateSettings s;
  s.cell = h;
  // Lattice origin -0.6 (half a cell below the bounds): corner (6, 6, 6) is
  // the origin, corners (6 + i, 6 + i, 6 + i) lie on the bar's axis.
  s.bounds = Box3(vec3(-0.55), vec3(0.85));
  const Solid bar = diagonal_bar(h, 1.1);
  const Solid ball = sphere(0.25);
  const Solid part = ball | bar;
  TessellateStats st;
  s.remove_fragments = false;
  const MeshReport pieces = check_mesh(tessellate(part, s, &st));
  INFO(pieces.summary());
  CHECK(pieces.is_valid_solid());
  CHECK(st.fragments_removed == 0);
  // Corners at distances 0.35 .. 1.04 along the axis, outside the ball: 5.
  CHECK(pieces.components == 6);
  s.remove_fragments = true;
  const Mesh m = tessellate(part, s, &st);
  const MeshReport one = check_mesh(m);
  INFO(one.summary());
  CHECK(one.is_valid_solid());
  CHECK(one.components == 1);
  CHECK(st.fragments_removed == 5);
  CHECK(one.volume == Approx(pieces.volume).epsilon(0.01));  // the pieces are tiny
  CHECK(st.summary().find("5 fragments") != std::string::npos);
  // The bar alone (corners 1..4 on the axis inside; corner 0 is on its end
  // plane, f = 0, outside): one body, its largest piece (the first of
  // equals) kept.
  const MeshReport alone = check_mesh(tessellate(diagonal_bar(h, 0.75), s, &st));
  CHECK(alone.components == 1);
  CHECK(st.fragments_removed == 3);

  // A cavity the bar crosses (its pieces inside the cavity are joined to the
  // ball's solid, whose boundary there is the cavity's surface): the pieces
  // go, the cavity stays (the cavity and the ball bound one region).
  TessellateSettings cs = s;
  cs.bounds = Box3(vec3(-0.55), vec3(0.95));
  const Solid hollow = (sphere(0.45) - sphere(0.13, vec3(0.1))) | diagonal_bar(h, 1.1);
  cs.remove_fragments = false;
  const MeshReport all = check_mesh(tessellate(hollow, cs, &st));
  CHECK(all.components == 7);
  cs.remove_fragments = true;
  const MeshReport cav = check_mesh(tessellate(hollow, cs, &st));
  INFO(cav.summary());
  CHECK(cav.is_valid_solid());
  CHECK(cav.components == 2);  // the ball and its cavity
  CHECK(st.fragments_removed == 5);
  CHECK(cav.volume == Approx(all.volume).epsilon(1e-3));

  // Small bodies that are not joined stay: balls of 0.7 cells, 2.5 cells
  // apart (closer than a cell to nothing), and a small cavity in a large ball.
  Solid balls = sphere(0.07, vec3(0.0));
  for (int i = 1; i < 4; ++i) balls = balls | sphere(0.07, vec3(0.25 * i, 0.0, 0.0));
  const MeshReport kept = check_mesh(tessellate(balls, s, &st));
  INFO(kept.summary());
  CHECK(kept.components == 4);
  CHECK(st.fragments_removed == 0);
  // A small ball two cells thick (its centre corner's six neighbours are
  // inside) a cell from a large one is never taken for a piece.
  const MeshReport fat = check_mesh(tessellate(sphere(0.45) | sphere(0.15, vec3(0.7, 0.0, 0.0)), s, &st));
  CHECK(fat.components == 2);
  CHECK(st.fragments_removed == 0);
  TessellateSettings c;
  c.cell = h;
  const MeshReport cavity = check_mesh(tessellate(sphere(0.5) - sphere(0.12), c, &st));
  CHECK(cavity.is_valid_solid());
  CHECK(cavity.components == 2);
  CHECK(st.fragments_removed == 0);
}

TEST_CASE("tessellate: the gyroid sample is one body at every resolution tested", "[tessellate]") {
  // Where the sphere cuts the gyroid sheet at a grazing angle the solid has
  // slivers thinner than a cell; their pieces are removed.
  const Solid g = gyroid(2.0, 0.3) & sphere(3.0);
  for (int res : {48, 96}) {
    TessellateSettings s;
    s.resolution = res;
    s.threads = 1;
    TessellateStats st;
    const Mesh a = tessellate(g, s, &st);
    const MeshReport r = test::check_closed_outward(a, true);
    INFO(res << ": " << r.summary());
    CHECK_FALSE(r.self_intersecting);
    CHECK_FALSE(r.has_degenerate);
    CHECK(r.components == 1);
    CHECK(st.fragments_removed > 0);
    s.threads = 2;
    const Mesh b = tessellate(g, s);
    CHECK(a.positions == b.positions);
    CHECK(a.triangles == b.triangles);
  }
  // In the feature mode too (the pieces' loops get feature points).
  TessellateSettings f;
  f.resolution = 48;
  f.features = true;
  TessellateStats st;
  const MeshReport r = test::check_closed_outward(tessellate(g, f, &st), true);
  INFO(r.summary());
  CHECK_FALSE(r.self_intersecting);
  CHECK(r.components == 1);
  CHECK(st.fragments_removed > 0);
}
