// libgeom._core: the compiled part of the Python package. Module bindings are
// in bind_<module>.cpp and registered from the generated py_modules.inc.
#include <cstring>
#include <string>

#include <geom/core/error.hpp>
#include <geom/core/version.hpp>

#include "py_common.hpp"

namespace py = pybind11;

#define LIBGEOM_PY_MODULE(name) void bind_##name(py::module_&);
#include "py_modules.inc"
#undef LIBGEOM_PY_MODULE

namespace pygeom {

long long to_integer(const py::handle& obj, const char* name) {
  // (PyNumber_Index accepts what can stand for an integer exactly: int,
  // numpy integers, objects with __index__; not floats.)
  PyObject* index = PyNumber_Index(obj.ptr());
  if (!index) {
    PyErr_Clear();
    throw py::type_error(std::string(name) + " must be an integer, got " + std::string(py::repr(obj)));
  }
  int overflow = 0;
  const long long v = PyLong_AsLongLongAndOverflow(index, &overflow);
  Py_DECREF(index);
  if (overflow != 0) throw py::value_error(std::string(name) + " is out of range: " + std::string(py::repr(obj)));
  return v;
}

std::string shape_str(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

std::vector<geom::vec3> to_points(const py::handle& obj, const char* name, bool allow2d) {
  auto a = f64array::ensure(obj);
  if (!a) throw py::value_error(std::string(name) + ": expected an (n, 3) array of numbers");
  const bool ok = a.ndim() == 2 && (a.shape(1) == 3 || (allow2d && a.shape(1) == 2));
  if (!ok)
    throw py::value_error(std::string(name) + ": expected shape (n, 3)" +
                          (allow2d ? " or (n, 2)" : "") + ", got " + shape_str(a));
  const auto n = static_cast<std::size_t>(a.shape(0));
  const auto d = static_cast<std::size_t>(a.shape(1));
  std::vector<geom::vec3> out(n, geom::vec3(0.0));
  const double* p = a.data();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < d; ++k) out[i][static_cast<int>(k)] = p[i * d + k];
  return out;
}

geom::vec3 to_vec3(const py::handle& obj, const char* name) {
  auto a = f64array::ensure(obj);
  if (!a || a.size() != 3)
    throw py::value_error(std::string(name) + ": expected 3 numbers, got " +
                          (a ? shape_str(a) : std::string(py::str(py::type::of(obj)))));
  return {a.data()[0], a.data()[1], a.data()[2]};
}

py::array_t<double> from_points(std::vector<geom::vec3>&& pts) {
  static_assert(sizeof(geom::vec3) == 3 * sizeof(double));
  const auto n = static_cast<py::ssize_t>(pts.size());
  auto* heap = new std::vector<geom::vec3>(std::move(pts));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<geom::vec3>*>(p); });
  return py::array_t<double>({n, py::ssize_t{3}},
                             reinterpret_cast<const double*>(heap->data()), owner);
}

py::array_t<double> from_doubles(std::vector<double>&& v) {
  const auto n = static_cast<py::ssize_t>(v.size());
  return adopt(std::move(v), {n});
}

py::array_t<double> from_vec3(const geom::vec3& p) {
  py::array_t<double> a(3);
  auto m = a.mutable_unchecked<1>();
  for (int i = 0; i < 3; ++i) m(i) = p[i];
  return a;
}

}  // namespace pygeom

PYBIND11_MODULE(_core, m) {
  m.doc() = "libgeom compiled core";
  m.attr("__version__") = geom::version();
  m.def("build_info", &geom::build_info,
        "Versions of libgeom and of the libraries it was built with.");

  // Error mapping (STYLE.md): invalid input → ValueError, files → OSError,
  // everything else → libgeom.GeomError (with subclass Cancelled).
  // The exception types live as long as the interpreter: deliberately leaked.
  static PyObject* geom_error =
      PyErr_NewException("libgeom.GeomError", PyExc_RuntimeError, nullptr);
  static PyObject* cancelled = PyErr_NewException("libgeom.Cancelled", geom_error, nullptr);
  m.attr("GeomError") = py::handle(geom_error);
  m.attr("Cancelled") = py::handle(cancelled);
  py::register_exception_translator([](std::exception_ptr p) {
    // (A message may quote bytes of a malformed file that are not UTF-8:
    // they are escaped, PyErr_SetString would raise UnicodeDecodeError.)
    const auto set = [](PyObject* type, const char* what) {
      PyObject* text = PyUnicode_DecodeUTF8(what, static_cast<Py_ssize_t>(std::strlen(what)), "backslashreplace");
      if (!text) return;  // (the decoding error is then the one raised)
      PyErr_SetObject(type, text);
      Py_DECREF(text);
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const geom::Error& e) {
      switch (e.code()) {
        case geom::ErrorCode::InvalidArgument:
        case geom::ErrorCode::DomainError:
        case geom::ErrorCode::InvalidTopology:
          set(PyExc_ValueError, e.what());
          break;
        case geom::ErrorCode::Io:
          set(PyExc_OSError, e.what());
          break;
        case geom::ErrorCode::Cancelled:
          set(cancelled, e.what());
          break;
        default:
          set(geom_error, e.what());
      }
    }
  });

#define LIBGEOM_PY_MODULE(name) bind_##name(m);
#include "py_modules.inc"
#undef LIBGEOM_PY_MODULE
}
