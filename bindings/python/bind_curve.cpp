// Python bindings of the curve module: BezierCurve, BSplineCurve, conics,
// fitting and the basis functions. Batch evaluators take the numpy buffer
// directly, release the GIL and write into the returned array (no copy).
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

#include <geom/curve/basis.hpp>
#include <geom/curve/bezier_curve.hpp>
#include <geom/curve/bspline_curve.hpp>
#include <geom/curve/conics.hpp>
#include <geom/curve/fitting.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using namespace geom;
using pygeom::f64array;

namespace {

std::vector<double> to_doubles(const py::handle& obj, const char* name) {
  auto a = f64array::ensure(obj);
  if (!a || a.ndim() != 1)
    throw py::value_error(std::string(name) + ": expected a 1-d array of numbers, got " +
                          (a ? pygeom::shape_str(a) : std::string(py::str(py::type::of(obj)))));
  return {a.data(), a.data() + a.size()};
}

std::optional<std::vector<double>> opt_doubles(const py::object& obj, const char* name) {
  if (obj.is_none()) return std::nullopt;
  return to_doubles(obj, name);
}

mat4 to_mat4(const py::handle& obj) {
  auto a = f64array::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error("matrix: expected shape (4, 4), got " + (a ? pygeom::shape_str(a) : std::string("?")));
  mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = a.data()[r * 4 + c];  // numpy row-major, GLM column-major
  return m;
}

vec2 to_vec2(const py::handle& obj, const char* name) {
  auto a = f64array::ensure(obj);
  if (!a || a.size() != 2)
    throw py::value_error(std::string(name) + ": expected 2 numbers, got " + (a ? pygeom::shape_str(a) : std::string("?")));
  return {a.data()[0], a.data()[1]};
}

// Output array with shape in_shape + extra, written through a vec3 span.
py::array_t<double> alloc_points(const py::array& in, std::vector<py::ssize_t> extra) {
  std::vector<py::ssize_t> shape(in.shape(), in.shape() + in.ndim());
  shape.insert(shape.end(), extra.begin(), extra.end());
  return py::array_t<double>(shape);
}

template <class C>
py::object evaluate_any(const C& c, const py::object& t, bool parallel) {
  if (py::isinstance<py::float_>(t) || py::isinstance<py::int_>(t))
    return pygeom::from_vec3(c.evaluate(t.cast<double>()));
  auto a = f64array::ensure(t);
  if (!a) throw py::value_error("t: expected a number or an array of numbers");
  if (a.ndim() == 0) return pygeom::from_vec3(c.evaluate(a.data()[0]));
  auto out = alloc_points(a, {3});
  const auto n = static_cast<std::size_t>(a.size());
  const double* in = a.data();
  auto* o = reinterpret_cast<vec3*>(out.mutable_data());
  {
    py::gil_scoped_release release;
    c.evaluate(std::span<const double>(in, n), std::span<vec3>(o, n), parallel ? Threads::Auto : Threads::Single);
  }
  return py::object(std::move(out));
}

template <class C>
py::object derivatives_any(const C& c, const py::object& t, int order, bool parallel) {
  // Checked before the (n, order + 1, 3) output is allocated; the library's bound (kMaxDerivativeOrder).
  if (order < 0 || order > 1024) throw py::value_error("order: must be in [0, 1024], got " + std::to_string(order));
  auto a = f64array::ensure(t);
  if (!a) throw py::value_error("t: expected a number or an array of numbers");
  const auto n = static_cast<std::size_t>(a.size());
  const auto w = static_cast<std::size_t>(order + 1);
  py::array_t<double> out = a.ndim() == 0 ? py::array_t<double>({static_cast<py::ssize_t>(w), py::ssize_t{3}})
                                          : alloc_points(a, {static_cast<py::ssize_t>(w), 3});
  const double* in = a.data();
  auto* o = reinterpret_cast<vec3*>(out.mutable_data());
  {
    py::gil_scoped_release release;
    c.derivatives(std::span<const double>(in, n), order, std::span<vec3>(o, n * w),
                  parallel ? Threads::Auto : Threads::Single);
  }
  return py::object(std::move(out));
}

py::tuple hits_to_py(const std::vector<CurveHit>& hits) {
  std::vector<double> t;
  std::vector<vec3> p;
  for (const auto& h : hits) {
    t.push_back(h.t);
    p.push_back(h.point);
  }
  return py::make_tuple(pygeom::from_doubles(std::move(t)), pygeom::from_points(std::move(p)));
}

py::tuple polyline_to_py(Polyline&& pl) {
  return py::make_tuple(pygeom::from_points(std::move(pl.points)), pygeom::from_doubles(std::move(pl.params)));
}

py::tuple closest_to_py(const CurvePoint& c) {
  return py::make_tuple(c.t, pygeom::from_vec3(c.point), c.distance);
}

Parametrization to_param(const std::string& s) {
  if (s == "chord_length") return Parametrization::ChordLength;
  if (s == "centripetal") return Parametrization::Centripetal;
  if (s == "uniform") return Parametrization::Uniform;
  throw py::value_error("parametrization: expected 'chord_length', 'centripetal' or 'uniform', got '" + s + "'");
}

py::object weights_or_none(const std::vector<double>& w) {
  if (w.empty()) return py::none();
  return pygeom::from_doubles(std::vector<double>(w));
}

}  // namespace

void bind_curve(py::module_& m) {
  // ---- basis ----
  m.def("find_span",
        [](int degree, const py::object& knots, double u) { return find_span(degree, to_doubles(knots, "knots"), u); },
        py::arg("degree"), py::arg("knots"), py::arg("u"),
        "Index i of the knot span with knots[i] <= u < knots[i+1] (in [p, n-1]).");
  m.def("basis_functions",
        [](int degree, const py::object& knots, double u) {
          return pygeom::from_doubles(basis_functions(degree, to_doubles(knots, "knots"), u));
        },
        py::arg("degree"), py::arg("knots"), py::arg("u"),
        "The p+1 nonzero basis functions N_{span-p..span,p}(u), shape (p+1,).");
  m.def("basis_function_derivatives",
        [](int degree, const py::object& knots, double u, int order) {
          const auto d = basis_function_derivatives(degree, to_doubles(knots, "knots"), u, order);
          py::array_t<double> out({static_cast<py::ssize_t>(d.size()), static_cast<py::ssize_t>(degree + 1)});
          auto o = out.mutable_unchecked<2>();
          for (std::size_t k = 0; k < d.size(); ++k)
            for (std::size_t j = 0; j < d[k].size(); ++j) o(static_cast<py::ssize_t>(k), static_cast<py::ssize_t>(j)) = d[k][j];
          return out;
        },
        py::arg("degree"), py::arg("knots"), py::arg("u"), py::arg("order") = 1,
        "Derivatives 0..order of the nonzero basis functions, shape (order+1, p+1).");
  m.def("knot_multiplicity",
        [](const py::object& knots, double u) { return knot_multiplicity(to_doubles(knots, "knots"), u); },
        py::arg("knots"), py::arg("u"), "Number of knots equal to u.");

  // ---- BezierCurve ----
  py::class_<BezierCurve>(m, "BezierCurve",
                          "Bezier curve of degree n on [0, 1] (rational with weights). Immutable.")
      .def(py::init([](const py::object& pts, const py::object& weights) {
             return BezierCurve(pygeom::to_points(pts, "control_points", true),
                                opt_doubles(weights, "weights").value_or(std::vector<double>{}));
           }),
           py::arg("control_points"), py::arg("weights") = py::none())
      .def_property_readonly("control_points", [](const BezierCurve& c) { return pygeom::from_points(std::vector<vec3>(c.control_points())); })
      .def_property_readonly("weights", [](const BezierCurve& c) { return weights_or_none(c.weights()); })
      .def_property_readonly("degree", &BezierCurve::degree)
      .def_property_readonly("is_rational", &BezierCurve::is_rational)
      .def_property_readonly("domain", [](const BezierCurve&) { return py::make_tuple(0.0, 1.0); })
      .def("evaluate", [](const BezierCurve& c, const py::object& t, bool parallel) { return evaluate_any(c, t, parallel); },
           py::arg("t"), py::arg("parallel") = true,
           "Point at t (float → (3,)) or points at an array of shape s → s + (3,).")
      .def("__call__", [](const BezierCurve& c, const py::object& t) { return evaluate_any(c, t, true); }, py::arg("t"))
      .def("derivatives", [](const BezierCurve& c, const py::object& t, int order, bool parallel) {
             return derivatives_any(c, t, order, parallel);
           },
           py::arg("t"), py::arg("order") = 1, py::arg("parallel") = true,
           "Derivatives 0..order: (order+1, 3) for a float, s + (order+1, 3) for an array.")
      .def("de_casteljau",
           [](const BezierCurve& c, double t) {
             const auto arr = c.de_casteljau(t);
             py::list levels;
             for (const auto& lv : arr.points) levels.append(pygeom::from_points(std::vector<vec3>(lv)));
             return levels;
           },
           py::arg("t"), "The triangular de Casteljau array: a list of (n+1-r, 3) arrays, r = 0..n.")
      .def("tangent", [](const BezierCurve& c, double t) { return pygeom::from_vec3(c.tangent(t)); }, py::arg("t"))
      .def("curvature", &BezierCurve::curvature, py::arg("t"))
      .def("torsion", &BezierCurve::torsion, py::arg("t"))
      .def("subdivide", &BezierCurve::subdivide, py::arg("t") = 0.5, "The halves on [0, t] and [t, 1].")
      .def("split", &BezierCurve::split, py::arg("pieces"), "Equal-parameter pieces.")
      .def("segment", &BezierCurve::segment, py::arg("a"), py::arg("b"))
      .def("derivative_curve", &BezierCurve::derivative_curve)
      .def("elevate_degree", &BezierCurve::elevate_degree, py::arg("times") = 1)
      .def("reverse", &BezierCurve::reverse)
      .def("transform", [](const BezierCurve& c, const py::object& mtx) { return c.transform(to_mat4(mtx)); }, py::arg("matrix"))
      .def("bounding_box", &BezierCurve::bounding_box)
      .def("intersect_plane",
           [](const BezierCurve& c, const py::object& o, const py::object& n) {
             return hits_to_py(c.intersect_plane(pygeom::to_vec3(o, "origin"), pygeom::to_vec3(n, "normal")));
           },
           py::arg("origin"), py::arg("normal"), "(t (k,), points (k, 3)) of every intersection, sorted.")
      .def("intersect_line",
           [](const BezierCurve& c, const py::object& o, const py::object& d) {
             return hits_to_py(c.intersect_line(to_vec2(o, "origin"), to_vec2(d, "direction")));
           },
           py::arg("origin"), py::arg("direction"), "2D: intersections with a line in the xy plane.")
      .def("closest_point", [](const BezierCurve& c, const py::object& p) { return closest_to_py(c.closest_point(pygeom::to_vec3(p, "point"))); },
           py::arg("point"), "(t, point, distance) of the nearest curve point.")
      .def("length", &BezierCurve::length, py::arg("a") = 0.0, py::arg("b") = 1.0, py::arg("tol") = 1e-12)
      .def("polyline", [](const BezierCurve& c, double tol) { return polyline_to_py(c.polyline(tol)); },
           py::arg("tolerance") = 1e-3, "(points (k, 3), params (k,)) within the chord tolerance.")
      .def("__repr__", [](const BezierCurve& c) {
        return "BezierCurve(degree=" + std::to_string(c.degree()) + ", rational=" + (c.is_rational() ? "True" : "False") + ")";
      });

  // ---- BSplineCurve ----
  py::class_<BSplineCurve>(m, "BSplineCurve",
                           "B-spline curve (NURBS with weights). Clamped uniform knots by default; "
                           "periodic=True closes the curve (knots then are the n+1 breakpoints of one period). Immutable.")
      .def(py::init([](const py::object& pts, int degree, const py::object& knots, const py::object& weights,
                       bool periodic) {
             auto P = pygeom::to_points(pts, "control_points", true);
             auto W = opt_doubles(weights, "weights").value_or(std::vector<double>{});
             auto U = opt_doubles(knots, "knots");
             if (periodic) return BSplineCurve::periodic(std::move(P), degree, U.value_or(std::vector<double>{}), std::move(W));
             if (U) return BSplineCurve(std::move(P), std::move(*U), degree, std::move(W));
             return BSplineCurve(std::move(P), degree, KnotStyle::Clamped, std::move(W));
           }),
           py::arg("control_points"), py::arg("degree") = 3, py::arg("knots") = py::none(),
           py::arg("weights") = py::none(), py::arg("periodic") = false)
      .def_static("uniform", [](const py::object& pts, int degree) {
             return BSplineCurve(pygeom::to_points(pts, "control_points", true), degree, KnotStyle::Uniform);
           },
           py::arg("control_points"), py::arg("degree") = 3, "Unclamped uniform knots 0..n+p.")
      .def_property_readonly("control_points", [](const BSplineCurve& c) { return pygeom::from_points(std::vector<vec3>(c.control_points())); })
      .def_property_readonly("knots", [](const BSplineCurve& c) { return pygeom::from_doubles(std::vector<double>(c.knots())); })
      .def_property_readonly("weights", [](const BSplineCurve& c) { return weights_or_none(c.weights()); })
      .def_property_readonly("degree", &BSplineCurve::degree)
      .def_property_readonly("is_rational", &BSplineCurve::is_rational)
      .def_property_readonly("is_periodic", &BSplineCurve::is_periodic)
      .def_property_readonly("domain", [](const BSplineCurve& c) { return py::make_tuple(c.domain().lo, c.domain().hi); })
      .def("evaluate", [](const BSplineCurve& c, const py::object& t, bool parallel) { return evaluate_any(c, t, parallel); },
           py::arg("t"), py::arg("parallel") = true,
           "Point at t (float → (3,)) or points at an array of shape s → s + (3,). parallel=False stays on one thread.")
      .def("__call__", [](const BSplineCurve& c, const py::object& t) { return evaluate_any(c, t, true); }, py::arg("t"))
      .def("derivatives", [](const BSplineCurve& c, const py::object& t, int order, bool parallel) {
             return derivatives_any(c, t, order, parallel);
           },
           py::arg("t"), py::arg("order") = 1, py::arg("parallel") = true,
           "Derivatives 0..order: (order+1, 3) for a float, s + (order+1, 3) for an array.")
      .def("derivative",
           [](const BSplineCurve& c, const py::object& t, int order, bool parallel) -> py::object {
             auto a = f64array::ensure(t);
             if (!a) throw py::value_error("t: expected a number or an array of numbers");
             const auto n = static_cast<std::size_t>(a.size());
             auto out = a.ndim() == 0 ? py::array_t<double>(3) : alloc_points(a, {3});
             const double* in = a.data();
             auto* o = reinterpret_cast<vec3*>(out.mutable_data());
             {
               py::gil_scoped_release release;
               c.evaluate_derivative(std::span<const double>(in, n), order, std::span<vec3>(o, n),
                                     parallel ? Threads::Auto : Threads::Single);
             }
             return py::object(std::move(out));
           },
           py::arg("t"), py::arg("order") = 1, py::arg("parallel") = true,
           "Only the order-th derivative: (3,) for a float, s + (3,) for an array.")
      .def("tangent", [](const BSplineCurve& c, double t) { return pygeom::from_vec3(c.tangent(t)); }, py::arg("t"))
      .def("curvature", &BSplineCurve::curvature, py::arg("t"))
      .def("torsion", &BSplineCurve::torsion, py::arg("t"))
      .def("insert_knot", &BSplineCurve::insert_knot, py::arg("t"), py::arg("times") = 1)
      .def("refine_knots", [](const BSplineCurve& c, const py::object& k) { return c.refine_knots(to_doubles(k, "knots")); },
           py::arg("knots"))
      .def("remove_knot",
           [](const BSplineCurve& c, double t, int times, double tol) {
             auto r = c.remove_knot(t, times, tol);
             return py::make_tuple(std::move(r.curve), r.removed);
           },
           py::arg("t"), py::arg("times") = 1, py::arg("tol") = 1e-9,
           "(curve, removed): removes t up to `times` times while the curve moves at most tol.")
      .def("elevate_degree", &BSplineCurve::elevate_degree, py::arg("times") = 1)
      .def("split", &BSplineCurve::split, py::arg("t"))
      .def("to_bezier", &BSplineCurve::to_bezier, "The Bezier segments, one per non-empty knot span.")
      .def("reparametrize", &BSplineCurve::reparametrize, py::arg("a"), py::arg("b"))
      .def("normalize", &BSplineCurve::normalize)
      .def("reverse", &BSplineCurve::reverse)
      .def("clamped", &BSplineCurve::clamped)
      .def("transform", [](const BSplineCurve& c, const py::object& mtx) { return c.transform(to_mat4(mtx)); }, py::arg("matrix"))
      .def("derivative_curve", &BSplineCurve::derivative_curve)
      .def("length",
           [](const BSplineCurve& c, std::optional<double> a, std::optional<double> b, double tol) {
             return c.length(a.value_or(c.domain().lo), b.value_or(c.domain().hi), tol);
           },
           py::arg("a") = py::none(), py::arg("b") = py::none(), py::arg("tol") = 1e-12,
           "Arc length on [a, b] (default: the domain), adaptive Gauss-Legendre.")
      .def("closest_point", [](const BSplineCurve& c, const py::object& p) { return closest_to_py(c.closest_point(pygeom::to_vec3(p, "point"))); },
           py::arg("point"), "(t, point, distance) of the nearest curve point.")
      .def("bounding_box", &BSplineCurve::bounding_box)
      .def("polyline", [](const BSplineCurve& c, double tol) { return polyline_to_py(c.polyline(tol)); },
           py::arg("tolerance") = 1e-3, "(points (k, 3), params (k,)) within the chord tolerance.")
      .def("intersect_plane",
           [](const BSplineCurve& c, const py::object& o, const py::object& n) {
             return hits_to_py(c.intersect_plane(pygeom::to_vec3(o, "origin"), pygeom::to_vec3(n, "normal")));
           },
           py::arg("origin"), py::arg("normal"), "(t (k,), points (k, 3)) of every intersection, sorted.")
      .def("intersect_line",
           [](const BSplineCurve& c, const py::object& o, const py::object& d) {
             return hits_to_py(c.intersect_line(to_vec2(o, "origin"), to_vec2(d, "direction")));
           },
           py::arg("origin"), py::arg("direction"))
      .def("__repr__", [](const BSplineCurve& c) {
        return "BSplineCurve(degree=" + std::to_string(c.degree()) + ", control_points=" +
               std::to_string(c.control_points().size()) + ", domain=(" + pygeom::num(c.domain().lo) + ", " +
               pygeom::num(c.domain().hi) + "), rational=" + (c.is_rational() ? "True" : "False") +
               ", periodic=" + (c.is_periodic() ? "True" : "False") + ")";
      });

  // ---- conics and fitting ----
  m.def("circle",
        [](const py::object& c, double r, const py::object& n) {
          return circle(pygeom::to_vec3(c, "center"), r, pygeom::to_vec3(n, "normal"));
        },
        py::arg("center"), py::arg("radius"), py::arg("normal") = py::make_tuple(0.0, 0.0, 1.0),
        "Exact NURBS circle (degree 2, 9 control points), counter-clockwise about normal.");
  m.def("arc",
        [](const py::object& c, double r, double a0, double a1, const py::object& n) {
          return arc(pygeom::to_vec3(c, "center"), r, a0, a1, pygeom::to_vec3(n, "normal"));
        },
        py::arg("center"), py::arg("radius"), py::arg("start_angle"), py::arg("end_angle"),
        py::arg("normal") = py::make_tuple(0.0, 0.0, 1.0), "Exact circular arc, angles in radians.");
  m.def("ellipse",
        [](const py::object& c, const py::object& major, double minor, const py::object& n, double a0, double a1) {
          return ellipse(pygeom::to_vec3(c, "center"), pygeom::to_vec3(major, "major_axis"), minor,
                         pygeom::to_vec3(n, "normal"), a0, a1);
        },
        py::arg("center"), py::arg("major_axis"), py::arg("minor_radius"),
        py::arg("normal") = py::make_tuple(0.0, 0.0, 1.0), py::arg("start_angle") = 0.0,
        py::arg("end_angle") = 2 * std::numbers::pi,
        "Exact ellipse or elliptical arc; major_axis is the semi-axis vector (its length the major radius).");
  m.def("interpolate",
        [](const py::object& pts, int degree, const std::string& par, const py::object& t0, const py::object& t1) {
          InterpolationOptions o;
          o.degree = degree;
          o.parametrization = to_param(par);
          if (!t0.is_none()) o.start_tangent = pygeom::to_vec3(t0, "start_tangent");
          if (!t1.is_none()) o.end_tangent = pygeom::to_vec3(t1, "end_tangent");
          const auto P = pygeom::to_points(pts, "points", true);
          return interpolate(P, o);
        },
        py::arg("points"), py::arg("degree") = 3, py::arg("parametrization") = "chord_length",
        py::arg("start_tangent") = py::none(), py::arg("end_tangent") = py::none(),
        "Clamped curve on [0, 1] through every point.");
  m.def("approximate",
        [](const py::object& pts, int n_control, int degree, const std::string& par) {
          const auto P = pygeom::to_points(pts, "points", true);
          return approximate(P, n_control, degree, to_param(par));
        },
        py::arg("points"), py::arg("n_control"), py::arg("degree") = 3, py::arg("parametrization") = "chord_length",
        "Least-squares clamped curve with n_control control points through the end points.");
}
