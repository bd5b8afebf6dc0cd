// Python bindings of the core module: Interval and Box3.

#include <geom/core/box.hpp>
#include <geom/core/interval.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using geom::Box3;
using geom::Interval;

namespace {

std::string repr(const Interval& i) {
  if (i.is_empty()) return "Interval.empty()";
  return "Interval(" + pygeom::num(i.lo) + ", " + pygeom::num(i.hi) + ")";
}

std::string repr(const Box3& b) {
  if (b.is_empty()) return "Box3.empty()";
  const auto v = [](const geom::vec3& p) {
    return "[" + pygeom::num(p.x) + ", " + pygeom::num(p.y) + ", " + pygeom::num(p.z) + "]";
  };
  return "Box3(" + v(b.min) + ", " + v(b.max) + ")";
}

}  // namespace

void bind_core(py::module_& m) {
  py::class_<Interval>(m, "Interval",
                       "Closed interval [lo, hi] with conservative (outward-rounded) "
                       "arithmetic. The empty interval has lo > hi.")
      .def(py::init<>())
      .def(py::init<double>(), py::arg("value"))
      .def(py::init([](double lo, double hi) {
             if (!(lo <= hi) && !(std::isinf(lo) && std::isinf(hi)))
               throw py::value_error("Interval: expected lo <= hi, got lo=" +
                                     pygeom::num(lo) + " > hi=" + pygeom::num(hi));
             return Interval(lo, hi);
           }),
           py::arg("lo"), py::arg("hi"))
      .def_static("empty", &Interval::empty)
      .def_static("whole", &Interval::whole)
      .def_readonly("lo", &Interval::lo)
      .def_readonly("hi", &Interval::hi)
      .def_property_readonly("width", &Interval::width)
      .def_property_readonly("mid", &Interval::mid)
      .def("is_empty", &Interval::is_empty)
      .def("contains",
           [](const Interval& i, py::object v) -> py::object {
             if (py::isinstance<Interval>(v)) return py::bool_(i.contains(v.cast<Interval>()));
             auto a = pygeom::f64array::ensure(v);
             if (!a) throw py::value_error("Interval.contains: expected a number, array or Interval");
             py::array_t<bool> out(a.request().shape);
             const double* p = a.data();
             bool* o = out.mutable_data();
             for (py::ssize_t k = 0; k < a.size(); ++k) o[k] = i.contains(p[k]);
             if (a.ndim() == 0) return py::bool_(o[0]);
             return py::object(std::move(out));
           },
           py::arg("value"), "True where value (a number, array or Interval) lies inside.")
      .def(-py::self)
      .def(py::self + py::self).def(py::self - py::self)
      .def(py::self * py::self).def(py::self / py::self)
      .def(py::self + double()).def(py::self - double())
      .def(py::self * double()).def(py::self / double())
      .def(double() + py::self).def(double() - py::self)
      .def(double() * py::self).def(double() / py::self)
      .def(py::self == py::self)
      .def("__abs__", [](const Interval& i) { return geom::abs(i); })
      .def("__pow__", [](const Interval& i, double p) { return geom::pow(i, p); })
      .def("abs", [](const Interval& i) { return geom::abs(i); })
      .def("square", [](const Interval& i) { return geom::square(i); })
      .def("sqrt", [](const Interval& i) { return geom::sqrt(i); })
      .def("exp", [](const Interval& i) { return geom::exp(i); })
      .def("log", [](const Interval& i) { return geom::log(i); })
      .def("sin", [](const Interval& i) { return geom::sin(i); })
      .def("cos", [](const Interval& i) { return geom::cos(i); })
      .def("pow", [](const Interval& i, double p) { return geom::pow(i, p); }, py::arg("exponent"))
      .def("min", [](const Interval& a, const Interval& b) { return geom::min(a, b); })
      .def("max", [](const Interval& a, const Interval& b) { return geom::max(a, b); })
      .def("hull", [](const Interval& a, const Interval& b) { return geom::hull(a, b); })
      .def("intersect", [](const Interval& a, const Interval& b) { return geom::intersect(a, b); })
      .def("__iter__", [](const Interval& i) { return py::iter(py::make_tuple(i.lo, i.hi)); })
      .def("__repr__", [](const Interval& i) { return repr(i); })
      .def("__bool__", [](const Interval&) -> bool {
        throw py::type_error("the truth value of an Interval is ambiguous; "
                             "use contains(), lo or hi");
      });
  py::implicitly_convertible<double, Interval>();

  py::class_<Box3>(m, "Box3", "Axis-aligned box [min, max]; Box3() is empty.")
      .def(py::init<>())
      .def(py::init([](py::handle lo, py::handle hi) {
             const auto a = pygeom::to_vec3(lo, "lo"), b = pygeom::to_vec3(hi, "hi");
             for (int k = 0; k < 3; ++k)
               if (std::isnan(a[k]) || std::isnan(b[k]))
                 throw py::value_error("Box3: coordinates must not be NaN");
             return Box3(a, b);
           }),
           py::arg("lo"), py::arg("hi"))
      .def_static("empty", &Box3::empty)
      .def_static("everything", &Box3::everything)
      .def_static("from_points",
                  [](py::handle pts) {
                    Box3 b;
                    for (const auto& p : pygeom::to_points(pts, "points")) b.expand(p);
                    return b;
                  },
                  py::arg("points"), "Bounding box of an (n, 3) array.")
      .def_property_readonly("min", [](const Box3& b) { return pygeom::from_vec3(b.min); })
      .def_property_readonly("max", [](const Box3& b) { return pygeom::from_vec3(b.max); })
      .def_property_readonly("center", [](const Box3& b) { return pygeom::from_vec3(b.center()); })
      .def_property_readonly("size", [](const Box3& b) { return pygeom::from_vec3(b.size()); })
      .def_property_readonly("volume", &Box3::volume)
      .def_property_readonly("diagonal", &Box3::diagonal)
      .def("is_empty", &Box3::is_empty)
      .def("is_finite", &Box3::is_finite)
      .def("expanded",
           [](const Box3& b, py::handle pts) {
             Box3 r = b;
             auto a = pygeom::f64array::ensure(pts);
             if (a && a.ndim() == 1) {
               r.expand(pygeom::to_vec3(pts, "points"));
             } else {
               for (const auto& p : pygeom::to_points(pts, "points")) r.expand(p);
             }
             return r;
           },
           py::arg("points"), "A new box that also contains a point (3,) or points (n, 3).")
      .def("padded", &Box3::padded, py::arg("distance"))
      .def("contains",
           [](const Box3& b, py::handle pts) -> py::object {
             auto a = pygeom::f64array::ensure(pts);
             if (a && a.ndim() == 1) return py::bool_(b.contains(pygeom::to_vec3(pts, "points")));
             const auto v = pygeom::to_points(pts, "points");
             py::array_t<bool> out(static_cast<py::ssize_t>(v.size()));
             bool* o = out.mutable_data();
             for (std::size_t k = 0; k < v.size(); ++k) o[k] = b.contains(v[k]);
             return py::object(std::move(out));
           },
           py::arg("points"), "Whether a point (3,) lies inside, or an (n,) bool array for (n, 3).")
      .def("contains_box", [](const Box3& a, const Box3& b) { return a.contains(b); })
      .def("intersects", &Box3::intersects)
      .def("__or__", [](const Box3& a, const Box3& b) { return unite(a, b); })
      .def("__and__", [](const Box3& a, const Box3& b) { return intersection(a, b); })
      .def(py::self == py::self)
      .def("to_array",
           [](const Box3& b) {
             py::array_t<double> a({2, 3});
             auto m = a.mutable_unchecked<2>();
             for (int k = 0; k < 3; ++k) {
               m(0, k) = b.min[k];
               m(1, k) = b.max[k];
             }
             return a;
           },
           "The (2, 3) array [min, max].")
      .def("__repr__", [](const Box3& b) { return repr(b); });
}
