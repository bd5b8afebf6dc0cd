// Python bindings of the mesh module: Mesh (zero-copy numpy views of its
// buffers), checks, I/O, decimation, smoothing, polygon triangulation.
#include <sstream>
#include <string>

#include <geom/core/error.hpp>
#include <geom/mesh/check.hpp>
#include <geom/mesh/decimate.hpp>
#include <geom/mesh/io.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/mesh/mesh_ops.hpp>
#include <geom/mesh/polygon_mesh.hpp>
#include <geom/mesh/triangulate.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using namespace geom;

namespace {

using i64array = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

std::vector<Mesh::Triangle> to_triangles(const py::handle& obj, const char* name, std::size_t n) {
  auto a = i64array::ensure(obj);
  if (!a) throw py::value_error(std::string(name) + ": expected an (m, 3) array of integers");
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (m, 3), got " + pygeom::shape_str(a));
  // Floats that are not whole numbers would be truncated by forcecast.
  if (py::isinstance<py::array>(obj)) {
    const auto kind = py::reinterpret_borrow<py::array>(obj).dtype().kind();
    if (kind == 'f' || kind == 'c')
      throw py::value_error(std::string(name) + ": expected an integer array, got dtype " +
                            std::string(py::str(py::reinterpret_borrow<py::array>(obj).dtype())));
  }
  const auto m = static_cast<std::size_t>(a.shape(0));
  std::vector<Mesh::Triangle> t(m);
  const std::int64_t* p = a.data();
  for (std::size_t i = 0; i < m; ++i)
    for (std::size_t k = 0; k < 3; ++k) {
      const std::int64_t v = p[3 * i + k];
      if (v < 0 || static_cast<std::uint64_t>(v) >= n)
        throw py::value_error(std::string(name) + ": index out of range (" + name + "[" +
                              std::to_string(i) + ", " + std::to_string(k) + "]=" +
                              std::to_string(v) + ", " + std::to_string(n) + " vertices)");
      t[i][k] = static_cast<index_t>(v);
    }
  return t;
}

std::vector<vec2> to_uvs(const py::handle& obj, const char* name) {
  auto a = pygeom::f64array::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != 2)
    throw py::value_error(std::string(name) + ": expected shape (n, 2), got " +
                          (a ? pygeom::shape_str(a) : std::string("a non-array")));
  std::vector<vec2> out(static_cast<std::size_t>(a.shape(0)));
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = vec2(a.data()[2 * i], a.data()[2 * i + 1]);
  return out;
}

Mesh make_mesh(const py::handle& vertices, const py::handle& faces, const py::handle& normals,
               const py::handle& uvs) {
  Mesh m;
  m.positions = pygeom::to_points(vertices, "vertices");
  m.triangles = to_triangles(faces, "faces", m.positions.size());
  if (!normals.is_none()) {
    m.normals = pygeom::to_points(normals, "normals");
    if (m.normals.size() != m.positions.size())
      throw py::value_error("normals: expected shape (" + std::to_string(m.positions.size()) +
                            ", 3) (one per vertex), got (" + std::to_string(m.normals.size()) + ", 3)");
  }
  if (!uvs.is_none()) {
    m.uvs = to_uvs(uvs, "uvs");
    if (m.uvs.size() != m.positions.size())
      throw py::value_error("uvs: expected shape (" + std::to_string(m.positions.size()) +
                            ", 2) (one per vertex), got (" + std::to_string(m.uvs.size()) + ", 2)");
  }
  m.validate();
  return m;
}

// A read-only numpy view of a buffer owned by the Python object `owner`.
template <class T>
py::array_t<T> view(const T* data, std::size_t rows, std::size_t cols, const py::object& owner) {
  py::array_t<T> a({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)},
                   {static_cast<py::ssize_t>(cols * sizeof(T)), static_cast<py::ssize_t>(sizeof(T))},
                   data, owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

std::string repr(const Mesh& m) {
  std::ostringstream s;
  s << "Mesh(vertices=" << m.num_vertices() << ", faces=" << m.num_triangles();
  if (m.has_normals()) s << ", normals";
  if (m.has_uvs()) s << ", uvs";
  s << ")";
  return s.str();
}

MeshFormat format_arg(const py::object& f) {
  if (f.is_none()) return MeshFormat::Auto;
  return mesh_format_from_string(f.cast<std::string>());
}

template <class A>
py::array_t<index_t> index_pairs(const std::vector<A>& v) {
  py::array_t<index_t> a({static_cast<py::ssize_t>(v.size()), py::ssize_t{2}});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i) {
    m(static_cast<py::ssize_t>(i), 0) = v[i][0];
    m(static_cast<py::ssize_t>(i), 1) = v[i][1];
  }
  return a;
}
py::array_t<index_t> index_list(const std::vector<index_t>& v) {
  return pygeom::adopt(std::vector<index_t>(v), {static_cast<py::ssize_t>(v.size())});
}

py::array_t<double> mat3_array(const mat3& m) {
  py::array_t<double> a({3, 3});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m[j][i];
  return a;
}

}  // namespace

void bind_mesh(py::module_& m) {
  py::class_<MeshReport>(m, "MeshReport",
                         "Result of Mesh.check(): booleans, counts and the offending elements "
                         "(edges as (k, 2) vertex pairs, triangles as index arrays).")
      .def_readonly("num_vertices", &MeshReport::num_vertices)
      .def_readonly("num_faces", &MeshReport::num_triangles)
      .def_readonly("num_edges", &MeshReport::num_edges)
      .def_readonly("closed", &MeshReport::closed)
      .def_readonly("edge_manifold", &MeshReport::edge_manifold)
      .def_readonly("vertex_manifold", &MeshReport::vertex_manifold)
      .def_property_readonly("manifold", [](const MeshReport& r) { return r.edge_manifold && r.vertex_manifold; })
      .def_readonly("oriented", &MeshReport::oriented)
      .def_readonly("outward", &MeshReport::outward)
      .def_readonly("has_degenerate", &MeshReport::has_degenerate)
      .def_readonly("has_duplicates", &MeshReport::has_duplicates)
      .def_readonly("self_intersections_checked", &MeshReport::self_intersections_checked)
      .def_readonly("self_intersecting", &MeshReport::self_intersecting)
      .def_property_readonly("boundary_edges", [](const MeshReport& r) { return index_pairs(r.boundary_edges); })
      .def_property_readonly("non_manifold_edges", [](const MeshReport& r) { return index_pairs(r.non_manifold_edges); })
      .def_property_readonly("misoriented_edges", [](const MeshReport& r) { return index_pairs(r.misoriented_edges); })
      .def_property_readonly("intersecting_pairs", [](const MeshReport& r) { return index_pairs(r.intersecting_pairs); })
      .def_property_readonly("non_manifold_vertices", [](const MeshReport& r) { return index_list(r.non_manifold_vertices); })
      .def_property_readonly("degenerate_faces", [](const MeshReport& r) { return index_list(r.degenerate_triangles); })
      .def_property_readonly("duplicate_faces", [](const MeshReport& r) { return index_list(r.duplicate_triangles); })
      .def_property_readonly("inward_components", [](const MeshReport& r) { return index_list(r.inward_components); })
      .def_readonly("num_boundary_edges", &MeshReport::num_boundary_edges)
      .def_readonly("num_non_manifold_edges", &MeshReport::num_non_manifold_edges)
      .def_readonly("num_misoriented_edges", &MeshReport::num_misoriented_edges)
      .def_readonly("num_intersecting_pairs", &MeshReport::num_intersecting_pairs)
      .def_readonly("area", &MeshReport::area)
      .def_readonly("volume", &MeshReport::volume)
      .def_readonly("components", &MeshReport::components)
      .def_readonly("euler_characteristic", &MeshReport::euler_characteristic)
      .def_readonly("genus", &MeshReport::genus)
      .def_property_readonly("is_valid_solid", &MeshReport::is_valid_solid)
      .def("summary", &MeshReport::summary)
      .def("__bool__", [](const MeshReport&) -> bool {
        throw py::type_error("the truth value of a MeshReport is ambiguous; use is_valid_solid");
      })
      .def("__repr__", [](const MeshReport& r) { return "MeshReport(" + r.summary() + ")"; });

  py::class_<Mesh>(m, "Mesh",
                   "Indexed triangle mesh. vertices (n, 3) float64, faces (m, 3) uint32, "
                   "optional normals (n, 3) and uvs (n, 2). The array properties are "
                   "read-only views of the mesh's own buffers (no copy); operations "
                   "return new meshes.")
      .def(py::init([](py::handle vertices, py::handle faces, py::handle normals, py::handle uvs) {
             return make_mesh(vertices, faces, normals, uvs);
           }),
           py::arg("vertices"), py::arg("faces"), py::arg("normals") = py::none(),
           py::arg("uvs") = py::none())
      .def_property_readonly("vertices", [](py::object self) {
        const Mesh& me = self.cast<const Mesh&>();
        return view(reinterpret_cast<const double*>(me.positions.data()), me.positions.size(), 3, self);
      }, "(n, 3) float64 view of the vertex positions")
      .def_property_readonly("faces", [](py::object self) {
        const Mesh& me = self.cast<const Mesh&>();
        return view(reinterpret_cast<const index_t*>(me.triangles.data()), me.triangles.size(), 3, self);
      }, "(m, 3) uint32 view of the triangles' vertex indices")
      .def_property_readonly("normals", [](py::object self) -> py::object {
        const Mesh& me = self.cast<const Mesh&>();
        if (!me.has_normals()) return py::none();
        return view(reinterpret_cast<const double*>(me.normals.data()), me.normals.size(), 3, self);
      }, "(n, 3) float64 view of the per-vertex normals, or None")
      .def_property_readonly("uvs", [](py::object self) -> py::object {
        const Mesh& me = self.cast<const Mesh&>();
        if (!me.has_uvs()) return py::none();
        return view(reinterpret_cast<const double*>(me.uvs.data()), me.uvs.size(), 2, self);
      }, "(n, 2) float64 view of the per-vertex uvs, or None")
      .def_property_readonly("num_vertices", &Mesh::num_vertices)
      .def_property_readonly("num_faces", &Mesh::num_triangles)
      .def_property_readonly("area", [](const Mesh& me) { return surface_area(me); })
      .def_property_readonly("volume", [](const Mesh& me) { return signed_volume(me); },
                             "signed volume (positive for a closed outward mesh)")
      .def_property_readonly("bounds", [](const Mesh& me) { return bounds(me); })
      .def_property_readonly("genus", [](const Mesh& me) { return geom::genus(me); })
      .def_property_readonly("euler_characteristic", [](const Mesh& me) { return euler_characteristic(me); })
      .def_property_readonly("centroid", [](const Mesh& me) { return pygeom::from_vec3(centroid(me)); })
      .def("mass_properties",
           [](const Mesh& me) {
             const MassProperties mp = mass_properties(me);
             py::dict d;
             d["volume"] = mp.volume;
             d["centroid"] = pygeom::from_vec3(mp.centroid);
             d["inertia"] = mat3_array(mp.inertia);
             d["inertia_origin"] = mat3_array(mp.inertia_origin);
             return d;
           },
           "dict with volume, centroid (3,), inertia (3, 3) about the centroid and "
           "inertia_origin (3, 3), for unit density")
      .def("components",
           [](const Mesh& me) {
             const Components c = connected_components(me);
             std::vector<Mesh> parts(c.count);
             std::vector<std::vector<index_t>> remap(c.count);
             std::vector<index_t> local(me.positions.size(), ~index_t{0});
             for (std::size_t t = 0; t < me.triangles.size(); ++t) {
               Mesh& p = parts[c.triangle_component[t]];
               Mesh::Triangle tri{};
               for (std::size_t k = 0; k < 3; ++k) {
                 const index_t v = me.triangles[t][k];
                 if (local[v] == ~index_t{0}) {
                   local[v] = static_cast<index_t>(p.positions.size());
                   p.positions.push_back(me.positions[v]);
                   if (me.has_normals()) p.normals.push_back(me.normals[v]);
                   if (me.has_uvs()) p.uvs.push_back(me.uvs[v]);
                 }
                 tri[k] = local[v];
               }
               p.triangles.push_back(tri);
             }
             return parts;
           },
           "The connected components as separate meshes, in order of their first face.")
      .def("component_labels",
           [](const Mesh& me) {
             Components c = connected_components(me);
             return pygeom::adopt(std::move(c.triangle_component), {static_cast<py::ssize_t>(me.triangles.size())});
           },
           "(m,) component number of each face.")
      .def("check",
           [](const Mesh& me, bool self_intersections, double area_tolerance, std::size_t max_reported) {
             CheckOptions o;
             o.self_intersections = self_intersections;
             o.area_tolerance = area_tolerance;
             o.max_reported = max_reported;
             py::gil_scoped_release release;
             return check_mesh(me, o);
           },
           py::arg("self_intersections") = true, py::arg("area_tolerance") = 0.0,
           py::arg("max_reported") = 1000,
           "Closed, manifold, oriented, outward, degenerate, self-intersection checks.")
      .def("save",
           [](const Mesh& me, const std::string& path, py::object format, int precision,
              const std::string& name, const std::string& units) {
             SaveOptions o;
             o.format = format_arg(format);
             o.precision = precision;
             o.name = name;
             o.units = units;
             py::gil_scoped_release release;
             save_mesh(me, path, o);
           },
           py::arg("path"), py::arg("format") = py::none(), py::arg("precision") = 17,
           py::arg("name") = "libgeom", py::arg("units") = "mm",
           "Write atomically; format from the extension or one of 'stl', 'stl_ascii', 'obj', "
           "'ply', 'ply_ascii', 'ply_be', 'off', '3mf', 'gltf', 'glb'. units: the mesh's length unit "
           "('mm', 'cm', 'm', 'um', 'in', 'ft', 'unitless'); 3MF files are written in millimetres, "
           "scaled from it.")
      .def("weld",
           [](const Mesh& me, double tolerance) {
             py::gil_scoped_release release;
             return weld_vertices(me, tolerance);
           },
           py::arg("tolerance") = 0.0, "Merge vertices closer than tolerance.")
      .def("with_normals", [](const Mesh& me) { return with_normals(me); },
           "A copy with angle-weighted vertex normals.")
      .def("flipped", [](const Mesh& me) { return flipped(me); }, "Orientation reversed.")
      .def("transformed",
           [](const Mesh& me, py::handle matrix) {
             auto a = pygeom::f64array::ensure(matrix);
             if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
               throw py::value_error("matrix: expected shape (4, 4), got " +
                                     (a ? pygeom::shape_str(a) : std::string("a non-array")));
             mat4 t;
             for (int r = 0; r < 4; ++r)
               for (int c = 0; c < 4; ++c) t[c][r] = a.at(r, c);
             return transformed(me, t);
           },
           py::arg("matrix"), "Apply a (4, 4) affine matrix (row-major, column vectors).")
      .def("decimate",
           [](const Mesh& me, double max_error, std::size_t target_faces, double max_normal_deviation,
              bool preserve_boundary) {
             DecimateOptions o;
             o.max_error = max_error;
             o.target_triangles = target_faces;
             o.max_normal_deviation = max_normal_deviation;
             o.preserve_boundary = preserve_boundary;
             py::gil_scoped_release release;
             return decimate(me, o);
           },
           py::arg("max_error") = 1e-3, py::arg("target_faces") = 0,
           py::arg("max_normal_deviation") = 60.0, py::arg("preserve_boundary") = true,
           "Quadric edge-collapse simplification; closed manifolds stay closed.")
      .def("smooth",
           [](const Mesh& me, int iterations, const std::string& method, double lambda_, double mu,
              bool preserve_boundary) {
             SmoothOptions o;
             if (method == "taubin") o.method = SmoothMethod::Taubin;
             else if (method == "laplacian") o.method = SmoothMethod::Laplacian;
             else throw py::value_error("method: expected 'taubin' or 'laplacian', got '" + method + "'");
             o.iterations = iterations;
             o.lambda = lambda_;
             o.mu = mu;
             o.preserve_boundary = preserve_boundary;
             py::gil_scoped_release release;
             return smooth(me, o);
           },
           py::arg("iterations") = 10, py::arg("method") = "taubin", py::arg("lambda_") = 0.5,
           py::arg("mu") = -0.53, py::arg("preserve_boundary") = true)
      .def("to_trimesh",
           [](py::object self) {
             py::module_ tm;
             try {
               tm = py::module_::import("trimesh");
             } catch (py::error_already_set&) {
               throw py::import_error("Mesh.to_trimesh needs the trimesh package (pip install trimesh)");
             }
             const Mesh& me = self.cast<const Mesh&>();
             py::dict kw;
             kw["vertices"] = py::module_::import("numpy").attr("array")(self.attr("vertices"));
             kw["faces"] = py::module_::import("numpy").attr("array")(self.attr("faces"), "int64");
             if (me.has_normals()) kw["vertex_normals"] = py::module_::import("numpy").attr("array")(self.attr("normals"));
             kw["process"] = false;
             return tm.attr("Trimesh")(**kw);
           },
           "A trimesh.Trimesh copy (trimesh must be installed).")
      .def_static("from_trimesh",
                  [](py::handle t) {
                    return make_mesh(t.attr("vertices"), t.attr("faces"), py::none(), py::none());
                  },
                  py::arg("mesh"), "From a trimesh.Trimesh (vertices and faces).")
      .def("copy", [](const Mesh& me) { return Mesh(me); })
      .def("__copy__", [](const Mesh& me) { return Mesh(me); })
      .def("__deepcopy__", [](const Mesh& me, py::dict) { return Mesh(me); }, py::arg("memo"))
      .def("__repr__", [](const Mesh& me) { return repr(me); });

  py::class_<PolygonMesh>(m, "PolygonMesh",
                          "Polygon mesh (e.g. a subdivision cage): vertices (n, 3), face_sizes "
                          "(f,), face_indices (sum(face_sizes),).")
      .def(py::init([](py::handle vertices, py::handle face_sizes, py::handle face_indices) {
             PolygonMesh p;
             p.positions = pygeom::to_points(vertices, "vertices");
             auto s = i64array::ensure(face_sizes), f = i64array::ensure(face_indices);
             if (!s || s.ndim() != 1) throw py::value_error("face_sizes: expected shape (f,)");
             if (!f || f.ndim() != 1) throw py::value_error("face_indices: expected shape (k,)");
             for (py::ssize_t i = 0; i < s.size(); ++i) {
               if (s.data()[i] < 0) throw py::value_error("face_sizes: negative size");
               p.face_sizes.push_back(static_cast<index_t>(s.data()[i]));
             }
             for (py::ssize_t i = 0; i < f.size(); ++i) {
               if (f.data()[i] < 0) throw py::value_error("face_indices: negative index");
               p.face_indices.push_back(static_cast<index_t>(f.data()[i]));
             }
             p.validate();
             return p;
           }),
           py::arg("vertices"), py::arg("face_sizes"), py::arg("face_indices"))
      .def_property_readonly("vertices", [](py::object self) {
        const PolygonMesh& p = self.cast<const PolygonMesh&>();
        return view(reinterpret_cast<const double*>(p.positions.data()), p.positions.size(), 3, self);
      })
      .def_property_readonly("face_sizes", [](const PolygonMesh& p) { return index_list(p.face_sizes); })
      .def_property_readonly("face_indices", [](const PolygonMesh& p) { return index_list(p.face_indices); })
      .def_property_readonly("num_faces", &PolygonMesh::num_faces)
      .def("triangulate", [](const PolygonMesh& p) { return triangulate(p); })
      .def("save", [](const PolygonMesh& p, const std::string& path) { save_polygons(p, path); }, py::arg("path"))
      .def("__repr__", [](const PolygonMesh& p) {
        return "PolygonMesh(vertices=" + std::to_string(p.num_vertices()) + ", faces=" +
               std::to_string(p.num_faces()) + ")";
      });

  m.def("save_parts",
        [](const std::string& path, const py::object& parts, py::object format, int precision,
           const std::string& units) {
          // A dict {name: Mesh} (in insertion order) or a sequence of (name, Mesh).
          std::vector<std::pair<std::string, Mesh>> owned;
          const py::object items = py::isinstance<py::dict>(parts) ? parts.attr("items")() : parts;
          for (const py::handle item : items) {
            const auto pair = py::reinterpret_borrow<py::sequence>(item);
            if (!py::isinstance<py::sequence>(item) || pair.size() != 2 || !py::isinstance<Mesh>(pair[1]))
              throw py::type_error("save_parts: parts must be a dict {name: Mesh} or a sequence of (name, Mesh)");
            owned.emplace_back(pair[0].cast<std::string>(), pair[1].cast<Mesh>());
          }
          std::vector<MeshPart> refs;
          for (const auto& [name, mesh] : owned) refs.push_back({name, &mesh});
          SaveOptions o;
          o.format = format_arg(format);
          o.precision = precision;
          o.units = units;
          py::gil_scoped_release release;
          save_mesh_parts(refs, path, o);
        },
        py::arg("path"), py::arg("parts"), py::arg("format") = py::none(), py::arg("precision") = 17,
        py::arg("units") = "mm",
        "Write several named meshes as the parts of one file, atomically: parts is a dict "
        "{name: Mesh} or a sequence of (name, Mesh); formats with parts: obj, stl_ascii, 3mf, "
        "gltf, glb. Loading the file gives the union of the parts.");

  m.def("load",
        [](const std::string& path, py::object format, bool weld, double weld_tolerance) {
          LoadOptions o;
          o.format = format_arg(format);
          o.weld_stl = weld;
          o.weld_tolerance = weld_tolerance;
          py::gil_scoped_release release;
          return load_mesh(path, o);
        },
        py::arg("path"), py::arg("format") = py::none(), py::arg("weld") = true,
        py::arg("weld_tolerance") = 0.0,
        "Read a mesh (STL, OBJ, PLY, OFF, 3MF, glTF, GLB); polygons are triangulated.");
  m.def("load_polygons",
        [](const std::string& path) {
          py::gil_scoped_release release;
          return load_polygons(path);
        },
        py::arg("path"), "Read polygon faces as they are (OBJ, OFF, PLY).");
  m.def("triangulate_polygon",
        [](py::handle outer, py::list holes, py::object normal) {
          auto a = pygeom::f64array::ensure(outer);
          if (!a || a.ndim() != 2 || (a.shape(1) != 2 && a.shape(1) != 3))
            throw py::value_error("outer: expected shape (n, 2) or (n, 3), got " +
                                  (a ? pygeom::shape_str(a) : std::string("a non-array")));
          const bool flat = a.shape(1) == 2;
          std::vector<std::vector<vec3>> loops{pygeom::to_points(outer, "outer", true)};
          for (std::size_t i = 0; i < holes.size(); ++i) {
            const std::string name = "holes[" + std::to_string(i) + "]";
            auto h = pygeom::f64array::ensure(holes[i]);
            if (!h || h.ndim() != 2 || h.shape(1) != a.shape(1))
              throw py::value_error(name + ": expected shape (k, " + std::to_string(a.shape(1)) +
                                    ") like outer, got " + (h ? pygeom::shape_str(h) : std::string("a non-array")));
            loops.push_back(pygeom::to_points(holes[i], name.c_str(), true));
          }
          Mesh out;
          if (flat) {
            std::vector<std::vector<vec2>> l2;
            for (const auto& l : loops) {
              auto& d = l2.emplace_back();
              for (const auto& p : l) {
                d.emplace_back(p.x, p.y);
                out.positions.push_back(p);
              }
            }
            out.triangles = triangulate_polygon(l2);
          } else {
            const vec3 n = normal.is_none() ? vec3(0.0) : pygeom::to_vec3(normal, "normal");
            out = triangulate_polygon(loops, n);
          }
          return out;
        },
        py::arg("outer"), py::arg("holes") = py::list(), py::arg("normal") = py::none(),
        "Triangulate a polygon with holes (constrained Delaunay). outer (n, 2) or (n, 3); "
        "holes: list of (k, 2|3) arrays (islands inside holes are loops too). Returns a Mesh "
        "over the loops' points concatenated (2D input gets z = 0), counter-clockwise "
        "(facing +z, or along the plane normal in 3D).");
}
