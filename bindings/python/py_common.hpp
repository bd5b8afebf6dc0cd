#pragma once
// Helpers shared by the bind_<module>.cpp files: numpy conversions with shape
// checks that name the argument, and the error translation.

#include <charconv>
#include <cstddef>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/operators.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <geom/core/types.hpp>

namespace pygeom {

namespace py = pybind11;
using f64array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Shape as text, "(3, 2)".
std::string shape_str(const py::array& a);

/// A number in messages: the shortest text that reads back as v (0.1, not
/// 0.100000 or 0.10000000000000001).
inline std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// An integer argument (a Python int or a numpy integer; not a float such
/// as 2.5 or NaN). @throws TypeError, or ValueError when it does not fit
/// in 64 bits, naming `name`.
long long to_integer(const py::handle& obj, const char* name);

/// (n, 3) float64 array → vec3s; (n, 2) is accepted with z = 0 when allow2d.
/// @throws ValueError naming `name` and the shape received.
std::vector<geom::vec3> to_points(const py::handle& obj, const char* name,
                                  bool allow2d = false);
/// A single point from any length-3 sequence.
geom::vec3 to_vec3(const py::handle& obj, const char* name);
/// vec3s → (n, 3) float64 array; takes ownership without copying.
py::array_t<double> from_points(std::vector<geom::vec3>&& pts);
/// A vector of doubles → (n,) array without copying.
py::array_t<double> from_doubles(std::vector<double>&& v);
/// vec3 → (3,) array.
py::array_t<double> from_vec3(const geom::vec3& p);

/// A numpy array that owns a moved std::vector (no copy).
template <class T>
py::array_t<T> adopt(std::vector<T>&& v, std::vector<py::ssize_t> shape) {
  auto* heap = new std::vector<T>(std::move(v));
  py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, heap->data(), owner);
}

}  // namespace pygeom
