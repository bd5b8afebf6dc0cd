// Tests of geom::load_cage and of the sample cages in samples/subdiv: every
// refined and limit mesh of a closed sample passes check_mesh.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <geom/mesh/check.hpp>
#include <geom/subdiv/cage_io.hpp>
#include <support/mesh_checks.hpp>
#include <support/test_support.hpp>

using geom::SubdivCage;
using geom::SubdivisionSurface;

namespace {

std::string sample(const std::string& name) {
  return std::string(LIBGEOM_SOURCE_DIR) + "/samples/subdiv/" + name;
}

// A scratch OBJ file with the given text, removed at the end of the scope.
struct TempObj {
  explicit TempObj(const std::string& text) {
    path = (std::filesystem::temp_directory_path() /
            ("libgeom_subdiv_" + std::to_string(reinterpret_cast<std::uintptr_t>(this)) + ".obj"))
               .string();
    std::ofstream(path) << text;
  }
  ~TempObj() { std::remove(path.c_str()); }
  std::string path;
};

const char* kSquare = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

void require_solid(const geom::Mesh& m, int genus) {
  const geom::MeshReport r = test::check_closed_outward(m, true);
  INFO(r.summary());
  CHECK(!r.has_degenerate);
  CHECK(!r.self_intersecting);
  CHECK(r.is_valid_solid());
  CHECK(r.genus == genus);
}

}  // namespace

TEST_CASE("load_cage: the samples refine and tessellate to valid solids", "[subdiv]") {
  struct Case {
    const char* file;
    geom::SubdivScheme scheme;
    std::size_t vertices, faces;
    int genus;
  };
  const Case cases[] = {{"cube.obj", geom::SubdivScheme::CatmullClark, 8, 6, 0},
                        {"creased_cube.obj", geom::SubdivScheme::CatmullClark, 8, 6, 0},
                        {"torus.obj", geom::SubdivScheme::CatmullClark, 32, 32, 1},
                        {"prism.obj", geom::SubdivScheme::CatmullClark, 10, 8, 0},
                        {"icosahedron.obj", geom::SubdivScheme::Loop, 12, 20, 0}};
  for (const Case& c : cases) {
    INFO(c.file);
    geom::SubdivOptions o;
    o.scheme = c.scheme;
    const SubdivisionSurface s(geom::load_cage(sample(c.file)), o);
    CHECK(s.num_vertices() == c.vertices);
    CHECK(s.num_faces() == c.faces);
    for (int level = 1; level <= 3; ++level) {
      require_solid(s.refine(level), c.genus);
      require_solid(s.refine(level, {.limit = true}), c.genus);
    }
    require_solid(s.tessellate(4), c.genus);
  }
}

TEST_CASE("load_cage: OpenSubdiv tags in OBJ", "[subdiv]") {
  const SubdivCage c = geom::load_cage(sample("creased_cube.obj"));
  REQUIRE(c.creases.size() == 8);
  CHECK(c.creases[0].v0 == 4);
  CHECK(c.creases[0].v1 == 5);
  CHECK(c.creases[0].sharpness == 10.0);
  CHECK(c.creases[7].sharpness == 2.0);
  REQUIRE(c.corners.size() == 1);
  CHECK(c.corners[0].vertex == 0);
  CHECK(c.corners[0].sharpness == 3.0);
  // The top edges are infinitely sharp: the limit reaches z = 1 exactly on
  // them and never above (convex hull), while the smooth bottom stays inside.
  const SubdivisionSurface s(c);
  const geom::Mesh t = s.tessellate(8);
  double zmax = -1e300, zmin = 1e300;
  for (const auto& p : t.positions) zmax = std::max(zmax, p.z), zmin = std::min(zmin, p.z);
  CHECK(zmax == Approx(1.0).epsilon(1e-14));
  CHECK(zmax <= 1.0 + 1e-14);
  CHECK(zmin > -1.0);
  SECTION("a chain crease and a hole") {
    TempObj f(std::string(kSquare) + "v 2 0 0\nv 2 1 0\nf 2 5 6 3\nt crease 3/1/0 0 1 4 7.5\nt hole 1/0/0 1\n");
    const SubdivCage h = geom::load_cage(f.path);
    REQUIRE(h.creases.size() == 2);
    CHECK(h.creases[1].v0 == 1);
    CHECK(h.creases[1].v1 == 4);
    CHECK(h.creases[1].sharpness == 7.5);
    CHECK(h.holes == std::vector<geom::index_t>{1});
  }
}

TEST_CASE("load_cage: malformed tags are rejected with file and line", "[subdiv]") {
  {
    TempObj f(std::string(kSquare) + "t crease 2/1/0 0 9 1\n");
    CHECK_GEOM_ERROR((void)geom::load_cage(f.path), Io,
                     "line 6: tag 'crease': vertex 9 is out of range (4 vertices, 0-based)");
  }
  {
    TempObj f(std::string(kSquare) + "t crease 2/1 0 1 1\n");
    CHECK_GEOM_ERROR((void)geom::load_cage(f.path), Io,
                     "line 6: tag 'crease' needs counts ints/floats/strings, got '2/1'");
  }
  {
    TempObj f(std::string(kSquare) + "t crease 2/1/0 0 x 1\n");
    CHECK_GEOM_ERROR((void)geom::load_cage(f.path), Io, "line 6: tag 'crease': expected 2 integers, got 'x'");
  }
  {
    TempObj f(std::string(kSquare) + "t crease 1/1/0 0 1\n");
    CHECK_GEOM_ERROR((void)geom::load_cage(f.path), Io,
                     "line 6: tag 'crease' needs at least 2 vertices and 1 or (vertices - 1) sharpness values (got "
                     "1 and 1)");
  }
  {
    TempObj f(std::string(kSquare) + "t corner 1/0/0 0\n");
    CHECK_GEOM_ERROR((void)geom::load_cage(f.path), Io,
                     "line 6: tag 'corner' needs at least 1 vertex and 1 or (vertices) sharpness values (got 1 and 0)");
  }
  {
    TempObj f(std::string(kSquare) + "t hole 1/0/0 3\n");
    CHECK_GEOM_ERROR((void)geom::load_cage(f.path), Io, "line 6: tag 'hole': face 3 is out of range (1 faces, 0-based)");
  }
  {
    TempObj f(std::string(kSquare) + "t facevaryingpropagatecorners 1/0/0 1\n");
    CHECK_GEOM_ERROR((void)geom::load_cage(f.path), Io,
                     "line 6: unknown tag 'facevaryingpropagatecorners' (known: crease, corner, hole)");
  }
  {
    TempObj f("");
    CHECK_GEOM_ERROR((void)geom::load_cage(f.path), Io, "the file is empty");
  }
  CHECK_THROWS_AS(geom::load_cage(sample("missing.obj")), geom::Error);
}

TEST_CASE("load_cage: uv seams are welded into face-varying uvs", "[subdiv]") {
  // Two quads sharing an edge whose uvs differ across it (a seam).
  TempObj f(
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
      "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 5 0\nvt 6 0\nvt 6 1\nvt 5 1\n"
      "f 1/1 2/2 3/3 4/4\nf 2/5 5/6 6/7 3/8\n");
  const SubdivCage c = geom::load_cage(f.path);
  CHECK(c.num_vertices() == 6);
  CHECK(c.uvs.size() >= 8);
  const SubdivisionSurface s(c);
  CHECK(s.num_edges() == 7);
  const geom::PolygonMesh p = s.refine_polygons(1);
  CHECK(p.num_faces() == 8);
  CHECK(p.num_vertices() == 15 + 3);  // the 3 seam vertices of level 1 are doubled
}
