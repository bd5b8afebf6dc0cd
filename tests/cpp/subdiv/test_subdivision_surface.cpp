// Tests of geom::SubdivisionSurface: counts, symmetry, sharpness, Loop,
// parameterization, limit evaluation, tessellation and every error path.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <thread>

#include <geom/subdiv/subdivision_surface.hpp>
#include <support/test_support.hpp>

#include "subdiv_cages.hpp"

using geom::BoundaryInterpolation;
using geom::Crease;
using geom::LimitSample;
using geom::Mesh;
using geom::SubdivCage;
using geom::SubdivisionSurface;
using geom::SubdivOptions;
using geom::SubdivScheme;
using geom::vec3;
using geom::index_t;

namespace {

SubdivOptions scheme(SubdivScheme s) {
  SubdivOptions o;
  o.scheme = s;
  return o;
}

// Uniform cubic B-spline basis on [0, 1].
std::array<double, 4> bspline(double t) {
  const double s = 1.0 - t;
  return {s * s * s / 6.0, (3 * t * t * t - 6 * t * t + 4) / 6.0, (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6.0,
          t * t * t / 6.0};
}
std::array<double, 4> bspline_d(double t) {
  const double s = 1.0 - t;
  return {-s * s / 2.0, (9 * t * t - 12 * t) / 6.0, (-9 * t * t + 6 * t + 3) / 6.0, t * t / 2.0};
}

// True when point set b is a permutation of point set a (within tol).
bool same_point_set(const std::vector<vec3>& a, const std::vector<vec3>& b, double tol) {
  if (a.size() != b.size()) return false;
  auto key = [](const vec3& p) { return std::array<double, 3>{p.x, p.y, p.z}; };
  std::vector<std::array<double, 3>> sa, sb;
  for (const auto& p : a) sa.push_back(key(p));
  for (const auto& p : b) sb.push_back(key(p));
  std::sort(sb.begin(), sb.end());
  for (const auto& p : sa) {
    // candidates with x within tol
    auto lo = std::lower_bound(sb.begin(), sb.end(), std::array<double, 3>{p[0] - tol, -1e300, -1e300});
    bool found = false;
    for (auto it = lo; it != sb.end() && (*it)[0] <= p[0] + tol; ++it)
      if (std::abs((*it)[1] - p[1]) <= tol && std::abs((*it)[2] - p[2]) <= tol) {
        found = true;
        break;
      }
    if (!found) return false;
  }
  return true;
}

std::vector<double> radii(const std::vector<vec3>& pts) {
  std::vector<double> r;
  for (const auto& p : pts) r.push_back(glm::length(p));
  return r;
}
double spread(const std::vector<vec3>& pts) {
  const auto r = radii(pts);
  const auto [lo, hi] = std::minmax_element(r.begin(), r.end());
  double mean = 0.0;
  for (double x : r) mean += x;
  mean /= static_cast<double>(r.size());
  return (*hi - *lo) / mean;
}

}  // namespace

TEST_CASE("SubdivisionSurface: Catmull-Clark counts on the cube follow V+E+F", "[subdiv]") {
  const SubdivisionSurface s(test::cube_cage());
  CHECK(s.num_vertices() == 8);
  CHECK(s.num_edges() == 12);
  CHECK(s.num_faces() == 6);
  std::size_t v = 8, e = 12, f = 6, sum_valence = 24;
  for (int level = 1; level <= 4; ++level) {
    const SubdivCage c = s.refine_cage(level);
    const SubdivisionSurface r(c);
    const std::size_t v2 = v + e + f, e2 = 2 * e + sum_valence, f2 = sum_valence;
    CHECK(r.num_vertices() == v2);
    CHECK(r.num_edges() == e2);
    CHECK(r.num_faces() == f2);
    CHECK(std::all_of(c.face_sizes.begin(), c.face_sizes.end(), [](index_t n) { return n == 4; }));
    v = v2, e = e2, f = f2, sum_valence = 4 * f2;
  }
  for (int level = 0; level <= 10; ++level) CHECK(s.refined_face_count(level) == (std::uint64_t{6} << (2 * level)));
  CHECK_GEOM_ERROR((void)s.refined_face_count(-1), DomainError, "refined_face_count: level must be in [0, 10]");
  const SubdivCage l2 = s.refine_cage(2);
  CHECK(l2.num_vertices() == 98);
  CHECK(l2.num_faces() == 96);
  const Mesh m = s.refine(2);
  CHECK(m.num_vertices() == 98);
  CHECK(m.num_triangles() == 192);
  CHECK(test::closed_and_oriented(m));
  CHECK(test::volume(m) > 0.0);
}

TEST_CASE("SubdivisionSurface: the limit of the cube lies inside it and keeps its symmetry", "[subdiv]") {
  const SubdivisionSurface s(test::cube_cage());
  const Mesh lim = s.refine(3, {.limit = true});
  REQUIRE(lim.num_vertices() == 386);
  for (const auto& p : lim.positions) {
    CHECK(std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) < 1.0);
    CHECK(glm::length(p) > 0.5);
  }
  // The 48 symmetries of the cube: coordinate permutations and sign flips.
  const std::array<std::array<int, 3>, 6> perms = {{{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  int checked = 0;
  for (const auto& perm : perms)
    for (int signs = 0; signs < 8; ++signs) {
      std::vector<vec3> moved;
      for (const auto& p : lim.positions) {
        vec3 q;
        for (int k = 0; k < 3; ++k) q[k] = ((signs >> k) & 1 ? -1.0 : 1.0) * p[perm[static_cast<std::size_t>(k)]];
        moved.push_back(q);
      }
      CHECK(same_point_set(lim.positions, moved, 1e-12));
      ++checked;
    }
  CHECK(checked == 48);
  // The limit of a cube corner: the Catmull-Clark limit mask of a vertex of
  // valence n in a quad mesh is (n^2 v + 4 sum(edge neighbours) + sum(diagonal
  // neighbours)) / (n (n + 5)); at (1, 1, 1) that is (9 + 4 - 1) / 24 = 1/2.
  const Mesh l0 = s.refine(0, {.limit = true});
  for (const auto& p : l0.positions)
    for (int k = 0; k < 3; ++k) CHECK(std::abs(p[k]) == Approx(0.5).epsilon(1e-12));
  // The limit normals at the corners point along the diagonals.
  for (std::size_t i = 0; i < 8; ++i)
    CHECK(glm::dot(l0.normals[i], glm::normalize(l0.positions[i])) == Approx(1.0).epsilon(1e-12));
}

TEST_CASE("SubdivisionSurface: a regular region is the uniform bicubic B-spline of its 4x4 neighbourhood",
          "[subdiv]") {
  auto z = [](int i, int j) { return std::sin(1.3 * i) * std::cos(0.7 * j) + 0.1 * i * j; };
  const SubdivCage c = test::grid_cage(5, z);
  const SubdivisionSurface s(c);
  const index_t face = 2 * 5 + 2;  // face (2, 2): vertices 1..4 around it are all regular
  for (double u : test::linspace(0.0, 1.0, 7))
    for (double v : test::linspace(0.0, 1.0, 7)) {
      const auto bu = bspline(u), bv = bspline(v), du = bspline_d(u), dv = bspline_d(v);
      vec3 p(0.0), pu(0.0), pv(0.0);
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
          const vec3& q = c.positions[static_cast<std::size_t>((1 + j) * 6 + (1 + i))];
          p += bu[static_cast<std::size_t>(i)] * bv[static_cast<std::size_t>(j)] * q;
          pu += du[static_cast<std::size_t>(i)] * bv[static_cast<std::size_t>(j)] * q;
          pv += bu[static_cast<std::size_t>(i)] * dv[static_cast<std::size_t>(j)] * q;
        }
      const LimitSample ls = s.evaluate_limit(face, u, v);
      test::require_near(ls.position, p, 1e-12);
      test::require_near(ls.du, pu, 1e-12);
      test::require_near(ls.dv, pv, 1e-12);
      test::require_near(ls.normal, glm::normalize(glm::cross(pu, pv)), 1e-12);
    }
}

TEST_CASE("SubdivisionSurface: an infinitely sharp cube stays a cube", "[subdiv]") {
  SubdivCage c = test::cube_cage();
  c.creases = test::cube_edges(geom::kInfinitelySharp);
  const SubdivisionSurface s(c);
  auto on_cube = [](const vec3& p) {
    const double m = std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)});
    return std::abs(m - 1.0) < 1e-12;
  };
  const Mesh r = s.refine(3);
  for (const auto& p : r.positions) CHECK(on_cube(p));
  const Mesh lim = s.refine(3, {.limit = true});
  for (const auto& p : lim.positions) CHECK(on_cube(p));
  const Mesh t = s.tessellate(6);
  CHECK(test::closed_and_oriented(t));
  for (const auto& p : t.positions) CHECK(on_cube(p));
  CHECK(test::volume(t) == Approx(8.0).epsilon(1e-12));
}

TEST_CASE("SubdivisionSurface: a semi-sharp crease of sharpness s is sharp for s levels", "[subdiv]") {
  const int sharpness = GENERATE(1, 2, 3);
  SubdivCage semi = test::cube_cage(), sharp = test::cube_cage();
  semi.creases = test::cube_edges(sharpness);
  sharp.creases = test::cube_edges(geom::kInfinitelySharp);
  const SubdivisionSurface a(semi), b(sharp), smooth(test::cube_cage());
  for (int level = 1; level <= sharpness + 1; ++level) {
    const auto pa = a.refine_cage(level).positions, pb = b.refine_cage(level).positions,
               ps = smooth.refine_cage(level).positions;
    REQUIRE(pa.size() == pb.size());
    double diff = 0.0, diff_smooth = 0.0;
    for (std::size_t i = 0; i < pa.size(); ++i) {
      diff = std::max(diff, glm::length(pa[i] - pb[i]));
      diff_smooth = std::max(diff_smooth, glm::length(pa[i] - ps[i]));
    }
    INFO("sharpness " << sharpness << ", level " << level);
    if (level <= sharpness)
      CHECK(diff < 1e-14);
    else
      CHECK(diff > 1e-3);
    CHECK(diff_smooth > 1e-3);
  }
  // Between smooth and sharp: the limit corner (1, 1, 1) moves outward with
  // the sharpness; the projection of the cage agrees with the limit patches.
  const double ca = a.evaluate_limit(1, 1.0, 1.0).position.x;
  CHECK(ca > 0.5);
  CHECK(ca < 1.0);
  CHECK(a.refine(0, {.limit = true}).positions[7].x == Approx(ca).epsilon(1e-12));
  static double previous = 0.0;
  if (sharpness > 1) CHECK(ca > previous);
  previous = ca;
}

TEST_CASE("SubdivisionSurface: a refined cage keeps the limit surface (decayed creases)", "[subdiv]") {
  SubdivCage c = test::cube_cage();
  c.creases = {{0, 1, 2.5}, {1, 3, 1.0}};
  c.corners = {{6, 1.5}};
  const SubdivisionSurface s(c);
  const SubdivCage c1 = s.refine_cage(1);
  CHECK(!c1.creases.empty());
  const SubdivisionSurface s1(c1);
  // The edge numbering of a rebuilt cage differs, so compare as point sets.
  CHECK(same_point_set(s.refine(3).positions, s1.refine(2).positions, 1e-13));
  CHECK(same_point_set(s.refine(1, {.limit = true}).positions, s1.refine(0, {.limit = true}).positions, 1e-12));
}

TEST_CASE("SubdivisionSurface: Loop on an icosahedron converges toward a sphere", "[subdiv]") {
  // Radius spread (max - min) / mean over the vertices and the triangle
  // centroids, i.e. how far the piecewise-linear surface is from a sphere:
  // 0.2356 for the icosahedron itself, 0.0685, 0.0216, 0.0135, 0.0120,
  // 0.0117 for levels 1-5, toward the spread of the limit surface (0.0116; the Loop limit is not exactly round).
  const SubdivisionSurface s(test::icosahedron_cage(), scheme(SubdivScheme::Loop));
  auto surface_spread = [](const Mesh& m) {
    std::vector<vec3> pts = m.positions;
    for (const auto& t : m.triangles) pts.push_back((m.positions[t[0]] + m.positions[t[1]] + m.positions[t[2]]) / 3.0);
    return spread(pts);
  };
  double previous = surface_spread(s.refine(0));
  // Icosahedron: inradius / circumradius q = 0.79465447229176...; 12 vertices
  // at radius 1 and 20 centroids at q give (1 - q) / ((12 + 20 q) / 32).
  const double q = std::sqrt(3.0) * (3.0 + std::sqrt(5.0)) / 12.0 / std::sqrt((5.0 + std::sqrt(5.0)) / 8.0);
  CHECK(previous == Approx((1 - q) / ((12 + 20 * q) / 32)).epsilon(1e-12));
  for (int level = 1; level <= 5; ++level) {
    const Mesh m = s.refine(level);
    CHECK(m.num_triangles() == 20u * (1u << (2 * level)));
    CHECK(test::closed_and_oriented(m));
    const double sp = surface_spread(m);
    INFO("level " << level << " radius spread " << sp);
    CHECK(sp < previous);
    previous = sp;
  }
  const Mesh t = s.tessellate(16);
  CHECK(test::closed_and_oriented(t));
  const double limit_spread = spread(t.positions);
  INFO("limit radius spread " << limit_spread);
  CHECK(limit_spread < previous);
  CHECK(limit_spread < 0.02);
  for (std::size_t i = 0; i < t.num_vertices(); ++i)
    CHECK(glm::dot(t.normals[i], glm::normalize(t.positions[i])) > 0.99);
  // The limit points of the cage vertices are images of each other under the
  // icosahedral group, so they all have the same radius.
  const Mesh l0 = s.refine(0, {.limit = true});
  const auto r0 = radii(l0.positions);
  for (double r : r0) CHECK(r == Approx(r0[0]).epsilon(1e-13));
}

TEST_CASE("SubdivisionSurface: Loop rejects a cage that is not all triangles", "[subdiv]") {
  CHECK_GEOM_ERROR(SubdivisionSurface(test::cube_cage(), scheme(SubdivScheme::Loop)), InvalidTopology,
                   "SubdivisionSurface: the Loop scheme needs a triangle cage (face 0 has 4 vertices)");
}

TEST_CASE("SubdivisionSurface: the (u, v) of native faces and of n-gon sub-faces", "[subdiv]") {
  SECTION("corners of native faces are the limit points of their vertices") {
    for (auto [cage, sch] : {std::pair{test::cube_cage(), SubdivScheme::CatmullClark},
                             std::pair{test::icosahedron_cage(), SubdivScheme::Loop}}) {
      const SubdivisionSurface s(cage, scheme(sch));
      const Mesh l0 = s.refine(0, {.limit = true});
      const std::vector<std::array<double, 2>> uv =
          sch == SubdivScheme::Loop ? std::vector<std::array<double, 2>>{{0, 0}, {1, 0}, {0, 1}}
                                    : std::vector<std::array<double, 2>>{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      std::size_t off = 0;
      for (index_t f = 0; f < s.num_faces(); ++f) {
        CHECK(s.is_native_face(f));
        for (std::size_t k = 0; k < uv.size(); ++k) {
          const auto p = s.evaluate_limit(f, uv[k][0], uv[k][1]).position;
          test::require_near(p, l0.positions[cage.face_indices[off + k]], 1e-12);
        }
        off += uv.size();
      }
    }
  }
  SECTION("bilinear: sub-face k spans corner k, the edge midpoints and the centre") {
    const SubdivCage c = test::mixed_cage();
    const SubdivisionSurface s(c, scheme(SubdivScheme::Bilinear));
    CHECK(!s.is_native_face(0));
    CHECK(!s.is_native_face(1));
    CHECK(s.is_native_face(2));
    std::size_t off = 0;
    for (index_t f = 0; f < s.num_faces(); ++f) {
      const std::size_t n = c.face_sizes[f];
      auto P = [&](std::size_t k) { return c.positions[c.face_indices[off + k % n]]; };
      vec3 centre(0.0);
      for (std::size_t k = 0; k < n; ++k) centre += P(k) / double(n);
      for (double u : {0.0, 0.3, 1.0})
        for (double v : {0.0, 0.6, 1.0}) {
          if (n == 4) {
            const vec3 want = (1 - u) * (1 - v) * P(0) + u * (1 - v) * P(1) + u * v * P(2) + (1 - u) * v * P(3);
            test::require_near(s.evaluate_limit(f, u, v).position, want, 1e-12);
            continue;
          }
          for (std::size_t k = 0; k < n; ++k) {
            const vec3 a = P(k), b = 0.5 * (P(k) + P(k + 1)), d = 0.5 * (P(k + n - 1) + P(k));
            const vec3 want = (1 - u) * (1 - v) * a + u * (1 - v) * b + u * v * centre + (1 - u) * v * d;
            test::require_near(s.evaluate_limit(f, u, v, static_cast<index_t>(k)).position, want, 1e-12);
          }
        }
      off += n;
    }
  }
}

TEST_CASE("SubdivisionSurface: limit at refined vertices equals the limit patches", "[subdiv]") {
  // Level-2 vertices of a quad cage sit at (i/4, j/4) of the base faces, so
  // the projected level-2 mesh and the per-face tessellation with 4 segments
  // sample the same limit points.
  const SubdivCage c = test::cube_cage();
  const SubdivisionSurface s(c);
  const Mesh a = s.refine(2, {.limit = true});
  const Mesh b = s.tessellate(4);
  CHECK(same_point_set(a.positions, b.positions, 1e-12));
  // Batch evaluation agrees with the single-point form, derivatives included.
  std::vector<index_t> faces;
  std::vector<double> us, vs;
  for (int i = 0; i < 300; ++i) {
    faces.push_back(static_cast<index_t>(i % 6));
    us.push_back(test::uniform(0, 1));
    vs.push_back(test::uniform(0, 1));
  }
  std::vector<vec3> p(300), du(300), dv(300), n(300);
  s.evaluate_limit(faces, us, vs, {p, du, dv, n});
  for (std::size_t i = 0; i < 300; ++i) {
    const auto one = s.evaluate_limit(faces[i], us[i], vs[i]);
    CHECK(one.position == p[i]);
    CHECK(one.du == du[i]);
    CHECK(one.dv == dv[i]);
    CHECK(one.normal == n[i]);
    // du is the derivative of the position: central differences.
    const double h = 1e-6, u0 = std::clamp(us[i], h, 1 - h);
    const vec3 fd = (s.evaluate_limit(faces[i], u0 + h, vs[i]).position -
                     s.evaluate_limit(faces[i], u0 - h, vs[i]).position) / (2 * h);
    test::require_near(fd, s.evaluate_limit(faces[i], u0, vs[i]).du, 1e-5);
    CHECK(glm::dot(n[i], p[i]) > 0.0);  // outward
  }
}

TEST_CASE("SubdivisionSurface: limit tessellation is closed and crack-free", "[subdiv]") {
  SECTION("cube") {
    const SubdivisionSurface s(test::cube_cage());
    for (int n : {1, 2, 5}) {
      const Mesh t = s.tessellate(n);
      CHECK(t.num_vertices() == static_cast<std::size_t>(6 * n * n + 2));
      CHECK(t.num_triangles() == static_cast<std::size_t>(12 * n * n));
      CHECK(test::closed_and_oriented(t));
      CHECK(t.has_normals());
      CHECK(test::volume(t) > 0.0);
    }
  }
  SECTION("closed cage with a triangle and a pentagon (Catmull-Clark sub-faces)") {
    // A pentagonal prism: two pentagons and five quads, one quad split into
    // two triangles.
    SubdivCage c;
    for (int z = 0; z < 2; ++z)
      for (int k = 0; k < 5; ++k)
        c.positions.push_back({std::cos(2 * M_PI * k / 5), std::sin(2 * M_PI * k / 5), 1.5 * z});
    c.face_sizes = {5, 5};
    c.face_indices = {4, 3, 2, 1, 0, 5, 6, 7, 8, 9};
    for (index_t k = 0; k < 5; ++k) {
      const index_t a = k, b = (k + 1) % 5, d = b + 5, e = a + 5;
      if (k == 0) {
        c.face_sizes.insert(c.face_sizes.end(), {3, 3});
        c.face_indices.insert(c.face_indices.end(), {a, b, d, a, d, e});
      } else {
        c.face_sizes.push_back(4);
        c.face_indices.insert(c.face_indices.end(), {a, b, d, e});
      }
    }
    const SubdivisionSurface s(c);
    CHECK_GEOM_ERROR((void)s.tessellate(3), InvalidArgument,
                     "SubdivisionSurface: tessellate: per_face must be even when the cage has non-native faces "
                     "(per_face = 3, face 0 has 5 vertices)");
    for (int n : {2, 6}) {
      const Mesh t = s.tessellate(n);
      CHECK(test::closed_and_oriented(t));
      CHECK(test::volume(t) > 0.0);
      // Euler characteristic of a sphere.
      CHECK(static_cast<long>(t.num_vertices()) - static_cast<long>(t.num_triangles()) * 3 / 2 +
                static_cast<long>(t.num_triangles()) ==
            2);
    }
  }
}

TEST_CASE("SubdivisionSurface: open cages, boundaries and holes", "[subdiv]") {
  const SubdivCage c = test::grid_cage(3, [](int, int) { return 0.0; });
  SECTION("edge-and-corner keeps the corners, edge-only rounds them") {
    const SubdivisionSurface corner(c);
    SubdivOptions o;
    o.boundary = BoundaryInterpolation::EdgeOnly;
    const SubdivisionSurface edge(c, o);
    test::require_near(corner.evaluate_limit(0, 0, 0).position, {0, 0, 0}, 1e-12);
    CHECK(glm::length(edge.evaluate_limit(0, 0, 0).position) > 0.1);
  }
  SECTION("boundary None leaves out the boundary faces") {
    SubdivOptions o;
    o.boundary = BoundaryInterpolation::None;
    const SubdivisionSurface s(c, o);
    CHECK_GEOM_ERROR((void)s.evaluate_limit(0, 0.5, 0.5), DomainError,
                     "SubdivisionSurface: evaluate_limit: face 0 (point 0) has no limit surface");
    const Mesh t = s.tessellate(2);
    CHECK(t.num_triangles() == 8);  // the centre face only
  }
  SECTION("holes") {
    SubdivCage h = c;
    h.holes = {4};
    const SubdivisionSurface s(h);
    CHECK(s.refine(1).num_triangles() == 8 * 4 * 2);
    CHECK(s.tessellate(2).num_triangles() == 8 * 8);
    CHECK(s.refine_cage(1).holes.size() == 4);
    // refined_face_count counts the hole's sub-faces too (the refined cage has them).
    CHECK(s.refined_face_count(1) == 9 * 4);
    CHECK(s.refine_cage(1).num_faces() == 9 * 4);
    CHECK_GEOM_ERROR((void)s.evaluate_limit(4, 0.5, 0.5), DomainError, "face 4 (point 0) has no limit surface");
  }
}

TEST_CASE("SubdivisionSurface: face-varying uvs", "[subdiv]") {
  // A 2x2 grid with uvs on a unit square, the left column with a seam.
  SubdivCage c = test::grid_cage(2, [](int, int) { return 0.0; });
  for (const auto& p : c.positions) c.uvs.push_back({p.x / 2.0, p.y / 2.0});
  c.uv_indices = c.face_indices;
  SubdivOptions o;
  o.uv_interpolation = geom::UvInterpolation::All;
  const SubdivisionSurface s(c, o);
  const Mesh m = s.refine(2);
  REQUIRE(m.has_uvs());
  CHECK(m.num_vertices() == 81);
  for (std::size_t i = 0; i < m.num_vertices(); ++i) {
    // linear uvs refined: the uv grid of level 2 is (i/8, j/8)
    CHECK(m.uvs[i].x * 8 == Approx(std::round(m.uvs[i].x * 8)).margin(1e-12));
    CHECK(m.uvs[i].y * 8 == Approx(std::round(m.uvs[i].y * 8)).margin(1e-12));
  }
  // A seam: give the right column its own uv values; vertices there split.
  SubdivCage seam = c;
  const index_t base = static_cast<index_t>(seam.uvs.size());
  for (const auto& p : c.positions) seam.uvs.push_back({p.x / 2.0 + 1.0, p.y / 2.0});
  for (std::size_t f = 0; f < 4; ++f)
    if (f % 2 == 1)
      for (std::size_t k = 0; k < 4; ++k) seam.uv_indices[f * 4 + k] += base;
  const Mesh ms = SubdivisionSurface(seam, o).refine(2);
  CHECK(ms.num_vertices() == 81 + 9);  // the middle column of 9 vertices is doubled
  CHECK(SubdivisionSurface(seam, o).refine(2, {.uvs = false}).num_vertices() == 81);
}

TEST_CASE("SubdivisionSurface: from a triangle mesh", "[subdiv]") {
  Mesh m;
  const SubdivCage ico = test::icosahedron_cage();
  m.positions = ico.positions;
  for (std::size_t f = 0; f < 20; ++f)
    m.triangles.push_back({ico.face_indices[3 * f], ico.face_indices[3 * f + 1], ico.face_indices[3 * f + 2]});
  const SubdivisionSurface s(m, scheme(SubdivScheme::Loop));
  CHECK(s.num_faces() == 20);
  CHECK(s.num_edges() == 30);
  const SubdivisionSurface cc(m);
  CHECK(!cc.is_native_face(0));
  CHECK(cc.refine(1).num_triangles() == 20 * 3 * 2);
}

TEST_CASE("SubdivisionSurface: invalid cages are rejected with a clear message", "[subdiv]") {
  SubdivCage c = test::cube_cage();
  SECTION("no faces") {
    CHECK_GEOM_ERROR(SubdivisionSurface(SubdivCage{}), InvalidArgument,
                     "SubdivisionSurface: the cage must have at least one face (0 faces)");
  }
  SECTION("a face with two vertices") {
    c.face_sizes.push_back(2);
    c.face_indices.insert(c.face_indices.end(), {0, 1});
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: every face needs at least 3 vertices (face_sizes[6] = 2)");
  }
  SECTION("sizes that do not add up") {
    c.face_indices.pop_back();
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: the face sizes must add up to face_indices.size() (sum of face_sizes "
                     "= 24, face_indices.size() = 23)");
  }
  SECTION("index out of range") {
    c.face_indices[5] = 8;
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: face index out of range (face_indices[5] = 8 >= 8 positions)");
  }
  SECTION("NaN") {
    c.positions[3].y = std::nan("");
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: positions must be finite (positions[3] = (1, nan, -1))");
  }
  SECTION("zero-length edge") {
    c.face_indices[1] = 0;
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: a face must not have a zero-length edge (face 0 repeats vertex 0 at "
                     "corners 0 and 1)");
  }
  SECTION("crease not an edge") {
    c.creases = {{0, 1, 2.0}, {0, 7, 1.0}};
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: a crease must be an edge of the cage (creases[1] = (0, 7) is not)");
  }
  SECTION("crease vertex out of range") {
    c.creases = {{0, 9, 2.0}};
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: crease vertex out of range (creases[0] = (0, 9), 8 positions)");
  }
  SECTION("negative or NaN sharpness") {
    c.creases = {{0, 1, -1.0}};
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: creases[0].sharpness must be >= 0 and not NaN (got -1)");
    c.creases.clear();
    c.corners = {{2, std::nan("")}};
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: corners[0].sharpness must be >= 0 and not NaN (got nan)");
  }
  SECTION("corner out of range") {
    c.corners = {{8, 1.0}};
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: corner vertex out of range (corners[0].vertex = 8 >= 8 positions)");
  }
  SECTION("hole out of range") {
    c.holes = {6};
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: hole face out of range (holes[0] = 6 >= 6 faces)");
  }
  SECTION("uvs") {
    c.uvs = {{0, 0}};
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: uvs and uv_indices must be given together (1 uvs, 0 uv_indices)");
    c.uv_indices = {0, 0};
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: uv_indices needs one entry per face corner (uv_indices.size() = 2, "
                     "face_indices.size() = 24)");
    c.uv_indices.assign(24, 0);
    c.uv_indices[7] = 1;
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: uv index out of range (uv_indices[7] = 1 >= 1 uvs)");
    c.uv_indices[7] = 0;
    c.uvs[0].x = INFINITY;
    CHECK_GEOM_ERROR(SubdivisionSurface(c), InvalidArgument,
                     "SubdivisionSurface: uvs must be finite (uvs[0] = (inf, 0))");
  }
  SECTION("isolation level") {
    SubdivOptions o;
    o.isolation_level = 0;
    CHECK_GEOM_ERROR(SubdivisionSurface(c, o), InvalidArgument,
                     "SubdivisionSurface: options.isolation_level must be in [1, 10] (got 0)");
  }
}

TEST_CASE("SubdivisionSurface: out-of-range queries are rejected", "[subdiv]") {
  const SubdivisionSurface s(test::cube_cage());
  CHECK_GEOM_ERROR((void)s.refine(11), DomainError, "SubdivisionSurface: refine: level must be in [0, 10] (got 11)");
  CHECK_GEOM_ERROR((void)s.refine_cage(-1), DomainError,
                   "SubdivisionSurface: refine_cage: level must be in [0, 10] (got -1)");
  CHECK_GEOM_ERROR((void)s.is_native_face(6), DomainError,
                   "SubdivisionSurface: is_native_face: face 6 is out of range (6 faces)");
  CHECK_GEOM_ERROR((void)s.evaluate_limit(6, 0.5, 0.5), DomainError,
                   "SubdivisionSurface: evaluate_limit: face out of range (faces[0] = 6 >= 6 faces)");
  CHECK_GEOM_ERROR((void)s.evaluate_limit(0, 1.5, 0.5), DomainError,
                   "SubdivisionSurface: evaluate_limit: (u, v) must lie in [0, 1]^2 (point 0: u = 1.5, v = 0.5)");
  CHECK_GEOM_ERROR((void)s.evaluate_limit(0, 0.5, 0.5, 1), DomainError,
                   "SubdivisionSurface: evaluate_limit: sub-face corner out of range (point 0: face 0 has 1 "
                   "sub-face, corner = 1)");
  const SubdivisionSurface loop(test::icosahedron_cage(), scheme(SubdivScheme::Loop));
  CHECK_GEOM_ERROR((void)loop.evaluate_limit(0, 0.7, 0.5), DomainError,
                   "SubdivisionSurface: evaluate_limit: on a Loop triangle u + v must be <= 1 (point 0: u = 0.7, "
                   "v = 0.5)");
  std::vector<index_t> f = {0, 1};
  std::vector<double> u = {0.5, 0.5}, v = {0.5};
  std::vector<vec3> p(2);
  CHECK_GEOM_ERROR(s.evaluate_limit(f, u, v, {p}), InvalidArgument,
                   "SubdivisionSurface: evaluate_limit: v must have one entry per point (1 entries, 2 faces)");
  v.push_back(0.5);
  std::vector<vec3> p1(1);
  CHECK_GEOM_ERROR(s.evaluate_limit(f, u, v, {p1}), InvalidArgument,
                   "SubdivisionSurface: evaluate_limit: out.positions must have one entry per point (1 entries, 2 "
                   "faces)");
  CHECK_GEOM_ERROR((void)s.tessellate(0), InvalidArgument,
                   "SubdivisionSurface: tessellate: per_face must be >= 1 (got 0)");
}

#ifdef LIBGEOM_HAS_surface
TEST_CASE("SubdivisionSurface: regular faces export as bicubic B-spline patches", "[subdiv]") {
  auto z = [](int i, int j) { return std::sin(1.3 * i) * std::cos(0.7 * j) + 0.1 * i * j; };
  const SubdivisionSurface s(test::grid_cage(5, z));
  const auto patches = s.regular_patches();
  // faces (i, j) with 1 <= i, j <= 3 have four interior valence-4 vertices
  REQUIRE(patches.size() == 9);
  std::set<index_t> faces;
  for (const auto& p : patches) {
    faces.insert(p.face);
    const index_t i = p.face % 5, j = p.face / 5;
    CHECK((i >= 1 && i <= 3 && j >= 1 && j <= 3));
    CHECK(p.surface.degree_u() == 3);
    CHECK(p.surface.degree_v() == 3);
    CHECK(p.surface.rows() == 4);
    CHECK(p.surface.cols() == 4);
    CHECK(p.surface.domain_u().lo == 0.0);
    CHECK(p.surface.domain_u().hi == 1.0);
    for (double u : test::linspace(0.0, 1.0, 5))
      for (double v : test::linspace(0.0, 1.0, 5)) {
        const LimitSample ls = s.evaluate_limit(p.face, u, v);
        test::require_near(p.surface.evaluate(u, v), ls.position, 1e-12);
        test::require_near(p.surface.normal(u, v), ls.normal, 1e-10);
      }
  }
  CHECK(faces.size() == 9);
  // The cube has no regular face (every face touches a valence-3 vertex);
  // a creased edge or a triangle neighbour removes the faces next to it.
  CHECK(SubdivisionSurface(test::cube_cage()).regular_patches().empty());
  SubdivCage creased = test::grid_cage(5, z);
  creased.creases = {{14, 15, 2.0}};  // vertex (2, 2) - (3, 2), inside
  CHECK(SubdivisionSurface(creased).regular_patches().size() < 9);
  CHECK(SubdivisionSurface(test::icosahedron_cage(), scheme(SubdivScheme::Loop)).regular_patches().empty());
}
#endif

TEST_CASE("SubdivisionSurface: non-manifold and open cages", "[subdiv]") {
  SECTION("three quads on one edge (a fin) are accepted") {
    SubdivCage c;
    c.positions = {{0, 0, 0}, {0, 0, 1}, {1, 0, 0}, {1, 0, 1}, {-1, 0, 0}, {-1, 0, 1}, {0, 1, 0}, {0, 1, 1}};
    c.face_sizes = {4, 4, 4};
    c.face_indices = {0, 2, 3, 1, 1, 5, 4, 0, 0, 6, 7, 1};
    const SubdivisionSurface s(c);
    CHECK(s.num_edges() == 10);
    const Mesh m = s.refine(2);
    CHECK(m.num_triangles() == 3 * 16 * 2);
    for (const auto& p : m.positions) CHECK(std::isfinite(p.x + p.y + p.z));
    const Mesh t = s.tessellate(2);
    CHECK(t.num_triangles() == 3 * 4 * 2);
  }
  SECTION("an open cage with an n-gon and a triangle tessellates without T-junctions") {
    const SubdivisionSurface s(test::mixed_cage());
    const int n = 4;
    const Mesh t = s.tessellate(n);
    // Every edge is used by one triangle (boundary) or two, never more; the
    // boundary of the tessellation has n segments per boundary edge of the cage.
    std::map<std::pair<index_t, index_t>, int> uses;
    for (const auto& tri : t.triangles)
      for (int k = 0; k < 3; ++k) {
        auto a = tri[static_cast<std::size_t>(k)], b = tri[static_cast<std::size_t>((k + 1) % 3)];
        ++uses[{std::min(a, b), std::max(a, b)}];
      }
    int boundary = 0;
    for (const auto& [e, count] : uses) {
      CHECK(count <= 2);
      boundary += count == 1;
    }
    CHECK(boundary == n * 8);  // the cage has 10 edges: 2 interior, 8 on the boundary
  }
}

TEST_CASE("SubdivisionSurface: concurrent first use builds the limit patches once", "[subdiv]") {
  const SubdivisionSurface s(test::cube_cage());
  std::vector<vec3> results(8);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i)
    threads.emplace_back([&, i] { results[static_cast<std::size_t>(i)] = s.evaluate_limit(1, 0.25, 0.75).position; });
  for (auto& t : threads) t.join();
  for (const auto& r : results) CHECK(r == results[0]);
  const SubdivisionSurface copy = s;  // shares the patches
  CHECK(copy.evaluate_limit(1, 0.25, 0.75).position == results[0]);
}
