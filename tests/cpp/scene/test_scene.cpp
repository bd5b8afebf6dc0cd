// Tests of geom::Scene: every node kind against the library builders, the
// located error messages of the issue's bad inputs, DAG sharing, save/load
// round trips, the sample scenes (meshed coarse: closed, manifold, oriented,
// volume against an independent integration), and random corruptions of
// valid documents that must throw geom::Error and never crash.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <geom/implicit/query.hpp>
#include <geom/mesh/check.hpp>
#include <geom/scene/scene.hpp>
#include <geom/surface/tessellate.hpp>

#include "support/test_support.hpp"

using namespace geom;
namespace fs = std::filesystem;

namespace {

std::string sample(const std::string& name) {
  return std::string(LIBGEOM_SOURCE_DIR) + "/samples/scenes/" + name;
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A one-object document around a solid node.
std::string doc(const std::string& solid, const std::string& extra = "") {
  return "{\"libgeom\": 1, " + extra + "\"objects\": [{\"name\": \"a\", \"solid\": " + solid + "}]}";
}

Solid load_solid(const std::string& solid, const std::string& extra = "") {
  return *Scene::parse(doc(solid, extra)).objects().at(0).solid;
}

void require_same_field(const Solid& a, const Solid& b, double tol = 0.0) {
  for (int i = 0; i < 200; ++i) {
    const vec3 p = test::uniform3(-4.0, 4.0);
    const double fa = a.field().evaluate(p), fb = b.field().evaluate(p);
    INFO("at " << p.x << ", " << p.y << ", " << p.z);
    if (tol == 0.0)
      REQUIRE(fa == fb);
    else
      REQUIRE(fa == Approx(fb).margin(tol));
  }
}

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("libgeom-scene-test-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("Scene: the issue's example loads and meshes to the right volume", "[scene]") {
  const Scene s = Scene::parse(R"({
  "libgeom": 1,
  "units": "mm",
  "objects": [
    {"name": "bracket",
     "solid": {"difference": [
        {"box": {"size": [40, 20, 10]}},
        {"translate": [10, 0, 0], "solid": {"cylinder": {"radius": 4, "height": 12}}}]},
     "mesh": {"cell": 0.5}}
  ]
})");
  REQUIRE(s.objects().size() == 1);
  const SceneObject& o = s.object("bracket");
  CHECK(o.kind == SceneObjectKind::Solid);
  CHECK(s.units() == "mm");
  CHECK(o.mesh.cell == 0.5);
  CHECK(o.solid->field().evaluate({0, 0, 0}) < 0.0);
  CHECK(o.solid->field().evaluate({10, 0, 0}) > 0.0);
  const Mesh m = mesh_object(o);
  const MeshReport r = check_mesh(m, {.self_intersections = false});
  CHECK(r.closed);
  CHECK(r.edge_manifold);
  CHECK(r.genus == 1);
  const double exact = 40.0 * 20.0 * 10.0 - 3.141592653589793 * 16.0 * 10.0;
  CHECK(r.volume == Approx(exact).epsilon(2e-3));
  CHECK_GEOM_ERROR((void)s.object("nope"), InvalidArgument, "no object named \"nope\" (objects: bracket)");
}

TEST_CASE("Scene: every primitive equals its library builder", "[scene]") {
  const double d = 3.141592653589793 / 180.0;
  require_same_field(load_solid(R"({"sphere": {"radius": 1.5, "center": [1, 0, 0]}})"), sphere(1.5, vec3(1, 0, 0)));
  require_same_field(load_solid(R"({"box": {"size": [1, 2, 3], "center": [0, 1, 0]}})"), box(vec3(1, 2, 3), vec3(0, 1, 0)));
  require_same_field(load_solid(R"({"rounded_box": {"size": [2, 2, 3], "radius": 0.5}})"), rounded_box(vec3(2, 2, 3), 0.5));
  require_same_field(load_solid(R"({"cylinder": {"radius": 1, "height": 2}})"), cylinder(1.0, 2.0));
  require_same_field(load_solid(R"({"cylinder": {"radius": 1}})"), cylinder(1.0));
  require_same_field(load_solid(R"({"cone": {"radius": 1, "height": 2}})"), cone(1.0, 2.0));
  require_same_field(load_solid(R"({"cone": {"half_angle": 30}})"), cone(30.0 * d));
  require_same_field(load_solid(R"({"capsule": {"a": [0, 0, 0], "b": [1, 1, 0], "radius": 0.5}})"),
                     capsule(vec3(0), vec3(1, 1, 0), 0.5));
  require_same_field(load_solid(R"({"torus": {"major_radius": 2, "minor_radius": 0.5}})"), torus(2.0, 0.5));
  require_same_field(load_solid(R"({"ellipsoid": {"radii": [1, 2, 3]}})"), ellipsoid(vec3(1, 2, 3)));
  require_same_field(load_solid(R"({"ellipsoid": {"radii": [1, 2, 3], "distance": true}})"),
                     ellipsoid_distance(vec3(1, 2, 3)));
  require_same_field(load_solid(R"({"half_space": {"normal": [0, 0, 1], "d": -1}})"), half_space(vec3(0, 0, 1), -1.0));
  mat3 q(0.0);
  q[0][0] = 1.0;
  q[1][1] = 2.0;
  q[2][2] = 3.0;
  q[1][0] = 0.5;  // column 1, row 0: the JSON row 0 is [1, 0.5, 0]
  require_same_field(load_solid(R"({"quadric": {"matrix": [[1, 0.5, 0], [0, 2, 0], [0, 0, 3]], "b": [0, 1, 0], "d": -1}})"),
                     quadric(q, vec3(0, 1, 0), -1.0));
  require_same_field(load_solid(R"({"superellipsoid": {"radii": [1, 2, 1], "exponent": 4}})"),
                     superellipsoid(vec3(1, 2, 1), 4.0));
  require_same_field(load_solid(R"({"superquadric": {"radii": [1, 2, 1], "e1": 0.5, "e2": 1.5}})"),
                     superquadric(vec3(1, 2, 1), 0.5, 1.5));
  require_same_field(load_solid(R"({"gyroid": {"period": 2, "thickness": 0.3}})"), gyroid(2.0, 0.3));
  require_same_field(load_solid(R"({"tpms": {"kind": "schwarz_p", "period": 2}})"), tpms(Tpms::SchwarzP, 2.0, 0.0));
  require_same_field(load_solid(R"({"tpms": {"kind": "diamond", "period": 3, "thickness": 0.1}})"),
                     tpms(Tpms::Diamond, 3.0, 0.1));
  const std::vector<Skeleton> sk = {Skeleton::point(vec3(0), 1.0), Skeleton::segment(vec3(0), vec3(1, 0, 0), 0.8, 0.5),
                                    Skeleton::triangle(vec3(0), vec3(1, 0, 0), vec3(0, 1, 0), 0.7, -0.2)};
  require_same_field(load_solid(R"({"blobby": {"skeletons": [
      {"point": [0, 0, 0], "radius": 1},
      {"segment": [[0, 0, 0], [1, 0, 0]], "radius": 0.8, "weight": 0.5},
      {"triangle": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "radius": 0.7, "weight": -0.2}],
      "falloff": "blinn", "iso": 0.4, "blobbiness": 2}})"),
                     blobby(sk, Falloff::Blinn, 0.4, 2.0));
  require_same_field(load_solid(R"({"expression": "x^2 + y^2 + z^2 - 1"})"),
                     Solid(square(x()) + square(y()) + square(z()) - 1.0), 1e-12);
  require_same_field(load_solid(R"({"expression": {"text": "sqrt(x*x + y*y) - 1", "bounds": [-1, -1, -1, 1, 1, 1]}})"),
                     Solid(sqrt(x() * x() + y() * y()) - 1.0), 1e-12);
  CHECK(load_solid(R"({"expression": {"text": "x", "bounds": [-1, -2, -3, 1, 2, 3]}})").bounds_hint() ==
        Box3(vec3(-1, -2, -3), vec3(1, 2, 3)));
}

TEST_CASE("Scene: operators, blends and transforms equal the library's", "[scene]") {
  const double d = 3.141592653589793 / 180.0;
  const Solid a = sphere(1.0), b = box(vec3(1.5)), c = cylinder(0.4, 3.0);
  const std::string A = R"({"sphere": {"radius": 1}})", B = R"({"box": {"size": [1.5, 1.5, 1.5]}})",
                    C = R"({"cylinder": {"radius": 0.4, "height": 3}})";
  require_same_field(load_solid("{\"union\": [" + A + "," + B + "]}"), unite(a, b));
  require_same_field(load_solid("{\"intersection\": [" + A + "," + B + "]}"), intersect(a, b));
  require_same_field(load_solid("{\"difference\": [" + A + "," + B + "," + C + "]}"), difference(a, unite(b, c)));
  require_same_field(load_solid("{\"complement\": " + A + "}"), complement(a));
  require_same_field(load_solid("{\"smooth_union\": [" + A + "," + B + "], \"radius\": 0.2}"), smooth_union(a, b, 0.2));
  require_same_field(load_solid("{\"smooth_intersection\": [" + A + "," + B + "], \"radius\": 0.2}"),
                     smooth_intersection(a, b, 0.2));
  require_same_field(load_solid("{\"smooth_difference\": [" + A + "," + C + "], \"radius\": 0.1}"),
                     smooth_difference(a, c, 0.1));
  require_same_field(load_solid("{\"translate\": [1, 2, 3], \"solid\": " + B + "}"), b.translate(vec3(1, 2, 3)));
  require_same_field(load_solid("{\"rotate\": {\"axis\": [0, 0, 1], \"angle\": 30}, \"solid\": " + B + "}"),
                     b.rotate(vec3(0, 0, 1), 30.0 * d));
  require_same_field(load_solid("{\"rotate\": {\"euler\": [10, 20, 30]}, \"solid\": " + B + "}"),
                     b.rotate_euler(vec3(10, 20, 30) * d));
  require_same_field(load_solid("{\"rotate\": {\"quaternion\": [1, 0, 0, 1]}, \"solid\": " + B + "}"),
                     b.rotate(vec4(1, 0, 0, 1)));
  require_same_field(load_solid("{\"scale\": 2, \"solid\": " + B + "}"), b.scale(2.0));
  require_same_field(load_solid("{\"scale\": [1, 2, 3], \"solid\": " + B + "}"), b.scale(vec3(1, 2, 3)));
  require_same_field(load_solid("{\"mirror\": {\"normal\": [1, 1, 0], \"d\": 0.5}, \"solid\": " + B + "}"),
                     b.mirror(vec3(1, 1, 0), 0.5));
  mat4 m(1.0);
  m[3] = vec4(1, 2, 3, 1);
  m[0][0] = 2.0;
  require_same_field(load_solid("{\"transform\": {\"matrix\": [[2, 0, 0, 1], [0, 1, 0, 2], [0, 0, 1, 3]]}, \"solid\": " +
                                B + "}"),
                     b.transform(m));
  require_same_field(load_solid("{\"offset\": 0.25, \"solid\": " + B + "}"), b.offset(0.25));
  require_same_field(load_solid("{\"shell\": 0.1, \"solid\": " + A + "}"), a.shell(0.1));
  require_same_field(load_solid("{\"linear_array\": {\"count\": 3, \"step\": [2, 0, 0]}, \"solid\": " + A + "}"),
                     linear_array(a, 3, vec3(2, 0, 0)));
  require_same_field(
      load_solid("{\"polar_array\": {\"count\": 4, \"axis\": [0, 0, 1], \"angle\": 180}, \"solid\": " + C + "}"),
      polar_array(c, 4, vec3(0, 0, 1), 180.0 * d));
}

TEST_CASE("Scene: definitions are shared, not copied (the DAG stays a DAG)", "[scene]") {
  const Scene s = Scene::parse(R"({"libgeom": 1,
    "definitions": {"ball": {"sphere": {"radius": 1}}, "two": {"union": [{"ref": "ball"}, {"translate": [1, 0, 0], "solid": {"ref": "ball"}}]}},
    "objects": [{"name": "a", "solid": {"union": [{"ref": "two"}, {"translate": [0, 3, 0], "solid": {"ref": "two"}}]}}]})");
  const Expr f = s.objects()[0].solid->field();
  // union(two, translate(two)): operand 0 is the field of "two", and its first operand is "ball"'s field.
  const Solid ball = sphere(1.0);
  const Expr two = f.operand(0);
  CHECK(two.operand(0).node_count() == ball.field().node_count());
  // Every use of "two" below the root is the same node: the DAG has far fewer
  // nodes than the expanded tree would.
  const std::size_t tree_like = 4 * ball.field().node_count();
  CHECK(f.node_count() < tree_like);
}

TEST_CASE("Scene: located errors for every bad input of the issue", "[scene]") {
  // negative size: the message of the issue, with line and column
  const std::string text =
      "{\n  \"libgeom\": 1,\n  \"objects\": [\n    {\"name\": \"bracket\",\n     \"solid\": {\"difference\": [\n"
      "        {\"box\": {\"size\": [40, 20, 10]}},\n        {\"cylinder\": {\"radius\": -4, \"height\": 12}}]}}\n  ]\n}\n";
  CHECK_GEOM_ERROR(Scene::parse(text, "part.json"), InvalidArgument,
                   "part.json:7:33: /objects/0/solid/difference/1/cylinder/radius: expected a positive number, got -4");
  // malformed JSON
  CHECK_GEOM_ERROR(Scene::parse("{\"libgeom\": 1,\n \"objects\": [}", "bad.json"), Io, "bad.json:2:14: malformed JSON");
  CHECK_GEOM_ERROR(Scene::parse("", "empty.json"), Io, "empty.json:1:1: malformed JSON");
  // A number beyond a double's range: nlohmann gives no position; the loader finds the token (not the
  // "-1e400" inside a name).
  CHECK_GEOM_ERROR(Scene::parse("{\"libgeom\": 1, \"a-1e400\": 2,\n \"objects\": [{\"r\": -1e400}]}", "big.json"),
                   Io, "big.json:2:20: malformed JSON: number -1e400 is out of range");
  // wrong types
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"sphere": {"radius": "big"}})")), InvalidArgument,
                   "/objects/0/solid/sphere/radius: expected a positive number, got a string \"big\"");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"box": {"size": [1, 2]}})")), InvalidArgument,
                   "/objects/0/solid/box/size: expected an array of 3 positive numbers, got an array [1,2]");
  CHECK_GEOM_ERROR(Scene::parse(doc("[1]")), InvalidArgument, "/objects/0/solid: expected a solid node");
  CHECK_GEOM_ERROR(Scene::parse("[]"), InvalidArgument, "<scene>:1:1: /: expected a scene object");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 2, "objects": []})"), InvalidArgument,
                   "/libgeom: expected the format version 1, got 2");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "objects": []})"), InvalidArgument,
                   "/objects: expected a non-empty array of objects");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1})"), InvalidArgument, "<scene>:1:1: /: missing key \"objects\"");
  // unknown node and unknown keys
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"sphre": {"radius": 1}})")), InvalidArgument,
                   "/objects/0/solid/sphre: unknown node \"sphre\": expected one of sphere, box");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"sphere": {"radiu": 1}})")), InvalidArgument,
                   "/objects/0/solid/sphere/radiu: unknown key \"radiu\" in sphere (expected radius, center)");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "unit": "mm", "objects": []})"), InvalidArgument,
                   "<scene>:1:16: /unit: unknown key \"unit\" in the scene");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"sphere": {"radius": 1}, "box": {"size": [1, 1, 1]}})")), InvalidArgument,
                   "a solid node has exactly one kind, got both");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"sphere": {"radius": 1}, "solid": {}})")), InvalidArgument,
                   "unknown key \"solid\" in a sphere node");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"sphere": {"radius": 1, "radius": 2}})")), InvalidArgument,
                   "/objects/0/solid/sphere/radius: duplicate key");
  // negative and out-of-range values
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"torus": {"major_radius": 1, "minor_radius": 2}})")), InvalidArgument,
                   "/objects/0/solid/torus/minor_radius: expected minor_radius < major_radius (1), got 2");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"linear_array": {"count": 0, "step": [1, 0, 0]}, "solid": {"sphere": {"radius": 1}}})")),
                   InvalidArgument, "/objects/0/solid/linear_array/count: expected an integer in [1, 10000], got 0");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"smooth_union": [{"sphere": {"radius": 1}}, {"sphere": {"radius": 1}}], "radius": 0})")),
                   InvalidArgument, "/objects/0/solid/radius: expected a positive number, got 0");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"sphere": {"radius": 1}})") .substr(0, 10) + "}"), Io, "malformed JSON");
  // missing referenced file
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "objects": [{"name": "c", "subdiv": {"cage": "no/such/cage.obj"}}]})",
                                "s.json", "/tmp"),
                   Io, "s.json:1:61: /objects/0/subdiv/cage: cage file not found: /tmp/no/such/cage.obj");
  CHECK_GEOM_ERROR(Scene::load("/no/such/scene.json"), Io, "cannot read '/no/such/scene.json'");
  // cyclic and unknown references
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "definitions": {"a": {"ref": "b"}, "b": {"union": [{"ref": "a"}]}},
                                   "objects": [{"name": "x", "solid": {"ref": "a"}}]})"),
                   InvalidArgument, "cyclic reference: a -> b -> a");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "definitions": {"a": {"ref": "a"}}, "objects": [{"name": "x", "solid": {"sphere": {"radius": 1}}}]})"),
                   InvalidArgument, "cyclic reference: a -> a");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"ref": "nothing"})")), InvalidArgument,
                   "/objects/0/solid/ref: unknown definition \"nothing\" (the scene has no definitions)");
  // an expression with a syntax error: the column of the offending character in the file
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"expression": "x^2 + * y"})")), InvalidArgument,
                   "<scene>:1:73: /objects/0/solid/expression: expression syntax error at column 7 of \"x^2 + * y\": expected a number");
  // object-level errors
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "objects": [{"name": "a", "solid": {"sphere": {"radius": 1}}},
                                   {"name": "a", "solid": {"sphere": {"radius": 1}}}]})"),
                   InvalidArgument, "/objects/1/name: duplicate object name \"a\"");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "objects": [{"name": "a/b", "solid": {"sphere": {"radius": 1}}}]})"),
                   InvalidArgument, "/objects/0/name: expected a name of letters, digits");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "objects": [{"name": "a", "solid": {"sphere": {"radius": 1}}, "mesh": {"cell": 1, "resolution": 3}}]})"),
                   InvalidArgument, "/objects/0/mesh: give either cell or resolution, not both");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "objects": [{"name": "a", "solid": {"sphere": {"radius": 1}}, "mesh": {"bounds": [0, 0, 0, 1, -1, 1]}}]})"),
                   InvalidArgument, "/objects/0/mesh/bounds: expected min < max on every axis, got 0 >= -1 on axis y");
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "objects": [{"name": "a", "solid": {"sphere": {"radius": 1}}, "mesh": {"tolerance": 1}}]})"),
                   InvalidArgument, "unknown key \"tolerance\" in the mesh settings of a solid");
  // a library check re-thrown at the node
  CHECK_GEOM_ERROR(Scene::parse(R"({"libgeom": 1, "objects": [{"name": "s", "surface": {"bspline": {"degree": 3, "points": [[[0,0,0],[1,0,0]],[[0,1,0],[1,1,0]]]}}}]})"),
                   InvalidArgument, "/objects/0/surface/bspline: BSplineSurface");
}

TEST_CASE("Scene: an unbounded solid without bounds is refused when meshing", "[scene]") {
  const Scene s = Scene::parse(doc(R"({"gyroid": {"period": 2, "thickness": 0.2}})"), "lattice.json");
  CHECK_GEOM_ERROR((void)mesh_object(s.objects()[0]), InvalidArgument,
                   "lattice.json:1:28: /objects/0: object \"a\": the solid is unbounded");
  SceneMeshOptions o;
  o.bounds = Box3(vec3(0), vec3(2));
  o.resolution = 16;
  const Mesh m = mesh_object(s.objects()[0], o);
  CHECK(m.num_triangles() > 0);
}

TEST_CASE("Scene: saved scenes load back to the same geometry", "[scene]") {
  const fs::path dir = temp_dir("roundtrip");
  for (const char* name : {"csg_part.json", "drill.json", "molecule.json", "gyroid_part.json", "superellipsoids.json",
                           "blade.json", "cage.json"}) {
    INFO(name);
    const Scene a = Scene::load(sample(name));
    const std::string out = (dir / name).string();
    a.save(out);
    const Scene b = Scene::load(out);
    REQUIRE(b.objects().size() == a.objects().size());
    for (std::size_t i = 0; i < a.objects().size(); ++i) {
      const SceneObject &oa = a.objects()[i], &ob = b.objects()[i];
      CHECK(oa.name == ob.name);
      CHECK(oa.kind == ob.kind);
      if (oa.solid) require_same_field(*oa.solid, *ob.solid);
      if (oa.surface) CHECK(oa.surface->control_grid() == ob.surface->control_grid());
      if (oa.subdivision) {
        const Mesh ma = mesh_object(oa), mb = mesh_object(ob);
        CHECK(ma.positions == mb.positions);
        CHECK(ma.triangles == mb.triangles);
      }
    }
  }
  // The relative cage path was rewritten for the new folder.
  const std::string saved = read((dir / "cage.json").string());
  CHECK(saved.find(fs::path(LIBGEOM_SOURCE_DIR "/samples/subdiv/torus.obj").lexically_normal().lexically_relative(dir).generic_string()) !=
        std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("Scene: add() writes a solid as its DAG and it loads back bit for bit", "[scene]") {
  const Solid part = smooth_union(box(vec3(2, 1, 1)), sphere(0.7, vec3(1, 0, 0)), 0.2) - cylinder(0.3, 3.0).rotate(vec3(1, 0, 0), 0.7);
  SceneMeshSettings ms;
  ms.resolution = 40;
  const Scene s = Scene().add("part", part, ms);
  CHECK_GEOM_ERROR((void)s.add("part", part), InvalidArgument, "an object named \"part\" already exists");
  CHECK_GEOM_ERROR((void)s.add("", part), InvalidArgument, "Scene::add: name must be");
  const Scene back = Scene::parse(s.to_json());
  const SceneObject& o = back.object("part");
  CHECK(o.mesh.resolution == 40);
  CHECK(o.solid->field().node_count() == part.field().node_count());
  require_same_field(*o.solid, part);
  const Mesh m1 = mesh_object(s.object("part")), m2 = mesh_object(o);
  CHECK(m1.positions == m2.positions);
}

namespace {

// Solids: the coarse mesh volume against the adaptive octree integration of
// the field (an independent method).
void check_solid_sample(const std::string& name, int resolution, double tolerance) {
  const Scene s = Scene::load(sample(name));
  for (const SceneObject& o : s.objects()) {
    INFO(name << " " << o.name);
    SceneMeshOptions mo;
    mo.resolution = resolution;
    const Mesh m = mesh_object(o, mo);
    const MeshReport r = check_mesh(m, {.self_intersections = false});
    CHECK(r.closed);
    CHECK(r.edge_manifold);
    CHECK(r.vertex_manifold);
    CHECK(r.oriented);
    MassSettings ms;
    ms.tolerance = 2e-3;
    ms.max_depth = 8;
    ms.bounds = solid_lattice(o, mo).bounds;
    const double v = mass_properties(*o.solid, ms).volume;
    CHECK(r.volume == Approx(v).epsilon(tolerance));
  }
}

}  // namespace

TEST_CASE("Scene: sample csg_part.json meshes closed with the expected volume", "[scene]") {
  check_solid_sample("csg_part.json", 64, 0.02);
}
TEST_CASE("Scene: sample drill.json meshes closed with the expected volume", "[scene]") {
  check_solid_sample("drill.json", 64, 0.02);
}
TEST_CASE("Scene: sample machined.json meshes closed with the expected volume", "[scene]") {
  check_solid_sample("machined.json", 64, 0.02);
}
TEST_CASE("Scene: sample molecule.json meshes closed with the expected volume", "[scene]") {
  check_solid_sample("molecule.json", 64, 0.02);
}
TEST_CASE("Scene: sample gyroid_part.json meshes closed with the expected volume", "[scene]") {
  check_solid_sample("gyroid_part.json", 100, 0.04);
}
TEST_CASE("Scene: sample superellipsoids.json meshes closed with the expected volume", "[scene]") {
  check_solid_sample("superellipsoids.json", 48, 0.02);
}

TEST_CASE("Scene: samples blade.json and cage.json mesh closed with the expected volume", "[scene]") {
  // The blade: closed and its volume converges (adaptive against a fine uniform tessellation).
  {
    const Scene s = Scene::load(sample("blade.json"));
    const SceneObject& o = s.objects()[0];
    const MeshReport r = check_mesh(mesh_object(o), {.self_intersections = false});
    CHECK(r.closed);
    CHECK(r.edge_manifold);
    CHECK(r.oriented);
    const MeshReport fine = check_mesh(tessellate_uniform(*o.surface, 400, 400), {.self_intersections = false});
    CHECK(r.volume > 0.0);
    CHECK(r.volume == Approx(fine.volume).epsilon(2e-3));
  }
  // Subdivision: closed, and the volume lies between the next level's and the cage's.
  {
    const Scene s = Scene::load(sample("cage.json"));
    for (const SceneObject& o : s.objects()) {
      INFO(o.name);
      const MeshReport r = check_mesh(mesh_object(o), {.self_intersections = false});
      CHECK(r.closed);
      CHECK(r.edge_manifold);
      CHECK(r.oriented);
      CHECK(r.outward);
      SceneObject finer = o;
      finer.subdivision_levels += 1;
      const MeshReport rf = check_mesh(mesh_object(finer), {.self_intersections = false});
      CHECK(r.volume == Approx(rf.volume).epsilon(0.02));
      const MeshReport cage = check_mesh(o.subdivision->refine(0), {.self_intersections = false});
      CHECK(r.volume < cage.volume);
    }
  }
}

TEST_CASE("Scene: corrupted documents throw Error and never crash", "[scene]") {
  std::mt19937_64 rng(12345);
  std::vector<std::string> texts;
  for (const char* name : {"csg_part.json", "drill.json", "molecule.json", "cage.json", "superellipsoids.json"})
    texts.push_back(read(sample(name)));
  const std::string alphabet = "{}[]\":,-0123456789.eE \nabcxyz^*/()+";
  int errors = 0, loaded = 0;
  for (int iter = 0; iter < 1500; ++iter) {
    std::string t = texts[static_cast<std::size_t>(iter) % texts.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !t.empty(); ++e) {
      const std::size_t at = rng() % t.size();
      switch (rng() % 4) {
        case 0: t[at] = alphabet[rng() % alphabet.size()]; break;
        case 1: t.erase(at, 1 + rng() % 8); break;
        case 2: t.insert(at, 1, alphabet[rng() % alphabet.size()]); break;
        default: t.resize(at); break;
      }
    }
    try {
      const Scene s = Scene::parse(t, "fuzz.json", LIBGEOM_SOURCE_DIR "/samples/scenes");
      ++loaded;
    } catch (const Error& e) {
      ++errors;
      CHECK(e.code() != ErrorCode::Internal);
      CHECK(std::string(e.what()).rfind("fuzz.json", 0) == 0);
    }
  }
  CHECK(errors + loaded == 1500);
  CHECK(errors > 500);
}

TEST_CASE("Scene: documents that would exhaust memory are refused", "[scene]") {
  // Each definition unites two differently translated copies of the previous
  // one: 2^40 copies without the node budget.
  std::string defs = "\"d0\": {\"sphere\": {\"radius\": 1}}";
  for (int k = 1; k <= 40; ++k)
    defs += ", \"d" + std::to_string(k) + "\": {\"union\": [{\"ref\": \"d" + std::to_string(k - 1) +
            "\"}, {\"translate\": [1, 0, 0], \"solid\": {\"ref\": \"d" + std::to_string(k - 1) + "\"}}]}";
  CHECK_GEOM_ERROR(Scene::parse("{\"libgeom\": 1, \"definitions\": {" + defs +
                                "}, \"objects\": [{\"name\": \"a\", \"solid\": {\"ref\": \"d40\"}}]}"),
                   InvalidArgument, "expression nodes (too large");
  // Sharing without copies stays cheap however deep the reuse.
  std::string shared = "\"d0\": {\"sphere\": {\"radius\": 1}}";
  for (int k = 1; k <= 60; ++k)
    shared += ", \"d" + std::to_string(k) + "\": {\"union\": [{\"ref\": \"d" + std::to_string(k - 1) + "\"}, {\"ref\": \"d" +
              std::to_string(k - 1) + "\"}]}";
  CHECK_NOTHROW(Scene::parse("{\"libgeom\": 1, \"definitions\": {" + shared +
                             "}, \"objects\": [{\"name\": \"a\", \"solid\": {\"ref\": \"d60\"}}]}"));
  CHECK_GEOM_ERROR(
      Scene::parse(doc(R"({"linear_array": {"count": 10000, "step": [1, 0, 0]}, "solid": {"linear_array": {"count": 10000, "step": [0, 1, 0]}, "solid": {"sphere": {"radius": 0.4}}}})")),
      InvalidArgument, "/objects/0/solid/linear_array/count: 10000 copies of a solid of");
  // Long chains: sums are balanced (fine), long division chains are refused.
  std::string sum = "x";
  for (int k = 0; k < 900; ++k) sum += " + x";
  const Solid s = load_solid("{\"expression\": \"" + sum + " - 1\"}");
  CHECK(s.field().evaluate(vec3(1, 0, 0)) == 900.0);
  std::string div = "x";
  for (int k = 0; k < 1100; ++k) div += "/x";
  CHECK_GEOM_ERROR(parse_expression(div), InvalidArgument, "more than 1000 factors in one product");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"dag": {"nodes": [["add", 0, 0]]}})")), InvalidArgument,
                   "/objects/0/solid/dag/nodes/0: the first node has no earlier node to refer to");
  CHECK_GEOM_ERROR(Scene::parse(doc(R"({"dag": {"nodes": [["x"], ["frob", 0]]}})")), InvalidArgument,
                   "/objects/0/solid/dag/nodes/1/0: unknown operator a string \"frob\"");
}
