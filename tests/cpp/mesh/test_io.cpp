#include <geom/mesh/io.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/mesh_ops.hpp>

#include <sys/resource.h>

#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "mesh/mesh_fixtures.hpp"
#include "support/test_support.hpp"

using namespace geom;
namespace fs = std::filesystem;

namespace {

// Same triangles corner by corner (the vertex numbering may differ).
void require_same_geometry(const Mesh& a, const Mesh& b, double tol) {
  REQUIRE(a.num_triangles() == b.num_triangles());
  for (std::size_t t = 0; t < a.num_triangles(); ++t)
    for (std::size_t k = 0; k < 3; ++k)
      test::require_near(a.positions[a.triangles[t][k]], b.positions[b.triangles[t][k]], tol);
}

void require_same(const Mesh& a, const Mesh& b, double tol) {
  REQUIRE(a.num_vertices() == b.num_vertices());
  REQUIRE(a.num_triangles() == b.num_triangles());
  for (std::size_t i = 0; i < a.num_vertices(); ++i) test::require_near(a.positions[i], b.positions[i], tol);
  CHECK(a.triangles == b.triangles);
}

std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

Mesh irregular() {
  Mesh m = with_normals(fixture::sphere(1.2345678901234567, 7, 11));
  for (auto& p : m.positions) p += vec3(0.1, -0.2, 1.0 / 3.0);
  for (std::size_t i = 0; i < m.positions.size(); ++i)
    m.uvs.emplace_back(static_cast<double>(i) / 7.0, 1.0 / (1.0 + static_cast<double>(i)));
  return m;
}

}  // namespace

TEST_CASE("io: format names and extensions", "[mesh]") {
  CHECK(mesh_format_from_path("a/b.STL") == MeshFormat::StlBinary);
  CHECK(mesh_format_from_path("x.ply") == MeshFormat::PlyBinary);
  CHECK(mesh_format_from_path("x.glb") == MeshFormat::Glb);
  CHECK(mesh_format_from_string("PLY_BE") == MeshFormat::PlyBinaryBigEndian);
  CHECK(to_string(MeshFormat::StlAscii) == "stl_ascii");
  for (auto f : {MeshFormat::StlBinary, MeshFormat::StlAscii, MeshFormat::Obj, MeshFormat::PlyAscii,
                 MeshFormat::PlyBinary, MeshFormat::PlyBinaryBigEndian, MeshFormat::Off,
                 MeshFormat::ThreeMF, MeshFormat::Gltf, MeshFormat::Glb})
    CHECK(mesh_format_from_string(to_string(f)) == f);
  CHECK_GEOM_ERROR(mesh_format_from_path("x.dae"), InvalidArgument, "from its extension '.dae'");
  CHECK_GEOM_ERROR(mesh_format_from_string("vrml"), InvalidArgument, "unknown name 'vrml' (known: auto, stl,");
}

TEST_CASE("io: exact round trips of text and double formats", "[mesh]") {
  const auto dir = fixture::temp_dir("roundtrip");
  const Mesh m = irregular();
  for (const char* name : {"ply", "ply_ascii", "ply_be", "obj"}) {
    INFO(name);
    const std::string p = (dir / (std::string("m_") + name + (name[0] == 'o' ? ".obj" : ".ply"))).string();
    save_mesh(m, p, mesh_format_from_string(name));
    const Mesh r = load_mesh(p);
    require_same(m, r, 0.0);
    REQUIRE(r.normals.size() == m.normals.size());
    for (std::size_t i = 0; i < m.normals.size(); ++i) CHECK(r.normals[i] == m.normals[i]);
    REQUIRE(r.uvs.size() == m.uvs.size());
    for (std::size_t i = 0; i < m.uvs.size(); ++i) CHECK(r.uvs[i] == m.uvs[i]);
  }
  const std::string off = (dir / "m.off").string();
  save_mesh(m, off);
  require_same(m, load_mesh(off), 0.0);
  const std::string stl = (dir / "m.stl").string();
  save_mesh(m, stl, MeshFormat::StlAscii);
  const Mesh s = load_mesh(stl);
  CHECK(s.num_vertices() == m.num_vertices());
  require_same_geometry(m, s, 0.0);  // 17 digits, welded back to the same vertices
  CHECK(slurp(stl).rfind("solid libgeom\n", 0) == 0);
}

TEST_CASE("io: binary STL round trip is single precision and welds", "[mesh]") {
  const auto dir = fixture::temp_dir("stlbin");
  const Mesh m = fixture::torus(2, 0.5, 16, 8);
  const std::string p = (dir / "t.stl").string();
  save_mesh(m, p);
  const std::string bytes = slurp(p);
  CHECK(bytes.size() == 84 + 50 * m.num_triangles());
  CHECK(bytes.compare(0, 5, "solid") != 0);
  const Mesh r = load_mesh(p);
  CHECK(r.num_vertices() == m.num_vertices());
  require_same_geometry(m, r, 1e-6);
  CHECK(check_mesh(r).is_valid_solid());
  LoadOptions raw;
  raw.weld_stl = false;
  CHECK(load_mesh(p, raw).num_vertices() == 3 * m.num_triangles());
}

TEST_CASE("io: polygon OBJ keeps faces and numbering", "[mesh]") {
  const auto dir = fixture::temp_dir("objpoly");
  const std::string p = fixture::write_file(dir / "cage.obj",
      "# a cube cage\nmtllib x.mtl\no cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "v 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\ng faces\nusemtl m\ns 1\n"
      "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf -7 -6 -2 -3\nf 3 4 8 7\nf 4 1 5 8\n");
  const PolygonMesh pm = load_obj_polygons(p);
  CHECK(pm.num_vertices() == 8);
  CHECK(pm.face_sizes == std::vector<index_t>(6, 4));
  CHECK(std::vector<index_t>(pm.face_indices.begin() + 12, pm.face_indices.begin() + 16) ==
        std::vector<index_t>{1, 2, 6, 5});
  const Mesh tri = load_mesh(p);
  CHECK(tri.num_triangles() == 12);
  CHECK(check_mesh(tri).is_valid_solid());
  CHECK(signed_volume(tri) == Approx(1.0));
  // Per-corner uvs that disagree split a vertex; agreeing ones do not.
  const std::string q = fixture::write_file(dir / "uv.obj",
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 0.5 0.5\nvn 0 0 1\n"
      "f 1/1/1 2/2/1 3/3/1\nf 2/2/1 4/4/1 3/5/1\n");
  const PolygonMesh u = load_obj_polygons(q);
  CHECK(u.num_vertices() == 5);
  CHECK(u.face_indices == std::vector<index_t>{0, 1, 2, 1, 3, 4});
  CHECK(u.uvs[4] == vec2(0.5, 0.5));
  CHECK(u.normals[3] == vec3(0, 0, 1));
  // A non-convex polygon is triangulated inside its outline.
  const std::string l = fixture::write_file(dir / "l.obj",
      "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4 5 6\n");
  const Mesh lm = load_mesh(l);
  CHECK(lm.num_triangles() == 4);
  CHECK(surface_area(lm) == Approx(3.0));
  for (const auto& t : lm.triangles)
    CHECK(glm::cross(lm.positions[t[1]] - lm.positions[t[0]], lm.positions[t[2]] - lm.positions[t[0]]).z > 0);
  // Round trip of a polygon mesh.
  save_polygons(pm, (dir / "back.obj").string());
  const PolygonMesh back = load_obj_polygons((dir / "back.obj").string());
  CHECK(back.face_indices == pm.face_indices);
  save_polygons(pm, (dir / "back.off").string());
  CHECK(load_polygons((dir / "back.off").string()).face_sizes == pm.face_sizes);
  save_polygons(pm, (dir / "back.ply").string());
  CHECK(load_polygons((dir / "back.ply").string()).face_indices == pm.face_indices);
}

TEST_CASE("io: OFF variants with comments and without the edge count", "[mesh]") {
  const auto dir = fixture::temp_dir("off");
  const std::string a = fixture::write_file(dir / "a.off",
      "OFF # header comment\n# a comment line\n\n4 4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
      "3 0 2 1\n3 0 1 3 255 0 0\n3 0 3 2\n3 1 2 3\n");
  const Mesh m = load_mesh(a);
  CHECK(m.num_triangles() == 4);
  CHECK(signed_volume(m) == Approx(1.0 / 6.0));
  const std::string b = fixture::write_file(dir / "b.off",
      "COFF 3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n0 1 0 0 0 255 255\n3 0 1 2\n");
  CHECK(load_mesh(b).num_triangles() == 1);
  const std::string c = fixture::write_file(dir / "c.off",
      "NOFF\n3 1 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n");
  const Mesh cn = load_mesh(c);
  CHECK(cn.normals.size() == 3);
  CHECK(cn.normals[2] == vec3(0, 0, 1));
}

TEST_CASE("io: PLY with extra elements and properties", "[mesh]") {
  const auto dir = fixture::temp_dir("plyextra");
  const std::string p = fixture::write_file(dir / "x.ply",
      "ply\nformat ascii 1.0\ncomment made by hand\nobj_info test\nelement vertex 3\n"
      "property float x\nproperty float y\nproperty float z\nproperty uchar red\n"
      "property list uchar int junk\nelement face 1\nproperty uchar flags\n"
      "property list uchar uint vertex_indices\nproperty float quality\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n"
      "0 0 0 255 2 7 8\n1 0 0 0 0\n0 1 0 1 1 5\n9 3 0 1 2 0.5\n0 1\n");
  const Mesh m = load_mesh(p);
  CHECK(m.num_vertices() == 3);
  REQUIRE(m.num_triangles() == 1);
  CHECK(m.triangles[0] == Mesh::Triangle{0, 1, 2});
  // Binary big endian written by hand: float xyz, int list.
  std::string be = "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
                   "property float y\nproperty float z\nelement face 1\n"
                   "property list uchar int vertex_indices\nend_header\n";
  const auto put_be = [&](auto v) {
    unsigned char b[sizeof v];
    std::memcpy(b, &v, sizeof v);
    for (std::size_t i = sizeof v; i-- > 0;) be.push_back(static_cast<char>(b[i]));
  };
  const float xyz[9] = {0, 0, 0, 2, 0, 0, 0, 2, 0};
  for (float f : xyz) put_be(f);
  be.push_back(3);
  for (std::int32_t i : {0, 1, 2}) put_be(i);
  const Mesh b = load_mesh(fixture::write_file(dir / "be.ply", be));
  CHECK(b.positions[1] == vec3(2, 0, 0));
  CHECK(surface_area(b) == Approx(2.0));
}

TEST_CASE("io: real-world STL files from numpy-stl", "[mesh]") {
  // Cube: ASCII with a space before 'solid'; binary with header ' solid'.
  const Mesh ac = load_mesh(test::shared_data("meshes/stl_ascii/Cube.stl"));
  const Mesh bc = load_mesh(test::shared_data("meshes/stl_binary/Cube.stl"));
  CHECK(ac.num_triangles() == 12);
  CHECK(bc.num_triangles() == 12);
  CHECK(ac.num_vertices() == 8);
  CHECK(bounds(ac) == bounds(bc));
  CHECK(std::fabs(signed_volume(ac)) == Approx(8.0));
  CHECK(check_mesh(ac).closed);
  const Mesh inv = load_mesh(test::shared_data("meshes/stl_binary/CubeInvalidUnicode.stl"));
  CHECK(inv.positions == bc.positions);
  // HalfDonut binary: one byte after the last triangle.
  const Mesh hd = load_mesh(test::shared_data("meshes/stl_binary/HalfDonut.stl"));
  CHECK(hd.num_triangles() == 288);
  const Mesh hda = load_mesh(test::shared_data("meshes/stl_ascii/HalfDonut.stl"));
  CHECK(hda.num_triangles() == hd.num_triangles());
  CHECK(surface_area(hda) == Approx(surface_area(hd)).epsilon(1e-5));
  // Star with an empty header; the same star with a normal one.
  const Mesh s1 = load_mesh(test::shared_data("meshes/stl_binary/Star.stl"));
  const Mesh s2 = load_mesh(test::shared_data("meshes/stl_binary/StarWithEmptyHeader.stl"));
  CHECK(s1.positions == s2.positions);
  CHECK(s1.triangles == s2.triangles);
  CHECK(s1.num_triangles() == 68);
  const Mesh sa = load_mesh(test::shared_data("meshes/stl_ascii/Star.stl"));
  CHECK(sa.num_triangles() == s1.num_triangles());
  // Moon: a non-ASCII solid name.
  const Mesh mc = load_mesh(test::shared_data("meshes/stl_ascii/Moon_Chinese.stl"));
  const Mesh ma = load_mesh(test::shared_data("meshes/stl_ascii/Moon.stl"));
  CHECK(mc.positions == ma.positions);
  CHECK(mc.num_triangles() == 116);
  // rear_case: a larger binary part.
  const Mesh rc = load_mesh(test::shared_data("meshes/stl_binary/rear_case.stl"));
  CHECK(rc.num_triangles() == 18808);
  const MeshReport r = check_mesh(rc, CheckOptions{false, 0.0, 10});
  CHECK(r.num_triangles == 18808);
  CHECK(r.area > 0);
}

TEST_CASE("io: malformed files give errors with file and position", "[mesh]") {
  const auto dir = fixture::temp_dir("malformed");
  const auto f = [&](const char* name, const std::string& bytes) {
    return fixture::write_file(dir / name, bytes);
  };
  CHECK_GEOM_ERROR((void)load_mesh((dir / "missing.stl").string()), Io, "missing.stl: cannot open");
  CHECK_GEOM_ERROR((void)load_mesh(f("empty.stl", "")), Io, "empty.stl: the file is empty");
  CHECK_GEOM_ERROR((void)load_mesh(f("empty.obj", "")), Io, "the file is empty");
  // STL binary truncated: header says 12 triangles.
  std::string bin(84, '\0');
  bin[80] = 12;
  bin += std::string(50 * 11, '\0');
  CHECK_GEOM_ERROR((void)load_mesh(f("trunc.stl", bin)), Io,
                   "trunc.stl: byte 634: truncated binary STL: the header announces 12 triangles (684 bytes), the file has 634 bytes");
  CHECK_GEOM_ERROR((void)load_mesh(f("short.stl", "abc")), Io, "byte 3: truncated binary STL");
  // NaN coordinate in binary STL at the first vertex of triangle 0.
  std::string nan(84 + 50, '\0');
  nan[80] = 1;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&nan[84 + 12 + 4], &q, 4);
  CHECK_GEOM_ERROR((void)load_mesh(f("nan.stl", nan)), Io, "byte 100: coordinate 1 of corner 0 of triangle 0 is not finite");
  // ASCII STL.
  CHECK_GEOM_ERROR((void)load_mesh(f("a1.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0\n")), Io,
                   "a1.stl: line 5: vertex needs 3 coordinates, got 2");
  CHECK_GEOM_ERROR((void)load_mesh(f("a2.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 nan\n")), Io,
                   "line 5: coordinate 'nan' is not finite");
  CHECK_GEOM_ERROR((void)load_mesh(f("a3.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n")), Io,
                   "a3.stl: line 4: unexpected end of file inside the facet that starts at line 2");
  CHECK_GEOM_ERROR((void)load_mesh(f("a4.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n")), Io,
                   "line 6: a facet needs 3 vertices, got 2");
  CHECK_GEOM_ERROR((void)load_mesh(f("a5.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 x\n")), Io,
                   "line 5: expected a number, got 'x'");
  // OBJ.
  CHECK_GEOM_ERROR((void)load_mesh(f("o1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")), Io,
                   "OBJ reader: " + (dir / "o1.obj").string() + ": line 4: vertex index 4 out of range (3 vertices defined so far)");
  CHECK_GEOM_ERROR((void)load_mesh(f("o2.obj", "v 0 0\n")), Io, "line 1: 'v' needs at least 3 numbers, got 2");
  CHECK_GEOM_ERROR((void)load_mesh(f("o3.obj", "v 0 0 inf\n")), Io, "line 1: v coordinate 'inf' is not finite");
  CHECK_GEOM_ERROR((void)load_mesh(f("o4.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n")), Io, "line 3: a face needs at least 3 vertices, got 2");
  CHECK_GEOM_ERROR((void)load_mesh(f("o5.obj", "v 0 0 0\nbogus 1\n")), Io, "line 2: unknown statement 'bogus'");
  CHECK_GEOM_ERROR((void)load_mesh(f("o6.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n")), Io, "line 4: expected an integer vertex index, got 'x'");
  CHECK_GEOM_ERROR((void)load_mesh(f("o7.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 3/1\n")), Io, "texture coordinate index 1 out of range (0");
  // PLY.
  const std::string hdr = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  CHECK_GEOM_ERROR((void)load_mesh(f("p1.ply", hdr + "0 0 0\n1 0 0\n")), Io, "line 12: unexpected end of file: element 'vertex' announces 3 entries, found 2");
  CHECK_GEOM_ERROR((void)load_mesh(f("p2.ply", hdr + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n")), Io, "line 13: face 0 has vertex index 3 out of range (3 vertices)");
  CHECK_GEOM_ERROR((void)load_mesh(f("p3.ply", hdr + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n")), Io, "line 11: vertex 1 has a coordinate that is not finite");
  CHECK_GEOM_ERROR((void)load_mesh(f("p4.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n")), Io, "the header has no 'end_header'");
  CHECK_GEOM_ERROR((void)load_mesh(f("p5.ply", "plyx\n")), Io, "line 1: expected 'ply' as the first line, got 'plyx'");
  CHECK_GEOM_ERROR((void)load_mesh(f("p6.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nend_header\n")), Io, "line 3: the vertex element lacks an x, y or z property");
  CHECK_GEOM_ERROR((void)load_mesh(f("p7.ply", hdr + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n")), Io, "face 0 has 2 vertices (at least 3 needed)");
  CHECK_GEOM_ERROR((void)load_mesh(f("p8.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n" + std::string(20, '\0'))), Io,
                   "byte 127: unexpected end of file: element 'vertex' announces 3 entries of 12 bytes, the file holds 1");
  CHECK_GEOM_ERROR((void)load_mesh(f("p9.ply", "ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n")), Io,
                   "line 2: too many vertices for 32-bit indices (99999999999)");
  CHECK_GEOM_ERROR((void)load_mesh(f("p10.ply", "ply\nformat ascii 1.0\nelement vertex 999999\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n")), Io,
                   "the header announces 999999 vertices, more than the file can hold");
  // OFF.
  CHECK_GEOM_ERROR((void)load_mesh(f("f1.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n")), Io, "line 5: unexpected end of file: 3 vertices announced, 2 found");
  CHECK_GEOM_ERROR((void)load_mesh(f("f2.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n")), Io, "line 6: vertex index 5 out of range (3 vertices)");
  CHECK_GEOM_ERROR((void)load_mesh(f("f3.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n")), Io, "line 6: face 0 announces 4 vertices, has 3");
  CHECK_GEOM_ERROR((void)load_mesh(f("f4.off", "OFX\n")), Io, "line 1: expected an 'OFF' header, got 'OFX'");
  CHECK_GEOM_ERROR((void)load_mesh(f("f5.off", "OFF\nthree 1 0\n")), Io, "line 2: expected counts '<vertices> <faces> [<edges>]'");
  CHECK_GEOM_ERROR((void)load_mesh(f("f6.off", "OFF\n1 0 0\n0 nan 0\n")), Io, "line 3: a coordinate 'nan' is not finite");
}

TEST_CASE("io: writers validate and never leave partial files", "[mesh]") {
  const auto dir = fixture::temp_dir("atomic");
  Mesh bad = fixture::cube();
  bad.positions[0].x = std::nan("");
  const std::string p = (dir / "bad.stl").string();
  CHECK_GEOM_ERROR(save_mesh(bad, p), InvalidArgument, "Mesh: positions must be finite (positions[0] is not)");
  CHECK_FALSE(fs::exists(p));
  CHECK_GEOM_ERROR(save_mesh(fixture::cube(), (dir / "no/such/dir/x.stl").string()), Io, "cannot create a file in its folder");
  CHECK_GEOM_ERROR(save_mesh(fixture::cube(), (dir / "x.dae").string()), InvalidArgument, "'.dae'");
  // A write that fails mid-way (file size limit): the old file stays intact
  // and no temporary file is left behind.
  const std::string target = (dir / "big.obj").string();
  save_mesh(fixture::cube(), target);
  const std::string before = slurp(target);
  const Mesh big = fixture::sphere(1, 200, 400);
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  rlimit small = old;
  small.rlim_cur = 100000;
  setrlimit(RLIMIT_FSIZE, &small);
  bool threw = false;
  try {
    save_mesh(big, target);
  } catch (const Error& e) {
    threw = e.code() == ErrorCode::Io && std::string(e.what()).find("write failed") != std::string::npos;
  }
  setrlimit(RLIMIT_FSIZE, &old);
  CHECK(threw);
  CHECK(slurp(target) == before);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++files;
  }
  CHECK(files == 1);
}

TEST_CASE("io: 3MF and glTF/GLB round trips (single precision)", "[mesh]") {
  const auto dir = fixture::temp_dir("3mfgltf");
  const Mesh m = irregular();
  for (const char* name : {"m.3mf", "m.gltf", "m.glb"}) {
    INFO(name);
    const std::string p = (dir / name).string();
    save_mesh(m, p);
    const Mesh r = load_mesh(p);
    CHECK(r.num_vertices() == m.num_vertices());
    // lib3mf writes about 7 significant digits; glTF stores float32.
    require_same_geometry(m, r, name[2] == '3' ? 1e-5 : 1e-6);
    CHECK(r.triangles == m.triangles);
    if (name[2] == 'g') {
      REQUIRE(r.normals.size() == m.normals.size());
      test::require_near(r.normals[3], m.normals[3], 1e-6);
      REQUIRE(r.uvs.size() == m.uvs.size());
      CHECK(r.uvs[5].x == Approx(m.uvs[5].x));
    }
  }
  CHECK(slurp((dir / "m.glb").string()).compare(0, 4, "glTF") == 0);
  CHECK(slurp((dir / "m.gltf").string()).find("data:application/octet-stream;base64") != std::string::npos);
  // Closed meshes stay closed through 3MF.
  const std::string c = (dir / "c.3mf").string();
  save_mesh(fixture::torus(2, 0.5, 12, 6), c);
  CHECK(check_mesh(load_mesh(c)).is_valid_solid());
}

TEST_CASE("io: malformed 3MF and glTF files", "[mesh]") {
  const auto dir = fixture::temp_dir("bad3mf");
  const auto f = [&](const char* name, const std::string& bytes) {
    return fixture::write_file(dir / name, bytes);
  };
  CHECK_GEOM_ERROR((void)load_mesh(f("x.3mf", "PK\x03\x04 not really a zip")), Io, "x.3mf: malformed 3MF");
  CHECK_GEOM_ERROR((void)load_mesh(f("x.gltf", "{\"asset\": ")), Io, "x.gltf: malformed glTF");
  CHECK_GEOM_ERROR((void)load_mesh(f("x.glb", "glTF\x02\0\0\0")), Io, "x.glb: malformed GLB");
  // Truncate a valid GLB.
  const std::string good = (dir / "good.glb").string();
  save_mesh(fixture::cube(), good);
  const std::string bytes = slurp(good);
  CHECK_GEOM_ERROR((void)load_mesh(f("cut.glb", bytes.substr(0, bytes.size() / 2))), Io, "cut.glb: malformed GLB");
  // An index out of range in an otherwise valid glTF.
  const std::string gl = (dir / "good.gltf").string();
  save_mesh(fixture::cube(), gl);
  std::string text = slurp(gl);
  const std::size_t at = text.find("\"count\": 36");
  REQUIRE(at != std::string::npos);
  text.replace(at, 11, "\"count\": 99");
  CHECK_GEOM_ERROR((void)load_mesh(f("count.gltf", text)), Io, "count.gltf: accessor");
}

TEST_CASE("io: truncated and corrupted files fail cleanly in every reader", "[mesh]") {
  const auto dir = fixture::temp_dir("fuzz");
  const Mesh m = with_normals(fixture::cube());
  std::mt19937 rng(12345);
  for (const char* name : {"c.stl", "a.stl", "c.obj", "c.ply", "a.ply", "b.ply", "c.off", "c.glb", "c.gltf", "c.3mf"}) {
    INFO(name);
    const std::string src = (dir / (std::string("src_") + name)).string();
    MeshFormat f = mesh_format_from_path(src);
    if (name[0] == 'a') f = f == MeshFormat::StlBinary ? MeshFormat::StlAscii : MeshFormat::PlyAscii;
    if (name[0] == 'b') f = MeshFormat::PlyBinaryBigEndian;
    save_mesh(m, src, f);
    const std::string bytes = slurp(src);
    const std::size_t step = std::max<std::size_t>(1, bytes.size() / 97);
    std::size_t errors = 0, loads = 0;
    int serial = 0;
    const auto attempt = [&](const std::string& content) {
      // A fresh name each time: rewriting a file in place makes ext4 flush it.
      const std::string dst = (dir / (std::to_string(serial++) + "_" + name)).string();
      fixture::write_file(dst, content);
      struct Remove {
        std::string p;
        ~Remove() { std::remove(p.c_str()); }
      } remove_after{dst};
      try {
        const Mesh r = load_mesh(dst);
        r.validate();  // whatever loads is a valid mesh
        ++loads;
      } catch (const Error& e) {
        CHECK((e.code() == ErrorCode::Io || e.code() == ErrorCode::Unsupported));
        ++errors;
      }
    };
    for (std::size_t cut = 0; cut < bytes.size(); cut += step) attempt(bytes.substr(0, cut));
    for (int k = 0; k < 60; ++k) {
      std::string c = bytes;
      for (int j = 0; j < 3; ++j) c[rng() % c.size()] = static_cast<char>(rng() & 0xff);
      attempt(c);
    }
    CHECK(errors > 0);
    CHECK(loads + errors == 60 + (bytes.size() + step - 1) / step);
  }
}

TEST_CASE("io: files without a known extension are recognised by content", "[mesh]") {
  const auto dir = fixture::temp_dir("sniff");
  const Mesh m = fixture::cube();
  for (const char* name : {"stl", "stl_ascii", "obj", "ply", "ply_ascii", "off", "3mf", "gltf", "glb"}) {
    INFO(name);
    const std::string p = (dir / (std::string("mesh_") + name + ".dat")).string();
    save_mesh(m, p, mesh_format_from_string(name));
    const Mesh r = load_mesh(p);
    CHECK(r.num_triangles() == 12);
    CHECK(signed_volume(r) == Approx(1.0).epsilon(1e-6));
  }
  CHECK_GEOM_ERROR((void)load_mesh(fixture::write_file(dir / "junk.dat", "hello world\n")), Io,
                   "junk.dat: unknown format: the extension is not one of .stl");
}
