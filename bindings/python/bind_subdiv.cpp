// Python bindings of the subdiv module: libgeom.SubdivisionSurface.
#include <cmath>
#include <sstream>
#include <string>
#include <utility>

#include <geom/mesh/mesh.hpp>
#include <geom/subdiv/cage_io.hpp>
#include <geom/subdiv/subdivision_surface.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using geom::index_t;
using geom::SubdivCage;
using geom::SubdivisionSurface;
using geom::SubdivOptions;
using geom::vec3;

namespace {

using i64array = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

template <class E, std::size_t N>
E parse_enum(const std::string& value, const char* arg, const std::pair<const char*, E> (&names)[N]) {
  std::string known;
  for (const auto& [name, e] : names) {
    if (value == name) return e;
    known += (known.empty() ? "'" : ", '") + std::string(name) + "'";
  }
  throw py::value_error(std::string(arg) + ": expected one of " + known + ", got '" + value + "'");
}

template <class E, std::size_t N>
const char* enum_name(E e, const std::pair<const char*, E> (&names)[N]) {
  for (const auto& [name, v] : names)
    if (v == e) return name;
  return "?";
}

const std::pair<const char*, geom::SubdivScheme> kSchemes[] = {{"catmark", geom::SubdivScheme::CatmullClark},
                                                               {"loop", geom::SubdivScheme::Loop},
                                                               {"bilinear", geom::SubdivScheme::Bilinear}};
const std::pair<const char*, geom::BoundaryInterpolation> kBoundaries[] = {
    {"none", geom::BoundaryInterpolation::None},
    {"edge_only", geom::BoundaryInterpolation::EdgeOnly},
    {"edge_and_corner", geom::BoundaryInterpolation::EdgeAndCorner}};
const std::pair<const char*, geom::UvInterpolation> kUv[] = {{"none", geom::UvInterpolation::None},
                                                             {"corners_only", geom::UvInterpolation::CornersOnly},
                                                             {"corners_plus1", geom::UvInterpolation::CornersPlus1},
                                                             {"corners_plus2", geom::UvInterpolation::CornersPlus2},
                                                             {"boundaries", geom::UvInterpolation::Boundaries},
                                                             {"all", geom::UvInterpolation::All}};
const std::pair<const char*, geom::CreaseMethod> kCrease[] = {{"uniform", geom::CreaseMethod::Uniform},
                                                              {"chaikin", geom::CreaseMethod::Chaikin}};
const std::pair<const char*, geom::TriangleRule> kTri[] = {{"catmark", geom::TriangleRule::CatmullClark},
                                                           {"smooth", geom::TriangleRule::Smooth}};

index_t to_index(std::int64_t v, const char* arg) {
  if (v < 0 || v > static_cast<std::int64_t>(UINT32_MAX - 1))
    throw py::value_error(std::string(arg) + ": indices must be in [0, 2^32 - 1), got " + std::to_string(v));
  return static_cast<index_t>(v);
}

std::vector<index_t> to_indices(const py::handle& obj, const char* arg) {
  auto a = i64array::ensure(obj);
  if (!a || a.ndim() != 1)
    throw py::value_error(std::string(arg) + ": expected a 1-D array of integers, got " +
                          (a ? pygeom::shape_str(a) : std::string(py::str(py::type::of(obj)))));
  std::vector<index_t> out(static_cast<std::size_t>(a.size()));
  for (py::ssize_t i = 0; i < a.size(); ++i) out[static_cast<std::size_t>(i)] = to_index(a.data()[i], arg);
  return out;
}

// faces: list of index lists, an (m, k) integer array, or (face_sizes, indices).
void parse_faces(const py::handle& faces, SubdivCage& c) {
  if (py::isinstance<py::tuple>(faces)) {
    auto t = faces.cast<py::tuple>();
    if (t.size() != 2)
      throw py::value_error("faces: a tuple must be (face_sizes, indices), got a tuple of " +
                            std::to_string(t.size()));
    c.face_sizes = to_indices(t[0], "faces[0] (face_sizes)");
    c.face_indices = to_indices(t[1], "faces[1] (indices)");
    return;
  }
  if (py::isinstance<py::array>(faces)) {
    auto a = i64array::ensure(faces);
    if (!a || a.ndim() != 2)
      throw py::value_error("faces: expected an (m, k) integer array, a list of index lists or (face_sizes, "
                            "indices), got an array of shape " +
                            (a ? pygeom::shape_str(a) : std::string("?")));
    const auto m = static_cast<std::size_t>(a.shape(0)), k = static_cast<std::size_t>(a.shape(1));
    c.face_sizes.assign(m, static_cast<index_t>(k));
    c.face_indices.resize(m * k);
    for (std::size_t i = 0; i < m * k; ++i) c.face_indices[i] = to_index(a.data()[i], "faces");
    return;
  }
  if (!py::isinstance<py::sequence>(faces) || py::isinstance<py::str>(faces))
    throw py::value_error("faces: expected a list of index lists, an (m, k) integer array or (face_sizes, "
                          "indices), got " +
                          std::string(py::str(py::type::of(faces))));
  std::size_t f = 0;
  for (const auto& face : faces.cast<py::sequence>()) {
    auto a = i64array::ensure(face);
    if (!a || a.ndim() != 1)
      throw py::value_error("faces[" + std::to_string(f) + "]: expected a list of vertex indices");
    c.face_sizes.push_back(static_cast<index_t>(a.size()));
    for (py::ssize_t i = 0; i < a.size(); ++i) c.face_indices.push_back(to_index(a.data()[i], "faces"));
    ++f;
  }
}

std::vector<std::vector<double>> rows(const py::handle& obj, const char* arg, py::ssize_t cols) {
  auto a = pygeom::f64array::ensure(obj);
  if (a && a.size() == 0) return {};
  if (!a || a.ndim() != 2 || a.shape(1) != cols)
    throw py::value_error(std::string(arg) + ": expected shape (n, " + std::to_string(cols) + "), got " +
                          (a ? pygeom::shape_str(a) : std::string(py::str(py::type::of(obj)))));
  std::vector<std::vector<double>> out(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (py::ssize_t k = 0; k < cols; ++k) out[static_cast<std::size_t>(i)].push_back(a.data()[i * cols + k]);
  return out;
}

index_t whole_index(double v, const char* arg) {
  if (!(v >= 0.0) || v != std::floor(v) || v > 4294967294.0)
    throw py::value_error(std::string(arg) + ": vertex indices must be non-negative integers, got " +
                          pygeom::num(v));
  return static_cast<index_t>(v);
}

SubdivOptions make_options(const std::string& scheme, const std::string& boundary, const std::string& uv,
                           const std::string& crease_method, const std::string& triangle_rule, int isolation) {
  SubdivOptions o;
  o.scheme = parse_enum(scheme, "scheme", kSchemes);
  o.boundary = parse_enum(boundary, "boundary", kBoundaries);
  o.uv_interpolation = parse_enum(uv, "uv_interpolation", kUv);
  o.crease_method = parse_enum(crease_method, "crease_method", kCrease);
  o.triangle_rule = parse_enum(triangle_rule, "triangle_rule", kTri);
  o.isolation_level = isolation;
  return o;
}

void add_tags(SubdivCage& c, const py::object& creases, const py::object& corners, const py::object& holes) {
  if (!creases.is_none())
    for (const auto& r : rows(creases, "creases", 3))
      c.creases.push_back({whole_index(r[0], "creases"), whole_index(r[1], "creases"), r[2]});
  if (!corners.is_none())
    for (const auto& r : rows(corners, "corners", 2)) c.corners.push_back({whole_index(r[0], "corners"), r[1]});
  if (!holes.is_none()) c.holes = to_indices(holes, "holes");
}

void add_uvs(SubdivCage& c, const py::object& uvs, const py::object& uv_faces) {
  if (uvs.is_none()) {
    if (!uv_faces.is_none()) throw py::value_error("uv_faces: given without uvs");
    return;
  }
  for (const auto& r : rows(uvs, "uvs", 2)) c.uvs.push_back({r[0], r[1]});
  if (uv_faces.is_none()) {
    if (c.uvs.size() != c.positions.size())
      throw py::value_error("uvs: without uv_faces, expected one uv per vertex (" + std::to_string(c.positions.size()) +
                            "), got " + std::to_string(c.uvs.size()));
    c.uv_indices = c.face_indices;
  } else {
    SubdivCage tmp;
    parse_faces(uv_faces, tmp);
    if (tmp.face_sizes != c.face_sizes)
      throw py::value_error("uv_faces: must have the same face sizes as faces");
    c.uv_indices = std::move(tmp.face_indices);
  }
}

std::string repr(const SubdivisionSurface& s) {
  std::ostringstream o;
  o << "SubdivisionSurface(scheme='" << enum_name(s.options().scheme, kSchemes) << "', vertices=" << s.num_vertices()
    << ", faces=" << s.num_faces() << ", edges=" << s.num_edges() << ", creases=" << s.cage().creases.size()
    << ", corners=" << s.cage().corners.size() << ", boundary='" << enum_name(s.options().boundary, kBoundaries)
    << "')";
  return o.str();
}

py::array_t<std::int64_t> index_array(const std::vector<index_t>& v) {
  std::vector<std::int64_t> w(v.begin(), v.end());
  const auto n = static_cast<py::ssize_t>(w.size());
  return pygeom::adopt(std::move(w), {n});
}

// geom::Mesh as a Python object: the mesh module's Mesh class (bind_mesh.cpp,
// registered first) when it is bound, otherwise a minimal class with the same
// vertices / faces / normals / uvs properties.
void register_fallback_mesh(py::module_& m) {
  if (py::detail::get_type_info(typeid(geom::Mesh))) return;
  py::class_<geom::Mesh>(m, "Mesh", "Indexed triangle mesh (vertices (n, 3), faces (m, 3)).")
      .def_property_readonly("vertices", [](const geom::Mesh& x) { return pygeom::from_points(std::vector<vec3>(x.positions)); })
      .def_property_readonly("faces",
                             [](const geom::Mesh& x) {
                               std::vector<std::int64_t> f;
                               f.reserve(x.triangles.size() * 3);
                               for (const auto& t : x.triangles) f.insert(f.end(), t.begin(), t.end());
                               return pygeom::adopt(std::move(f), {static_cast<py::ssize_t>(x.triangles.size()), 3});
                             })
      .def_property_readonly("normals",
                             [](const geom::Mesh& x) -> py::object {
                               if (!x.has_normals()) return py::none();
                               return pygeom::from_points(std::vector<vec3>(x.normals));
                             })
      .def_property_readonly("uvs",
                             [](const geom::Mesh& x) -> py::object {
                               if (!x.has_uvs()) return py::none();
                               std::vector<double> u;
                               for (const auto& p : x.uvs) u.insert(u.end(), {p.x, p.y});
                               return pygeom::adopt(std::move(u), {static_cast<py::ssize_t>(x.uvs.size()), 2});
                             })
      .def("__repr__", [](const geom::Mesh& x) {
        return "Mesh(vertices=" + std::to_string(x.num_vertices()) + ", triangles=" + std::to_string(x.num_triangles()) +
               ")";
      });
}

}  // namespace

void bind_subdiv(py::module_& m) {
  register_fallback_mesh(m);
  py::class_<SubdivisionSurface>(
      m, "SubdivisionSurface",
      "Subdivision surface (Catmull-Clark, Loop or bilinear; OpenSubdiv) over a polygon control cage, with "
      "creases, corners and holes. Immutable.\n\n"
      "vertices: (n, 3); faces: a list of index lists, an (m, k) integer array, or (face_sizes, indices); "
      "creases: (c, 3) rows (v0, v1, sharpness), sharpness >= 10 (or inf) infinitely sharp; corners: (k, 2) "
      "rows (vertex, sharpness); holes: face indices; uvs: (t, 2) with uv_faces shaped like faces (or one uv "
      "per vertex without uv_faces).")
      .def(py::init([](py::handle vertices, py::handle faces, const std::string& scheme, py::object creases,
                       py::object corners, const std::string& boundary, py::object holes, py::object uvs,
                       py::object uv_faces, const std::string& uv_interpolation, const std::string& crease_method,
                       const std::string& triangle_rule, int isolation_level) {
             SubdivCage c;
             c.positions = pygeom::to_points(vertices, "vertices");
             parse_faces(faces, c);
             add_tags(c, creases, corners, holes);
             add_uvs(c, uvs, uv_faces);
             const auto o =
                 make_options(scheme, boundary, uv_interpolation, crease_method, triangle_rule, isolation_level);
             py::gil_scoped_release release;
             return SubdivisionSurface(std::move(c), o);
           }),
           py::arg("vertices"), py::arg("faces"), py::arg("scheme") = "catmark", py::arg("creases") = py::none(),
           py::arg("corners") = py::none(), py::arg("boundary") = "edge_and_corner", py::arg("holes") = py::none(),
           py::arg("uvs") = py::none(), py::arg("uv_faces") = py::none(),
           py::arg("uv_interpolation") = "corners_plus1", py::arg("crease_method") = "uniform",
           py::arg("triangle_rule") = "catmark", py::arg("isolation_level") = 6)
      .def_static(
          "from_mesh",
          [](const geom::Mesh& mesh, const std::string& scheme, const std::string& boundary, py::object creases,
             py::object corners) {
            SubdivCage c = SubdivCage::from_mesh(mesh);
            add_tags(c, creases, corners, py::none());
            return SubdivisionSurface(std::move(c),
                                      make_options(scheme, boundary, "corners_plus1", "uniform", "catmark", 6));
          },
          py::arg("mesh"), py::arg("scheme") = "catmark", py::arg("boundary") = "edge_and_corner",
          py::arg("creases") = py::none(), py::arg("corners") = py::none(), "The cage of a triangle Mesh.")
      .def_static(
          "from_file",
          [](const std::string& path, const std::string& scheme, const std::string& boundary, py::object creases,
             py::object corners) {
            SubdivCage c = geom::load_cage(path);
            add_tags(c, creases, corners, py::none());
            return SubdivisionSurface(std::move(c),
                                      make_options(scheme, boundary, "corners_plus1", "uniform", "catmark", 6));
          },
          py::arg("path"), py::arg("scheme") = "catmark", py::arg("boundary") = "edge_and_corner",
          py::arg("creases") = py::none(), py::arg("corners") = py::none(),
          "The cage of a polygon file (OBJ, OFF, PLY), faces kept as they are; vertices at equal positions are "
          "welded and uvs become face-varying. OBJ may carry OpenSubdiv tags (t crease/corner/hole); creases and "
          "corners given here are added to those.")
      .def_property_readonly("vertices",
                             [](const SubdivisionSurface& s) { return pygeom::from_points(std::vector<vec3>(s.cage().positions)); })
      .def_property_readonly("face_sizes", [](const SubdivisionSurface& s) { return index_array(s.cage().face_sizes); })
      .def_property_readonly("face_indices",
                             [](const SubdivisionSurface& s) { return index_array(s.cage().face_indices); })
      .def_property_readonly("creases",
                             [](const SubdivisionSurface& s) {
                               std::vector<double> v;
                               for (const auto& c : s.cage().creases) v.insert(v.end(), {double(c.v0), double(c.v1), c.sharpness});
                               return pygeom::adopt(std::move(v), {static_cast<py::ssize_t>(s.cage().creases.size()), 3});
                             },
                             "(c, 3) rows (v0, v1, sharpness).")
      .def_property_readonly("corners",
                             [](const SubdivisionSurface& s) {
                               std::vector<double> v;
                               for (const auto& c : s.cage().corners) v.insert(v.end(), {double(c.vertex), c.sharpness});
                               return pygeom::adopt(std::move(v), {static_cast<py::ssize_t>(s.cage().corners.size()), 2});
                             },
                             "(k, 2) rows (vertex, sharpness).")
      .def_property_readonly("scheme", [](const SubdivisionSurface& s) { return enum_name(s.options().scheme, kSchemes); })
      .def_property_readonly("boundary",
                             [](const SubdivisionSurface& s) { return enum_name(s.options().boundary, kBoundaries); })
      .def_property_readonly("num_vertices", &SubdivisionSurface::num_vertices)
      .def_property_readonly("num_faces", &SubdivisionSurface::num_faces)
      .def_property_readonly("num_edges", &SubdivisionSurface::num_edges)
      .def("is_native_face", &SubdivisionSurface::is_native_face, py::arg("face"),
           "Whether the face is a single (u, v) patch (a quad, or a triangle under Loop).")
      .def("refined_face_count", &SubdivisionSurface::refined_face_count, py::arg("level"),
           "Faces after `level` uniform refinements (for sizing a job before running it).")
      .def(
          "refine",
          [](const SubdivisionSurface& s, int level, bool limit, bool uvs) {
            geom::Mesh out;
            {
              py::gil_scoped_release release;
              out = s.refine(level, {.limit = limit, .uvs = uvs});
            }
            return out;
          },
          py::arg("level"), py::arg("limit") = false, py::arg("uvs") = true,
          "Uniform refinement to `level` as a triangle Mesh (quads split (a, b, c) + (a, c, d)); limit=True "
          "moves the vertices onto the limit surface and adds limit normals.")
      .def(
          "refine_polygons",
          [](const SubdivisionSurface& s, int level, bool limit) {
            geom::PolygonMesh p;
            {
              py::gil_scoped_release release;
              p = s.refine_polygons(level, {.limit = limit, .uvs = false});
            }
            return py::make_tuple(pygeom::from_points(std::move(p.positions)), index_array(p.face_sizes),
                                  index_array(p.face_indices));
          },
          py::arg("level"), py::arg("limit") = false,
          "Uniform refinement as polygons: (vertices (n, 3), face_sizes (f,), face_indices (sum,)).")
      .def(
          "refine_cage",
          [](const SubdivisionSurface& s, int level) {
            py::gil_scoped_release release;
            return SubdivisionSurface(s.refine_cage(level), s.options());
          },
          py::arg("level"),
          "The surface over the cage refined `level` times, with the decayed creases: the same limit surface.")
      .def(
          "limit_points",
          [](const SubdivisionSurface& s, py::handle face_ids, py::handle u, py::handle v, py::object corners,
             bool derivatives) -> py::tuple {
            const auto faces = to_indices(face_ids, "face_ids");
            auto ua = pygeom::f64array::ensure(u), va = pygeom::f64array::ensure(v);
            const auto n = static_cast<py::ssize_t>(faces.size());
            if (!ua || ua.ndim() != 1 || ua.size() != n)
              throw py::value_error("u: expected shape (" + std::to_string(n) + ",) like face_ids, got " +
                                    (ua ? pygeom::shape_str(ua) : std::string("a non-numeric value")));
            if (!va || va.ndim() != 1 || va.size() != n)
              throw py::value_error("v: expected shape (" + std::to_string(n) + ",) like face_ids, got " +
                                    (va ? pygeom::shape_str(va) : std::string("a non-numeric value")));
            std::vector<index_t> cs;
            if (!corners.is_none()) {
              cs = to_indices(corners, "corners");
              if (cs.size() != faces.size())
                throw py::value_error("corners: expected shape (" + std::to_string(n) + ",) like face_ids, got (" +
                                      std::to_string(cs.size()) + ",)");
            }
            const auto sz = faces.size();
            std::vector<vec3> p(sz), nrm(sz), du, dv;
            if (derivatives) du.resize(sz), dv.resize(sz);
            {
              py::gil_scoped_release release;
              s.evaluate_limit(faces, std::span<const double>(ua.data(), sz), std::span<const double>(va.data(), sz),
                               {p, du, dv, nrm}, cs);
            }
            if (derivatives)
              return py::make_tuple(pygeom::from_points(std::move(p)), pygeom::from_points(std::move(nrm)),
                                    pygeom::from_points(std::move(du)), pygeom::from_points(std::move(dv)));
            return py::make_tuple(pygeom::from_points(std::move(p)), pygeom::from_points(std::move(nrm)));
          },
          py::arg("face_ids"), py::arg("u"), py::arg("v"), py::arg("corners") = py::none(),
          py::arg("derivatives") = false,
          "Limit positions and unit normals at (face_ids[i], u[i], v[i]) (sub-face corners[i] of a non-native "
          "face); with derivatives=True also d/du and d/dv. Returns (positions, normals[, du, dv]), each (n, 3).")
      .def(
          "tessellate",
          [](const SubdivisionSurface& s, int per_face) {
            geom::Mesh out;
            {
              py::gil_scoped_release release;
              out = s.tessellate(per_face);
            }
            return out;
          },
          py::arg("per_face") = 8,
          "Crack-free triangle Mesh of the limit surface, per_face segments along every cage edge, with limit "
          "normals.")
#ifdef LIBGEOM_HAS_surface
      .def(
          "regular_patches",
          [](const SubdivisionSurface& s) {
            std::vector<geom::RegularPatch> patches;
            {
              py::gil_scoped_release release;
              patches = s.regular_patches();
            }
            const bool bound = py::detail::get_type_info(typeid(geom::BSplineSurface)) != nullptr;
            py::list out;
            for (auto& p : patches) {
              if (bound) {
                out.append(py::make_tuple(p.face, py::cast(std::move(p.surface))));
              } else {
                std::vector<double> g;
                for (const auto& q : p.surface.control_grid()) g.insert(g.end(), {q.x, q.y, q.z});
                out.append(py::make_tuple(p.face, pygeom::adopt(std::move(g), {4, 4, 3})));
              }
            }
            return out;
          },
          "The regular faces (Catmull-Clark) as bicubic B-spline patches: a list of (face, BSplineSurface) with "
          "a 4x4 control grid and uniform knots -3..4, so that the domain [0, 1]^2 is the face's (u, v).")
#endif
      .def("__repr__", [](const SubdivisionSurface& s) { return repr(s); });
}
