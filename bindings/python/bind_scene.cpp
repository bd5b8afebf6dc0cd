// Python bindings of the scene module: libgeom.Scene (load / parse / save /
// objects / mesh / add) and parse_expression.
#include <optional>
#include <string>


#include <geom/scene/scene.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using namespace geom;

namespace {

Box3 bounds_arg(const py::object& obj, const char* name) {
  if (obj.is_none()) return Box3();
  if (py::isinstance<Box3>(obj)) return obj.cast<Box3>();
  auto a = pygeom::f64array::ensure(obj);
  if (!a || a.size() != 6)
    throw py::value_error(std::string(name) + ": expected 6 numbers (x0, y0, z0, x1, y1, z1) or a Box3, got " +
                          (a ? pygeom::shape_str(a) : std::string(py::str(py::type::of(obj)))));
  const double* v = a.data();
  for (int k = 0; k < 3; ++k)
    if (!(v[k] < v[k + 3]))
      throw py::value_error(std::string(name) + ": expected min < max on every axis, got " + pygeom::num(v[k]) +
                            " >= " + pygeom::num(v[k + 3]) + " on axis " + "xyz"[k]);
  return {vec3(v[0], v[1], v[2]), vec3(v[3], v[4], v[5])};
}

py::object box_out(const Box3& b) {
  if (b.is_empty()) return py::none();
  return py::make_tuple(b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z);
}

py::dict settings_dict(const SceneMeshSettings& s) {
  py::dict d;
  if (s.cell > 0.0) d["cell"] = s.cell;
  if (s.resolution > 0) d["resolution"] = s.resolution;
  if (!s.bounds.is_empty()) d["bounds"] = box_out(s.bounds);
  if (s.tolerance > 0.0) d["tolerance"] = s.tolerance;
  if (s.angle > 0.0) d["angle"] = s.angle;
  return d;
}

Mesh mesh_one(const SceneObject& o, double cell, int resolution, const py::object& bounds, int threads,
              bool features, double feature_angle, double max_error, double max_cell, bool remove_fragments) {
  SceneMeshOptions mo;
  mo.cell = cell;
  mo.resolution = resolution;
  mo.bounds = bounds_arg(bounds, "bounds");
  mo.threads = threads;
  mo.features = features;
  mo.feature_angle = feature_angle;
  mo.max_error = max_error;
  mo.max_cell = max_cell;
  mo.remove_fragments = remove_fragments;
  py::gil_scoped_release release;
  return mesh_object(o, mo);
}

}  // namespace

void bind_scene(py::module_& m) {
  py::class_<SceneObject>(m, "SceneObject", "One object of a Scene: a solid, a surface or a subdivision surface.")
      .def_readonly("name", &SceneObject::name)
      .def_property_readonly("kind", [](const SceneObject& o) { return std::string(to_string(o.kind)); },
                             "\"solid\", \"surface\" or \"subdivision\".")
      .def_property_readonly("solid", [](const SceneObject& o) -> py::object {
        return o.solid ? py::cast(*o.solid) : py::none();
      }, "The Solid (None for other kinds).")
      .def_property_readonly("mesh_settings", [](const SceneObject& o) { return settings_dict(o.mesh); },
                             "The object's own meshing settings (cell, resolution, bounds, tolerance, angle).")
      .def_readonly("location", &SceneObject::location, "Where the object is defined (file:line:column: pointer).")
      .def("mesh", &mesh_one, py::arg("cell") = 0.0, py::arg("resolution") = 0, py::arg("bounds") = py::none(),
           py::arg("threads") = 0, py::arg("features") = false, py::arg("feature_angle") = 0.5235987755982988,
           py::arg("max_error") = 0.0, py::arg("max_cell") = 0.0, py::arg("remove_fragments") = true,
           "Mesh this object; cell / resolution / bounds override its settings; features, max_error, "
           "max_cell and remove_fragments as for libgeom.mesh (solids). Releases the GIL.")
      .def("__repr__", [](const SceneObject& o) {
        return "SceneObject(name='" + o.name + "', kind='" + std::string(to_string(o.kind)) + "')";
      });

  py::class_<Scene>(m, "Scene",
                    "A scene document (docs/scene-format.md): named solids, surfaces and subdivision cages with "
                    "their meshing settings. Immutable: add() returns a new scene.")
      .def(py::init<>(), "An empty scene.")
      .def_static("load", &Scene::load, py::arg("path"),
                  "Read a scene file. Raises ValueError (invalid document: the message names "
                  "file:line:column and the JSON pointer) or OSError (unreadable or malformed file).")
      .def_static("parse", &Scene::parse, py::arg("text"), py::arg("source") = "<scene>", py::arg("base_dir") = ".",
                  "Parse a scene from JSON text; relative cage paths are resolved against base_dir.")
      .def("save", &Scene::save, py::arg("path"), "Write the document atomically; it loads back to the same geometry.")
      .def("to_json", &Scene::to_json, py::arg("indent") = 2, py::arg("base_dir") = "", "The document as JSON text.")
      .def_property_readonly("objects", [](const Scene& s) { return s.objects(); }, "The objects, in file order.")
      .def_property_readonly("names", [](const Scene& s) {
        py::list l;
        for (const auto& o : s.objects()) l.append(o.name);
        return l;
      })
      .def_property_readonly("units", &Scene::units)
      .def("object", &Scene::object, py::arg("name"), py::return_value_policy::copy,
           "The object of this name; ValueError naming the known ones otherwise.")
      .def("add",
           [](const Scene& s, const std::string& name, const Solid& solid, double cell, int resolution,
              const py::object& bounds) {
             SceneMeshSettings ms;
             ms.cell = cell;
             ms.resolution = resolution;
             ms.bounds = bounds_arg(bounds, "bounds");
             return s.add(name, solid, ms);
           },
           py::arg("name"), py::arg("solid"), py::arg("cell") = 0.0, py::arg("resolution") = 0,
           py::arg("bounds") = py::none(), "A new scene with one more solid object.")
      .def("mesh",
           [](const Scene& s, const py::object& name, double cell, int resolution, const py::object& bounds,
              int threads, bool features, double feature_angle, double max_error, double max_cell,
              bool remove_fragments) {
             if (name.is_none() && s.objects().size() != 1)
               throw py::value_error("Scene.mesh: the scene has " + std::to_string(s.objects().size()) +
                                     " objects; name one (object=...)");
             const SceneObject& o = name.is_none() ? s.objects().front() : s.object(name.cast<std::string>());
             return mesh_one(o, cell, resolution, bounds, threads, features, feature_angle, max_error, max_cell,
                             remove_fragments);
           },
           py::arg("object") = py::none(), py::arg("cell") = 0.0, py::arg("resolution") = 0,
           py::arg("bounds") = py::none(), py::arg("threads") = 0, py::arg("features") = false,
           py::arg("feature_angle") = 0.5235987755982988, py::arg("max_error") = 0.0, py::arg("max_cell") = 0.0,
           py::arg("remove_fragments") = true,
           "Mesh one object (the only one when object is None); features, max_error, max_cell and "
           "remove_fragments as for libgeom.mesh (solids). Releases the GIL.")
      .def("__len__", [](const Scene& s) { return s.objects().size(); })
      .def("__repr__", [](const Scene& s) {
        std::string names;
        for (const auto& o : s.objects()) names += (names.empty() ? "'" : ", '") + o.name + "'";
        return "Scene(units='" + s.units() + "', objects=[" + names + "])";
      });

  m.def("parse_expression", &parse_expression, py::arg("text"),
        "Parse a scene expression over x, y, z into an Expr (ValueError with the column on a syntax error).");
}
