// Multi-part files: several named meshes in one OBJ / ASCII STL / 3MF /
// glTF / GLB file load back as the union of the parts; bad parts are refused
// and leave the target untouched.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <geom/mesh/check.hpp>
#include <geom/mesh/io.hpp>

#include "mesh_fixtures.hpp"
#include "support/test_support.hpp"

using namespace geom;

namespace {
std::string read_all(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("io: several parts in one file load back as their union", "[mesh]") {
  const auto dir = fixture::temp_dir("parts");
  const Mesh a = fixture::cube(vec3(0.0), vec3(1.0));
  const Mesh b = fixture::cube(vec3(2.0), vec3(3.5));
  Mesh c = fixture::tetrahedron();
  for (auto& q : c.positions) q += vec3(5.0, 0.0, 0.0);  // apart from the cubes
  const MeshPart parts[] = {{"left", &a}, {"right", &b}, {"tet", &c}};
  const double volume = check_mesh(a).volume + check_mesh(b).volume + check_mesh(c).volume;
  for (const char* ext : {"obj", "stl", "3mf", "gltf", "glb"}) {
    INFO(ext);
    const std::string p = (dir / (std::string("parts.") + ext)).string();
    SaveOptions o;
    if (std::string(ext) == "stl") o.format = MeshFormat::StlAscii;
    save_mesh_parts(parts, p, o);
    const Mesh r = load_mesh(p);
    CHECK(r.num_triangles() == a.num_triangles() + b.num_triangles() + c.num_triangles());
    const MeshReport rep = check_mesh(r);
    CHECK(rep.components == 3);
    CHECK(rep.is_valid_solid());
    CHECK(rep.volume == Approx(volume).epsilon(1e-6));
    if (std::string(ext) == "obj" || std::string(ext) == "stl" || std::string(ext) == "gltf") {
      const std::string text = read_all(p);
      for (const char* name : {"left", "right", "tet"}) CHECK(text.find(name) != std::string::npos);
    }
  }
  // OBJ groups number vertices globally: the second group's faces refer past the first's vertices.
  const std::string obj = read_all((dir / "parts.obj").string());
  CHECK(obj.find("o left\n") < obj.find("o right\n"));
  CHECK(obj.find("f 9 ") != std::string::npos);
}

TEST_CASE("io: multi-part errors leave the target untouched", "[mesh]") {
  const auto dir = fixture::temp_dir("parts_err");
  const std::string p = (dir / "keep.obj").string();
  const Mesh a = fixture::cube();
  {
    std::ofstream f(p);
    f << "original";
  }
  Mesh bad = a;
  bad.triangles[0][0] = 999;
  const MeshPart dup[] = {{"a", &a}, {"a", &a}};
  const MeshPart empty_name[] = {{"", &a}};
  const MeshPart null_mesh[] = {{"a", nullptr}};
  const MeshPart invalid[] = {{"a", &a}, {"b", &bad}};
  CHECK_GEOM_ERROR(save_mesh_parts(dup, p), InvalidArgument, "part 1: the name 'a' is used by an earlier part");
  CHECK_GEOM_ERROR(save_mesh_parts(empty_name, p), InvalidArgument, "part 0 has an empty name");
  CHECK_GEOM_ERROR(save_mesh_parts(null_mesh, p), InvalidArgument, "part 0 has no mesh");
  CHECK_THROWS_AS(save_mesh_parts(invalid, p), Error);
  CHECK_GEOM_ERROR(save_mesh_parts(std::span<const MeshPart>(), p), InvalidArgument, "at least one part");
  const MeshPart one[] = {{"a", &a}};
  CHECK_GEOM_ERROR(save_mesh_parts(one, (dir / "x.ply").string()), InvalidArgument,
                   "holds one mesh per file (formats with parts: obj, stl_ascii, 3mf, gltf, glb)");
  CHECK_GEOM_ERROR(save_mesh_parts(one, (dir / "missing" / "x.obj").string()), Io, "");
  CHECK(read_all(p) == "original");
  CHECK(format_has_parts(MeshFormat::ThreeMF));
  CHECK_FALSE(format_has_parts(MeshFormat::StlBinary));
}
