// Python bindings of the implicit module: Expr (fields with Python
// arithmetic), Solid (CSG, transforms, queries), Tape, and the primitive
// builders. Batch calls take (n, 3) float64 arrays without copying them,
// release the GIL and run in parallel chunks (one evaluator per thread).
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <geom/core/error.hpp>
#include <geom/implicit/implicit.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using namespace geom;

namespace {

using pygeom::f64array;

// ------------------------------------------------------------ conversion ---

/// A Python number (int, float, numpy scalar) or Expr as an Expr; false if
/// `o` is neither.
bool as_expr(const py::handle& o, Expr& out) {
  if (py::isinstance<Expr>(o)) {
    out = o.cast<Expr>();
    return true;
  }
  if (py::isinstance<py::bool_>(o)) return false;
  if (PyFloat_Check(o.ptr()) || PyLong_Check(o.ptr()) ||
      py::isinstance(o, py::module_::import("numpy").attr("number"))) {
    out = Expr(py::float_(py::reinterpret_borrow<py::object>(o)).cast<double>());
    return true;
  }
  return false;
}

Expr to_expr(const py::handle& o, const char* name) {
  Expr e;
  if (!as_expr(o, e))
    throw py::type_error(std::string(name) + ": expected an Expr or a number, got " +
                         std::string(py::str(py::type::of(o).attr("__name__"))));
  return e;
}

/// A contiguous (n, 3) float64 view of `obj` (no copy when it already is
/// one); the returned array keeps the data alive. NaN or infinite
/// coordinates are refused (a field at NaN would read as inside or outside
/// at random, min/max dropping the NaN).
f64array points_array(const py::handle& obj, const char* name) {
  auto a = f64array::ensure(obj);
  if (!a) throw py::value_error(std::string(name) + ": expected an (n, 3) array of numbers");
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (n, 3), got " +
                          pygeom::shape_str(a));
  const double* d = a.data();
  const auto n = static_cast<std::size_t>(a.size());
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(d[i])) {
      const std::size_t row = i / 3;
      throw py::value_error(std::string(name) + ": coordinates must be finite (row " + std::to_string(row) + ": " +
                            pygeom::num(d[3 * row]) + ", " + pygeom::num(d[3 * row + 1]) + ", " +
                            pygeom::num(d[3 * row + 2]) + ")");
    }
  return a;
}

std::span<const vec3> as_points(const f64array& a) {
  static_assert(sizeof(vec3) == 3 * sizeof(double));
  return {reinterpret_cast<const vec3*>(a.data()), static_cast<std::size_t>(a.shape(0))};
}

vec3 vec3_arg(const py::handle& o, const char* name) { return pygeom::to_vec3(o, name); }

/// A scalar or a 3-vector as a vec3 (scalars are repeated).
vec3 scalar_or_vec3(const py::handle& o, const char* name) {
  if (PyFloat_Check(o.ptr()) || PyLong_Check(o.ptr())) return vec3(o.cast<double>());
  auto a = f64array::ensure(o);
  if (a && a.ndim() == 0) return vec3(a.data()[0]);
  if (a && a.size() == 1) return vec3(a.data()[0]);
  return vec3_arg(o, name);
}

mat4 mat4_arg(const py::handle& o, const char* name) {
  auto a = f64array::ensure(o);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(std::string(name) + ": expected shape (4, 4), got " +
                          (a ? pygeom::shape_str(a) : std::string("a non-array")));
  mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = a.data()[r * 4 + c];  // numpy rows → glm columns
  return m;
}

mat3 mat3_arg(const py::handle& o, const char* name) {
  auto a = f64array::ensure(o);
  if (!a || a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + ": expected shape (3, 3), got " +
                          (a ? pygeom::shape_str(a) : std::string("a non-array")));
  mat3 m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m[c][r] = a.data()[r * 3 + c];
  return m;
}

py::array_t<double> vec3_out(const vec3& v) { return pygeom::from_vec3(v); }

std::string clip(std::string s, std::size_t n = 160) {
  if (s.size() > n) s = s.substr(0, n) + "...";
  return s;
}

using pygeom::num;

// -------------------------------------------------------- shared queries ---

py::array_t<double> evaluate(const Tape& tape, const py::handle& points, int threads) {
  const f64array a = points_array(points, "points");
  const auto pts = as_points(a);
  py::array_t<double> out(static_cast<py::ssize_t>(pts.size()));
  double* o = out.mutable_data();
  {
    py::gil_scoped_release nogil;
    evaluate_parallel(tape, pts, std::span<double>(o, pts.size()), threads);
  }
  return out;
}

py::array_t<double> gradient(const Tape& tape, const py::handle& points, int threads) {
  const f64array a = points_array(points, "points");
  const auto pts = as_points(a);
  const auto n = static_cast<py::ssize_t>(pts.size());
  py::array_t<double> out({n, py::ssize_t{3}});
  auto* g = reinterpret_cast<vec3*>(out.mutable_data());
  {
    py::gil_scoped_release nogil;
    gradient_parallel(tape, pts, {}, std::span<vec3>(g, pts.size()), threads);
  }
  return out;
}

py::tuple interval(const Tape& tape, const py::handle& lo, const py::handle& hi) {
  const vec3 l = vec3_arg(lo, "lo"), h = vec3_arg(hi, "hi");
  for (int k = 0; k < 3; ++k)
    if (!(l[k] <= h[k]))
      throw py::value_error("interval: needs lo <= hi on every axis, got lo[" + std::to_string(k) +
                            "]=" + num(l[k]) + " > hi[" + std::to_string(k) + "]=" + num(h[k]));
  IntervalEvaluator ev(tape);
  const Interval r = ev.eval(Box3(l, h));
  return py::make_tuple(r.lo, r.hi);
}

// Structural description of a field for __repr__.
std::string expr_repr(const Expr& e) { return "Expr(" + clip(e.to_string()) + ")"; }

std::string box_repr(const Box3& b) {
  if (b.is_empty()) return "empty";
  std::ostringstream s;
  s.precision(6);
  s << "[" << b.min.x << ", " << b.min.y << ", " << b.min.z << "] .. [" << b.max.x << ", "
    << b.max.y << ", " << b.max.z << "]";
  return s.str();
}

// ------------------------------------------------------------ skeletons ---

Falloff falloff_arg(const std::string& s) {
  if (s == "wyvill") return Falloff::Wyvill;
  if (s == "blinn") return Falloff::Blinn;
  if (s == "metaball") return Falloff::Metaball;
  throw py::value_error("blobby: falloff must be 'wyvill', 'blinn' or 'metaball', got '" + s + "'");
}

Tpms tpms_arg(const std::string& s) {
  if (s == "gyroid") return Tpms::Gyroid;
  if (s == "schwarz_p" || s == "schwarzp" || s == "primitive") return Tpms::SchwarzP;
  if (s == "diamond") return Tpms::Diamond;
  throw py::value_error("tpms: kind must be 'gyroid', 'schwarz_p' or 'diamond', got '" + s + "'");
}

// One skeleton from a dict {"point"|"segment"|"triangle": ..., "radius": R,
// "weight": w} or a tuple (kind, points..., radius[, weight]), with kind one
// of "point", "segment", "triangle".
Skeleton skeleton_arg(const py::handle& o, std::size_t i) {
  const std::string where = "blobby: skeletons[" + std::to_string(i) + "]";
  if (py::isinstance<py::dict>(o)) {
    const auto d = o.cast<py::dict>();
    if (!d.contains("radius")) throw py::value_error(where + ": needs a 'radius'");
    const double r = d["radius"].cast<double>();
    const double w = d.contains("weight") ? d["weight"].cast<double>() : 1.0;
    if (d.contains("point")) return Skeleton::point(vec3_arg(d["point"], (where + ".point").c_str()), r, w);
    if (d.contains("segment")) {
      const auto p = points_array(d["segment"], (where + ".segment").c_str());
      if (p.shape(0) != 2) throw py::value_error(where + ".segment: expected shape (2, 3), got " + pygeom::shape_str(p));
      const auto q = as_points(p);
      return Skeleton::segment(q[0], q[1], r, w);
    }
    if (d.contains("triangle")) {
      const auto p = points_array(d["triangle"], (where + ".triangle").c_str());
      if (p.shape(0) != 3) throw py::value_error(where + ".triangle: expected shape (3, 3), got " + pygeom::shape_str(p));
      const auto q = as_points(p);
      return Skeleton::triangle(q[0], q[1], q[2], r, w);
    }
    throw py::value_error(where + ": needs one of the keys 'point', 'segment', 'triangle'");
  }
  if (py::isinstance<py::tuple>(o) || py::isinstance<py::list>(o)) {
    const auto t = py::reinterpret_borrow<py::sequence>(o);
    if (t.size() < 3 || !py::isinstance<py::str>(t[0]))
      throw py::value_error(where + ": expected (kind, points..., radius[, weight]) with kind "
                            "'point', 'segment' or 'triangle'");
    const std::string kind = t[0].cast<std::string>();
    const std::size_t np = kind == "point" ? 1 : kind == "segment" ? 2 : kind == "triangle" ? 3 : 0;
    if (np == 0)
      throw py::value_error(where + ": kind must be 'point', 'segment' or 'triangle', got '" + kind + "'");
    if (t.size() != np + 2 && t.size() != np + 3)
      throw py::value_error(where + ": a " + kind + " takes " + std::to_string(np) +
                            " points, a radius and an optional weight, got " +
                            std::to_string(t.size() - 1) + " values");
    vec3 p[3];
    for (std::size_t k = 0; k < np; ++k) p[k] = vec3_arg(t[k + 1], where.c_str());
    const double r = t[np + 1].cast<double>();
    const double w = t.size() == np + 3 ? t[np + 2].cast<double>() : 1.0;
    if (np == 1) return Skeleton::point(p[0], r, w);
    if (np == 2) return Skeleton::segment(p[0], p[1], r, w);
    return Skeleton::triangle(p[0], p[1], p[2], r, w);
  }
  throw py::value_error(where + ": expected a dict or a tuple, got " +
                        std::string(py::str(py::type::of(o).attr("__name__"))));
}

std::vector<Solid> solids_arg(const py::args& args, const char* name) {
  std::vector<Solid> v;
  // union([a, b, c]) and union(a, b, c) both work.
  py::sequence seq = args;
  if (args.size() == 1 && !py::isinstance<Solid>(args[0]) && py::isinstance<py::sequence>(args[0]))
    seq = args[0].cast<py::sequence>();
  for (std::size_t i = 0; i < seq.size(); ++i) {
    if (!py::isinstance<Solid>(seq[i]))
      throw py::type_error(std::string(name) + ": argument " + std::to_string(i) +
                           " is not a Solid but " +
                           std::string(py::str(py::type::of(seq[i]).attr("__name__"))));
    v.push_back(seq[i].cast<Solid>());
  }
  if (v.empty()) throw py::value_error(std::string(name) + ": needs at least one solid");
  return v;
}

template <class F>
py::object binary(const Expr& a, const py::object& b, F f) {
  Expr e;
  if (!as_expr(b, e)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
  return py::cast(f(a, e));
}

}  // namespace

void bind_implicit(py::module_& m) {
  const char* kThreads =
      "threads: 0 = all hardware threads (TBB), 1 = the calling thread only, n = at most n.";

  // ----------------------------------------------------------------- Tape --
  py::class_<Tape>(m, "Tape",
                   "A compiled field: a flat instruction list over numbered slots "
                   "(libgeom.compile(expr)). Immutable; len(tape) is the number of "
                   "instructions, the cost of one point evaluation.")
      .def("__len__", &Tape::size)
      .def_property_readonly("num_slots", &Tape::num_slots)
      .def_property_readonly("num_choices", &Tape::num_choices,
                             "Number of min/max/select instructions (those simplify() can remove).")
      .def("simplify",
           [](const Tape& t, const py::handle& lo, const py::handle& hi) {
             const vec3 l = vec3_arg(lo, "lo"), h = vec3_arg(hi, "hi");
             for (int k = 0; k < 3; ++k)
               if (!(l[k] <= h[k]))
                 throw py::value_error("Tape.simplify: needs lo <= hi on every axis, got lo[" +
                                       std::to_string(k) + "]=" + num(l[k]) + " > hi[" +
                                       std::to_string(k) + "]=" + num(h[k]));
             return simplify(t, Box3(l, h));
           },
           py::arg("lo"), py::arg("hi"),
           "The tape without the min/max/select branches that interval arithmetic "
           "decides on the box [lo, hi]: equal to this tape, bit for bit, at every "
           "point of the box.")
      .def("evaluate", [](const Tape& t, const py::handle& p, int threads) { return evaluate(t, p, threads); },
           py::arg("points"), py::arg("threads") = 0,
           (std::string("Field values at points (n, 3) → (n,). ") + kThreads).c_str())
      .def("gradient", [](const Tape& t, const py::handle& p, int threads) { return gradient(t, p, threads); },
           py::arg("points"), py::arg("threads") = 0, "Gradients at points (n, 3) → (n, 3).")
      .def("interval", &interval, py::arg("lo"), py::arg("hi"),
           "Conservative range (lo, hi) of the field over the box [lo, hi].")
      .def("__repr__", [](const Tape& t) {
        return "Tape(size=" + std::to_string(t.size()) + ", slots=" + std::to_string(t.num_slots()) +
               ", choices=" + std::to_string(t.num_choices()) + ")";
      });

  // ----------------------------------------------------------------- Expr --
  py::class_<Expr> expr(m, "Expr",
                        "A scalar field over R³: a node of an immutable, shared expression "
                        "DAG. Build with libgeom.x, y, z, numbers, the Python operators "
                        "+ - * / ** and abs(), and libgeom.min/max/sqrt/...");
  expr.def(py::init([](double v) { return Expr(v); }), py::arg("value") = 0.0,
           "The constant field `value`.")
      .def("__add__", [](const Expr& a, const py::object& b) { return binary(a, b, [](const Expr& p, const Expr& q) { return p + q; }); }, py::is_operator())
      .def("__radd__", [](const Expr& a, const py::object& b) { return binary(a, b, [](const Expr& p, const Expr& q) { return q + p; }); }, py::is_operator())
      .def("__sub__", [](const Expr& a, const py::object& b) { return binary(a, b, [](const Expr& p, const Expr& q) { return p - q; }); }, py::is_operator())
      .def("__rsub__", [](const Expr& a, const py::object& b) { return binary(a, b, [](const Expr& p, const Expr& q) { return q - p; }); }, py::is_operator())
      .def("__mul__", [](const Expr& a, const py::object& b) { return binary(a, b, [](const Expr& p, const Expr& q) { return p * q; }); }, py::is_operator())
      .def("__rmul__", [](const Expr& a, const py::object& b) { return binary(a, b, [](const Expr& p, const Expr& q) { return q * p; }); }, py::is_operator())
      .def("__truediv__", [](const Expr& a, const py::object& b) { return binary(a, b, [](const Expr& p, const Expr& q) { return p / q; }); }, py::is_operator())
      .def("__rtruediv__", [](const Expr& a, const py::object& b) { return binary(a, b, [](const Expr& p, const Expr& q) { return q / p; }); }, py::is_operator())
      .def("__pow__",
           [](const Expr& a, const py::object& b) -> py::object {
             Expr e;
             if (!as_expr(b, e)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
             if (!e.is_constant())
               throw py::type_error("Expr ** Expr: the exponent must be a number (pow takes a constant exponent)");
             return py::cast(geom::pow(a, e.value()));
           },
           py::is_operator())
      .def("__rpow__",
           [](const Expr& a, const py::object& b) -> py::object {
             Expr base;
             if (!as_expr(b, base)) return py::reinterpret_borrow<py::object>(Py_NotImplemented);
             if (!(base.value() > 0.0))
               throw py::value_error("number ** Expr: the base must be positive, got " + num(base.value()));
             return py::cast(geom::exp(a * Expr(std::log(base.value()))));
           },
           py::is_operator())
      .def("__neg__", [](const Expr& a) { return -a; })
      .def("__pos__", [](const Expr& a) { return a; })
      .def("__abs__", [](const Expr& a) { return geom::abs(a); })
      .def("__bool__", [](const Expr&) -> bool {
        throw py::type_error(
            "Expr has no truth value: it is a field, not a number (use libgeom.select, "
            "libgeom.min/max, or evaluate it at points)");
      })
      .def_property_readonly("op", [](const Expr& e) { return std::string(op_name(e.op())); },
                             "Operator name of the root node ('add', 'sqrt', 'x', 'const', ...).")
      .def_property_readonly("value", &Expr::value, "The value of a constant node (0 otherwise).")
      .def_property_readonly("is_constant", &Expr::is_constant)
      .def_property_readonly("node_count", &Expr::node_count,
                             "Number of distinct nodes of the DAG below this one.")
      .def("remap",
           [](const Expr& e, const py::object& nx, const py::object& ny, const py::object& nz) {
             return e.remap(to_expr(nx, "remap: x"), to_expr(ny, "remap: y"), to_expr(nz, "remap: z"));
           },
           py::arg("x"), py::arg("y"), py::arg("z"),
           "The field with the coordinates replaced by the given expressions.")
      .def("evaluate", [](const Expr& e, const py::handle& p, int threads) { return evaluate(compile(e), p, threads); },
           py::arg("points"), py::arg("threads") = 0,
           (std::string("Field values at points (n, 3) → (n,), compiled and run in parallel "
                        "with the GIL released. ") + kThreads).c_str())
      .def("gradient", [](const Expr& e, const py::handle& p, int threads) { return gradient(compile(e), p, threads); },
           py::arg("points"), py::arg("threads") = 0,
           "Exact gradients (forward-mode automatic differentiation) at points (n, 3) → (n, 3).")
      .def("interval", [](const Expr& e, const py::handle& lo, const py::handle& hi) { return interval(compile(e), lo, hi); },
           py::arg("lo"), py::arg("hi"),
           "Conservative range (lo, hi) of the field over the box [lo, hi] (3-vectors).")
      .def("__str__", &Expr::to_string)
      .def("__repr__", &expr_repr);
  expr.attr("__array_ufunc__") = py::none();  // numpy defers to our reflected operators

  m.attr("x") = x();
  m.attr("y") = y();
  m.attr("z") = z();

  // Expression functions on Exprs (numbers are converted). libgeom.implicit
  // wraps them so that they also work on plain numbers and numpy arrays.
  py::module_ f = m.def_submodule("_expr", "Expression functions on Expr arguments.");
  const auto unary = [&f](const char* name, Expr (*fn)(const Expr&)) {
    f.def(name, [fn, name](const py::object& a) { return fn(to_expr(a, name)); }, py::arg("a"));
  };
  unary("abs", &geom::abs);
  unary("square", &geom::square);
  unary("sqrt", &geom::sqrt);
  unary("exp", &geom::exp);
  unary("log", &geom::log);
  unary("sin", &geom::sin);
  unary("cos", &geom::cos);
  f.def("min", [](const py::object& a, const py::object& b) { return geom::min(to_expr(a, "min"), to_expr(b, "min")); });
  f.def("max", [](const py::object& a, const py::object& b) { return geom::max(to_expr(a, "max"), to_expr(b, "max")); });
  f.def("atan2", [](const py::object& a, const py::object& b) { return geom::atan2(to_expr(a, "atan2"), to_expr(b, "atan2")); },
        py::arg("y"), py::arg("x"));
  f.def("pow", [](const py::object& a, double c) { return geom::pow(to_expr(a, "pow"), c); }, py::arg("a"), py::arg("c"));
  f.def("clamp", [](const py::object& a, double lo, double hi) { return geom::clamp(to_expr(a, "clamp"), lo, hi); },
        py::arg("a"), py::arg("lo"), py::arg("hi"));
  f.def("select",
        [](const py::object& c, const py::object& a, const py::object& b) {
          return geom::select(to_expr(c, "select"), to_expr(a, "select"), to_expr(b, "select"));
        },
        py::arg("c"), py::arg("a"), py::arg("b"));

  // Noise: expression nodes (libgeom.implicit.noise dispatches here for
  // Exprs) and batch evaluation on points.
  const auto kind_of = [](const std::string& k) {
    if (k == "gradient" || k == "perlin") return NoiseKind::Gradient;
    if (k == "value") return NoiseKind::Value;
    throw py::value_error("noise: kind must be 'gradient' (or 'perlin') or 'value', got '" + k + "'");
  };
  f.def("noise",
        [kind_of](const py::object& a, const py::object& b, const py::object& c, const std::string& kind,
                  std::uint32_t seed) {
          return geom::noise(to_expr(a, "noise"), to_expr(b, "noise"), to_expr(c, "noise"), kind_of(kind), seed);
        },
        py::arg("x"), py::arg("y"), py::arg("z"), py::arg("kind") = "gradient", py::arg("seed") = 0);
  f.def("turbulence",
        [kind_of](const py::object& a, const py::object& b, const py::object& c, int octaves,
                  const std::string& kind, std::uint32_t seed) {
          return geom::turbulence(to_expr(a, "turbulence"), to_expr(b, "turbulence"), to_expr(c, "turbulence"),
                                  octaves, kind_of(kind), seed);
        },
        py::arg("x"), py::arg("y"), py::arg("z"), py::arg("octaves"), py::arg("kind") = "gradient",
        py::arg("seed") = 0);
  f.def("fbm",
        [kind_of](const py::object& a, const py::object& b, const py::object& c, int octaves, double lacunarity,
                  double gain, const std::string& kind, std::uint32_t seed) {
          return geom::fbm(to_expr(a, "fbm"), to_expr(b, "fbm"), to_expr(c, "fbm"), octaves, lacunarity, gain,
                           kind_of(kind), seed);
        },
        py::arg("x"), py::arg("y"), py::arg("z"), py::arg("octaves"), py::arg("lacunarity") = 2.0,
        py::arg("gain") = 0.5, py::arg("kind") = "gradient", py::arg("seed") = 0);
  // mode: 0 noise, 1 turbulence, 2 fbm. Returns values (n,) or, with
  // gradients=True (noise only), (values, gradients (n, 3)).
  f.def("noise_points",
        [kind_of](const py::handle& pts, int mode, int octaves, double lacunarity, double gain,
                  const std::string& kind, std::uint32_t seed, bool with_gradients) -> py::object {
          const auto p = pygeom::to_points(pts, "points", false);
          const NoiseKind k = kind_of(kind);
          // Validate once with the GIL held (errors become Python exceptions).
          if (mode == 1) (void)geom::turbulence(vec3(0.0), octaves, k, seed);
          if (mode == 2) (void)geom::fbm(vec3(0.0), octaves, lacunarity, gain, k, seed);
          py::array_t<double> values(static_cast<py::ssize_t>(p.size()));
          std::vector<vec3> grads(with_gradients ? p.size() : 0);
          double* v = values.mutable_data();
          {
            py::gil_scoped_release nogil;
            if (with_gradients) {
              for (std::size_t i = 0; i < p.size(); ++i) v[i] = geom::noise(p[i], grads[i], k, seed);
            } else {
              // The compiled field: the batch kernel, on all cores.
              const Expr e = mode == 1   ? geom::turbulence(x(), y(), z(), octaves, k, seed)
                             : mode == 2 ? geom::fbm(x(), y(), z(), octaves, lacunarity, gain, k, seed)
                                         : geom::noise(x(), y(), z(), k, seed);
              evaluate_parallel(compile(e), p, std::span<double>(v, p.size()), 0);
            }
          }
          if (!with_gradients) return values;
          return py::make_tuple(values, pygeom::from_points(std::move(grads)));
        },
        py::arg("points"), py::arg("mode"), py::arg("octaves") = 1, py::arg("lacunarity") = 2.0,
        py::arg("gain") = 0.5, py::arg("kind") = "gradient", py::arg("seed") = 0,
        py::arg("gradients") = false);
  m.attr("NOISE_PERIOD") = kNoisePeriod;
  m.attr("PERLIN_BOUND") = kPerlinBound;
  m.attr("PERLIN_LIPSCHITZ") = kPerlinLipschitz;
  m.attr("VALUE_NOISE_LIPSCHITZ") = kValueNoiseLipschitz;

  m.def("compile",
        [](const py::object& o) {
          if (py::isinstance<Solid>(o)) return compile(o.cast<Solid>().field());
          return compile(to_expr(o, "compile"));
        },
        py::arg("field"), "Compile an Expr (or a Solid's field) to a Tape.");

  // ---------------------------------------------------------------- Solid --
  py::class_<Solid> solid(m, "Solid",
                          "The region where a field is negative (inside < 0 < outside). "
                          "Immutable: transforms and CSG return new solids. Operators: "
                          "a | b union, a & b intersection, a - b difference, ~a complement.");
  solid.def(py::init([](const py::object& e) { return Solid(to_expr(e, "Solid")); }), py::arg("field"))
      .def_property_readonly("field", &Solid::field, "The field Expr (negative inside).")
      .def_property_readonly("bounds_hint",
                             [](const Solid& s) {
                               return py::make_tuple(vec3_out(s.bounds_hint().min), vec3_out(s.bounds_hint().max));
                             },
                             "Structural bounding box (lo, hi) from the construction (may be infinite).")
      .def("translate", [](const Solid& s, const py::handle& t) { return s.translate(vec3_arg(t, "offset")); },
           py::arg("offset"))
      .def("rotate",
           [](const Solid& s, const py::handle& axis, double angle) { return s.rotate(vec3_arg(axis, "axis"), angle); },
           py::arg("axis"), py::arg("angle"), "Rotation by `angle` radians about `axis` through the origin.")
      .def("rotate_quaternion",
           [](const Solid& s, const py::handle& q) {
             auto a = f64array::ensure(q);
             if (!a || a.size() != 4)
               throw py::value_error("quaternion: expected 4 numbers (w, x, y, z), got " +
                                     (a ? pygeom::shape_str(a) : std::string("a non-array")));
             return s.rotate(vec4(a.data()[0], a.data()[1], a.data()[2], a.data()[3]));
           },
           py::arg("quaternion"), "Rotation by a quaternion (w, x, y, z) (normalized here).")
      .def("rotate_euler", [](const Solid& s, const py::handle& a) { return s.rotate_euler(vec3_arg(a, "angles")); },
           py::arg("angles"), "Rotation by Euler angles (radians) about x, then y, then z (extrinsic).")
      .def("scale", [](const Solid& s, const py::handle& f) -> Solid {
             if (PyFloat_Check(f.ptr()) || PyLong_Check(f.ptr())) return s.scale(f.cast<double>());
             const vec3 v = scalar_or_vec3(f, "factor");
             if (v.x == v.y && v.y == v.z) return s.scale(v.x);
             return s.scale(v);
           },
           py::arg("factor"),
           "Scale about the origin by a number (distances stay exact) or a 3-vector "
           "(the field becomes a distance bound: f(p / s) · min(s)).")
      .def("mirror", [](const Solid& s, const py::handle& n, double d) { return s.mirror(vec3_arg(n, "normal"), d); },
           py::arg("normal"), py::arg("d") = 0.0, "Mirror image in the plane normal · p = d.")
      .def("transform", [](const Solid& s, const py::handle& mm) { return s.transform(mat4_arg(mm, "matrix")); },
           py::arg("matrix"),
           "Affine map by a (4, 4) matrix (numpy row-major, last row 0 0 0 1): the field is f(M⁻¹ p).")
      .def("offset", &Solid::offset, py::arg("distance"), "Dilate (> 0) or erode (< 0): field − distance.")
      .def("displace", [](const Solid& s, const py::object& d) { return displace(s, to_expr(d, "displace")); },
           py::arg("d"), "Hypertexture: field + d (see libgeom.displace).")
      .def("shell", &Solid::shell, py::arg("thickness"), "Shell |f| − thickness/2 centered on the surface.")
      .def("__or__", [](const Solid& a, const Solid& b) { return a | b; }, py::is_operator())
      .def("__and__", [](const Solid& a, const Solid& b) { return a & b; }, py::is_operator())
      .def("__sub__", [](const Solid& a, const Solid& b) { return a - b; }, py::is_operator())
      .def("__invert__", [](const Solid& a) { return ~a; })
      .def("__bool__", [](const Solid&) -> bool {
        throw py::type_error(
            "Solid has no truth value (use a | b, a & b, a - b for CSG, or contains(points))");
      })
      .def("evaluate", [](const Solid& s, const py::handle& p, int threads) { return evaluate(compile(s.field()), p, threads); },
           py::arg("points"), py::arg("threads") = 0,
           "Field values at points (n, 3) → (n,) (negative inside), parallel, GIL released.")
      .def("gradient", [](const Solid& s, const py::handle& p, int threads) { return gradient(compile(s.field()), p, threads); },
           py::arg("points"), py::arg("threads") = 0, "Field gradients at points (n, 3) → (n, 3).")
      .def("interval", [](const Solid& s, const py::handle& lo, const py::handle& hi) { return interval(compile(s.field()), lo, hi); },
           py::arg("lo"), py::arg("hi"), "Conservative range (lo, hi) of the field over the box [lo, hi].")
      .def("contains",
           [](const Solid& s, const py::handle& p, int threads) {
             const py::array_t<double> v = evaluate(compile(s.field()), p, threads);
             py::array_t<bool> out(v.size());
             const double* a = v.data();
             bool* o = out.mutable_data();
             for (py::ssize_t i = 0; i < v.size(); ++i) o[i] = a[i] < 0.0;
             return out;
           },
           py::arg("points"), py::arg("threads") = 0, "True where the field is negative: (n, 3) → (n,) bool.")
      .def("ray_hit",
           [](const Solid& s, const py::handle& origins, const py::handle& directions, double t_max,
              double tolerance) {
             const f64array oa = points_array(origins, "origins");
             const f64array da = points_array(directions, "directions");
             if (oa.shape(0) != da.shape(0))
               throw py::value_error("directions: expected shape (" + std::to_string(oa.shape(0)) +
                                     ", 3) to match origins, got " + pygeom::shape_str(da));
             const auto n = static_cast<std::size_t>(oa.shape(0));
             RayHitSettings st;
             st.t_max = t_max;
             st.tolerance = tolerance;
             std::vector<RayHit> hits;
             {
               py::gil_scoped_release nogil;
               hits = ray_hits(s, as_points(oa), as_points(da), st);
             }
             std::vector<double> t(n);
             std::vector<vec3> pts(n), nrm(n);
             for (std::size_t i = 0; i < n; ++i) {
               t[i] = hits[i].hit ? hits[i].t : INFINITY;
               pts[i] = hits[i].hit ? hits[i].point : vec3(NAN);
               nrm[i] = hits[i].hit ? hits[i].normal : vec3(NAN);
             }
             return py::make_tuple(pygeom::from_doubles(std::move(t)), pygeom::from_points(std::move(pts)),
                                   pygeom::from_points(std::move(nrm)));
           },
           py::arg("origins"), py::arg("directions"), py::arg("t_max") = 1e300, py::arg("tolerance") = 1e-10,
           "First hits of rays origin + t·direction (t >= 0): (t (n,), points (n, 3), "
           "normals (n, 3)); t = inf and NaN points/normals on a miss.")
      .def("volume",
           [](const Solid& s, double tolerance) {
             MassSettings st;
             st.tolerance = tolerance;
             py::gil_scoped_release nogil;
             return mass_properties(s, st).volume;
           },
           py::arg("tolerance") = 1e-3, "Volume by adaptive octree integration (relative tolerance).")
      .def("mass_properties",
           [](const Solid& s, double tolerance, int max_depth) {
             MassSettings st;
             st.tolerance = tolerance;
             st.max_depth = max_depth;
             SolidMassProperties mp;
             {
               py::gil_scoped_release nogil;
               mp = mass_properties(s, st);
             }
             py::array_t<double> inertia({3, 3});
             for (int r = 0; r < 3; ++r)
               for (int c = 0; c < 3; ++c) inertia.mutable_data()[r * 3 + c] = mp.inertia[c][r];
             py::dict d;
             d["volume"] = mp.volume;
             d["centroid"] = vec3_out(mp.centroid);
             d["inertia"] = inertia;
             d["volume_error"] = mp.volume_error;
             d["depth"] = mp.depth;
             return d;
           },
           py::arg("tolerance") = 1e-3, py::arg("max_depth") = 9,
           "Volume, centroid and inertia tensor (3, 3) about the centroid for unit density, "
           "as a dict with 'volume', 'centroid', 'inertia', 'volume_error', 'depth'.")
      .def("bounds",
           [](const Solid& s) -> py::tuple {
             SolidBounds b;
             {
               py::gil_scoped_release nogil;
               b = solid_bounds(s);
             }
             if (b.box.is_empty()) return py::make_tuple(vec3_out(vec3(NAN)), vec3_out(vec3(NAN)), true);
             return py::make_tuple(vec3_out(b.box.min), vec3_out(b.box.max), bool(b.bounded));
           },
           "Conservative bounds from interval arithmetic: (lo, hi, bounded). Unbounded sides "
           "are ±inf and bounded is False; an empty solid gives NaN corners.")
      .def("__repr__", [](const Solid& s) {
        return "Solid(" + clip(s.field().to_string()) + ", hint " + box_repr(s.bounds_hint()) + ")";
      });
  solid.attr("__array_ufunc__") = py::none();

  m.def("solid", [](const py::object& e) { return Solid(to_expr(e, "solid")); }, py::arg("field"),
        "The solid where `field` (an Expr) is negative.");
  m.def("soft_sphere",
        [](const py::handle& c, double inner, double outer) { return soft_sphere_density(vec3_arg(c, "center"), inner, outer); },
        py::arg("center") = py::make_tuple(0, 0, 0), py::arg("inner") = 0.5, py::arg("outer") = 1.0,
        "Density Expr of a soft sphere: 1 within `inner` of center, falling along the C¹ cubic "
        "1 − 3t² + 2t³ to 0 at `outer`.");
  m.def("threshold",
        [](const py::object& density, double level, const py::object& bounds) {
          Box3 hint = Box3::everything();
          if (!bounds.is_none()) {
            const auto b = pygeom::to_points(bounds, "bounds", false);
            if (b.size() != 2) throw py::value_error("threshold: bounds must be (lo, hi), a (2, 3) array");
            hint = Box3(b[0], b[1]);
          }
          return threshold(to_expr(density, "threshold"), level, hint);
        },
        py::arg("density"), py::arg("level") = 0.5, py::arg("bounds") = py::none(),
        "The solid where a density Expr exceeds `level` (field level − density); `bounds` "
        "(lo, hi) is a box known to contain it.");
  m.def("displace", [](const Solid& s, const py::object& d) { return displace(s, to_expr(d, "displace")); },
        py::arg("solid"), py::arg("d"),
        "Hypertexture: the solid with field f + d (d > 0 carves, d < 0 grows), bounds grown by "
        "an interval bound on |d|.");

  // ------------------------------------------------------------ builders --
  m.def("sphere", [](double r, const py::handle& c) { return sphere(r, vec3_arg(c, "center")); },
        py::arg("r"), py::arg("center") = py::make_tuple(0, 0, 0), "Sphere |p − c| − r (exact distance).");
  m.def("box", [](const py::handle& size, const py::handle& c) { return box(scalar_or_vec3(size, "size"), vec3_arg(c, "center")); },
        py::arg("size"), py::arg("center") = py::make_tuple(0, 0, 0),
        "Axis box of full size `size` (number or 3-vector) centered at `center` (exact distance).");
  m.def("rounded_box",
        [](const py::handle& size, double radius, const py::handle& c) {
          return rounded_box(scalar_or_vec3(size, "size"), radius).translate(vec3_arg(c, "center"));
        },
        py::arg("size"), py::arg("radius"), py::arg("center") = py::make_tuple(0, 0, 0),
        "Box with edges rounded by `radius` (exact distance).");
  m.def("cylinder",
        [](double r, const py::object& h) { return h.is_none() ? cylinder(r) : cylinder(r, h.cast<double>()); },
        py::arg("r"), py::arg("h") = py::none(),
        "Cylinder about z: infinite when h is None, else |z| <= h/2 with flat caps (exact).");
  m.def("cone",
        [](const py::object& radius, const py::object& height, const py::object& half_angle) {
          if (!half_angle.is_none()) {
            if (!radius.is_none() || !height.is_none())
              throw py::value_error("cone: give either half_angle (infinite cone) or radius and height");
            return cone(half_angle.cast<double>());
          }
          if (radius.is_none() || height.is_none())
            throw py::value_error("cone: needs radius and height (capped cone) or half_angle (infinite cone)");
          return cone(radius.cast<double>(), height.cast<double>());
        },
        py::arg("radius") = py::none(), py::arg("height") = py::none(), py::arg("half_angle") = py::none(),
        "Capped cone (base disc of `radius` at z = 0, apex at z = height; a distance bound) or "
        "the infinite double cone of `half_angle` about z (exact).");
  m.def("capsule",
        [](const py::handle& a, const py::handle& b, double r) { return capsule(vec3_arg(a, "a"), vec3_arg(b, "b"), r); },
        py::arg("a"), py::arg("b"), py::arg("r"), "Points within r of the segment ab (exact).");
  m.def("torus", &torus, py::arg("R"), py::arg("r"), "Torus about z, |(√(x²+y²) − R, z)| − r (exact).");
  m.def("ellipsoid",
        [](const py::handle& radii, bool distance) {
          const vec3 r = scalar_or_vec3(radii, "radii");
          return distance ? ellipsoid_distance(r) : ellipsoid(r);
        },
        py::arg("radii"), py::arg("distance") = false,
        "Ellipsoid (x/a)² + (y/b)² + (z/c)² − 1 (algebraic), or with distance=True the "
        "distance-like k0 (k0 − 1) / k1.");
  m.def("superellipsoid",
        [](const py::handle& radii, double k, double r) { return superellipsoid(scalar_or_vec3(radii, "radii"), k, r); },
        py::arg("radii"), py::arg("k"), py::arg("r") = 1.0, "|x/a|^k + |y/b|^k + |z/c|^k − r (algebraic).");
  m.def("superquadric",
        [](const py::handle& radii, double e1, double e2) { return superquadric(scalar_or_vec3(radii, "radii"), e1, e2); },
        py::arg("radii"), py::arg("e1"), py::arg("e2"),
        "Barr's superquadric (|x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1) − 1.");
  m.def("quadric",
        [](const py::handle& mm, const py::handle& b, double d) { return quadric(mat3_arg(mm, "m"), vec3_arg(b, "b"), d); },
        py::arg("m"), py::arg("b") = py::make_tuple(0, 0, 0), py::arg("d") = 0.0,
        "General quadric pᵀ M p + b·p + d (M (3, 3); its symmetric part is used).");
  m.def("plane", [](const py::handle& n, double d) { return half_space(vec3_arg(n, "normal"), d); },
        py::arg("normal"), py::arg("d") = 0.0, "Half-space normal·p + d < 0, field (n·p + d)/|n| (exact).");
  m.def("half_space", [](const py::handle& n, double d) { return half_space(vec3_arg(n, "normal"), d); },
        py::arg("normal"), py::arg("d") = 0.0, "Same as plane().");
  m.def("gyroid", &gyroid, py::arg("period"), py::arg("thickness") = 0.0,
        "Gyroid sheet |g| − thickness (thickness > 0) or network g < 0 (thickness 0). Unbounded.");
  m.def("tpms", [](const std::string& kind, double period, double thickness) { return tpms(tpms_arg(kind), period, thickness); },
        py::arg("kind"), py::arg("period"), py::arg("thickness") = 0.0,
        "Triply periodic surface: kind 'gyroid', 'schwarz_p' or 'diamond'.");
  m.def("blobby",
        [](const py::sequence& skeletons, const std::string& falloff, double iso, double blobbiness) {
          std::vector<Skeleton> sk;
          for (std::size_t i = 0; i < skeletons.size(); ++i) sk.push_back(skeleton_arg(skeletons[i], i));
          return blobby(sk, falloff_arg(falloff), iso, blobbiness);
        },
        py::arg("skeletons"), py::arg("falloff") = "wyvill", py::arg("iso") = 0.5, py::arg("blobbiness") = 1.0,
        "Skeletal solid where Σ wᵢ F(rᵢ) > iso. Each skeleton is a dict "
        "{'point': p | 'segment': [a, b] | 'triangle': [a, b, c], 'radius': R, 'weight': w=1} "
        "or a tuple ('point', p, R[, w]), ('segment', a, b, R[, w]), ('triangle', a, b, c, R[, w]). "
        "falloff: 'wyvill', 'blinn' (exp(−B r²/R²), B = blobbiness) or 'metaball'.");

  // ----------------------------------------------------------------- CSG --
  m.def("union", [](const py::args& a) { return unite(solids_arg(a, "union")); },
        "Union of solids (balanced min tree): union(a, b, ...) or union([a, b, ...]).");
  m.def("intersection", [](const py::args& a) { return intersect(solids_arg(a, "intersection")); },
        "Intersection of solids (balanced max tree).");
  m.def("difference", &difference, py::arg("a"), py::arg("b"), "a − b = max(f_a, −f_b).");
  m.def("complement", &complement, py::arg("a"), "~a = −f_a.");
  m.def("smooth_union", &smooth_union, py::arg("a"), py::arg("b"), py::arg("r"),
        "Blended union with blend radius r (polynomial smooth min).");
  m.def("smooth_intersection", &smooth_intersection, py::arg("a"), py::arg("b"), py::arg("r"));
  m.def("smooth_difference", &smooth_difference, py::arg("a"), py::arg("b"), py::arg("r"));
  m.def("linear_array",
        [](const Solid& s, int count, const py::handle& step) { return linear_array(s, count, vec3_arg(step, "step")); },
        py::arg("solid"), py::arg("count"), py::arg("step"), "Union of count copies translated by i·step.");
  m.def("polar_array",
        [](const Solid& s, int count, const py::handle& axis, double angle) {
          return polar_array(s, count, vec3_arg(axis, "axis"), angle);
        },
        py::arg("solid"), py::arg("count"), py::arg("axis") = py::make_tuple(0, 0, 1),
        py::arg("angle") = 2 * std::numbers::pi,
        "Union of count copies rotated about axis by i·angle/count.");
}
