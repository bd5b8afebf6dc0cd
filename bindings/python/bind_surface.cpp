// Python bindings of the surface module: BezierPatch, BSplineSurface, the
// constructors and tessellation into libgeom.Mesh. Grids are (nu, nv, 3)
// arrays indexed [i][j] with i along u; batch evaluators release the GIL and
// write straight into the returned numpy array.
#include <numbers>
#include <optional>
#include <string>

#include <geom/surface/bezier_patch.hpp>
#include <geom/surface/bspline_surface.hpp>
#include <geom/surface/constructors.hpp>
#include <geom/surface/tessellate.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using namespace geom;
using pygeom::f64array;

namespace {

struct Grid {
  std::vector<vec3> pts;
  int nu = 0, nv = 0;
};

Grid to_grid(const py::handle& obj, const char* name) {
  auto a = f64array::ensure(obj);
  if (!a || a.ndim() != 3 || (a.shape(2) != 3 && a.shape(2) != 2))
    throw py::value_error(std::string(name) + ": expected shape (nu, nv, 3) or (nu, nv, 2), got " +
                          (a ? pygeom::shape_str(a) : std::string("a non-numeric object")));
  Grid g;
  g.nu = static_cast<int>(a.shape(0));
  g.nv = static_cast<int>(a.shape(1));
  const auto d = static_cast<std::size_t>(a.shape(2));
  g.pts.assign(static_cast<std::size_t>(g.nu) * static_cast<std::size_t>(g.nv), vec3(0.0));
  for (std::size_t k = 0; k < g.pts.size(); ++k)
    for (std::size_t c = 0; c < d; ++c) g.pts[k][static_cast<int>(c)] = a.data()[k * d + c];
  return g;
}

std::vector<double> to_weights(const py::object& obj, const Grid& g) {
  if (obj.is_none()) return {};
  auto a = f64array::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(0) != g.nu || a.shape(1) != g.nv)
    throw py::value_error("weights: expected shape (" + std::to_string(g.nu) + ", " + std::to_string(g.nv) + "), got " +
                          (a ? pygeom::shape_str(a) : std::string("a non-numeric object")));
  return {a.data(), a.data() + a.size()};
}

std::vector<double> to_doubles(const py::handle& obj, const char* name) {
  auto a = f64array::ensure(obj);
  if (!a || a.ndim() != 1)
    throw py::value_error(std::string(name) + ": expected a 1-d array of numbers, got " +
                          (a ? pygeom::shape_str(a) : std::string("a non-numeric object")));
  return {a.data(), a.data() + a.size()};
}

py::array_t<double> grid_out(const std::vector<vec3>& g, int nu, int nv) {
  py::array_t<double> a({static_cast<py::ssize_t>(nu), static_cast<py::ssize_t>(nv), py::ssize_t{3}});
  std::copy(reinterpret_cast<const double*>(g.data()), reinterpret_cast<const double*>(g.data()) + 3 * g.size(), a.mutable_data());
  return a;
}

py::object weights_out(const std::vector<double>& w, int nu, int nv) {
  if (w.empty()) return py::none();
  py::array_t<double> a({static_cast<py::ssize_t>(nu), static_cast<py::ssize_t>(nv)});
  std::copy(w.begin(), w.end(), a.mutable_data());
  return py::object(std::move(a));
}

py::array_t<double> derivs_out(const std::vector<vec3>& d, int order) {
  const auto W = static_cast<py::ssize_t>(order + 1);
  py::array_t<double> a({W, W, py::ssize_t{3}});
  std::copy(reinterpret_cast<const double*>(d.data()), reinterpret_cast<const double*>(d.data()) + 3 * d.size(), a.mutable_data());
  return a;
}

py::dict curvature_out(const SurfaceCurvature& c) {
  py::dict d;
  d["gaussian"] = c.gaussian;
  d["mean"] = c.mean;
  d["k1"] = c.k1;
  d["k2"] = c.k2;
  d["dir1"] = pygeom::from_vec3(c.dir1);
  d["dir2"] = pygeom::from_vec3(c.dir2);
  return d;
}

mat4 to_mat4(const py::handle& obj) {
  auto a = f64array::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error("matrix: expected shape (4, 4), got " + (a ? pygeom::shape_str(a) : std::string("?")));
  mat4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = a.data()[r * 4 + c];
  return m;
}

// evaluate/normal at scalars or equal-shaped arrays.
template <class F, class B>
py::object pointwise(const py::object& u, const py::object& v, F&& scalar, B&& batch) {
  auto a = f64array::ensure(u), b = f64array::ensure(v);
  if (!a || !b) throw py::value_error("u, v: expected numbers or arrays of numbers");
  if (a.ndim() == 0 && b.ndim() == 0) return pygeom::from_vec3(scalar(a.data()[0], b.data()[0]));
  std::vector<py::ssize_t> sa(a.shape(), a.shape() + a.ndim()), sb(b.shape(), b.shape() + b.ndim());
  if (sa != sb)
    throw py::value_error("u, v: expected equal shapes, got u " + pygeom::shape_str(a) + " and v " + pygeom::shape_str(b));
  sa.push_back(3);
  py::array_t<double> out(sa);
  const auto n = static_cast<std::size_t>(a.size());
  const double* pu = a.data();
  const double* pv = b.data();
  auto* o = reinterpret_cast<vec3*>(out.mutable_data());
  {
    py::gil_scoped_release release;
    batch(std::span<const double>(pu, n), std::span<const double>(pv, n), std::span<vec3>(o, n));
  }
  return py::object(std::move(out));
}

using pygeom::num;

TessellationOptions tess_options(double tol, std::optional<double> angle, int max_depth) {
  TessellationOptions o;
  o.tolerance = tol;
  o.angle = angle;
  o.max_depth = max_depth;
  return o;
}

}  // namespace

void bind_surface(py::module_& m) {
  py::class_<BezierPatch>(m, "BezierPatch",
                          "Tensor-product Bezier patch on [0, 1]^2 (rational with weights). control_grid is "
                          "(nu, nv, 3) indexed [i][j], i along u. Immutable.")
      .def(py::init([](const py::object& grid, const py::object& weights) {
             Grid g = to_grid(grid, "control_grid");
             auto w = to_weights(weights, g);
             return BezierPatch(std::move(g.pts), g.nu, g.nv, std::move(w));
           }),
           py::arg("control_grid"), py::arg("weights") = py::none())
      .def_property_readonly("control_grid", [](const BezierPatch& p) { return grid_out(p.control_grid(), p.rows(), p.cols()); })
      .def_property_readonly("weights", [](const BezierPatch& p) { return weights_out(p.weights(), p.rows(), p.cols()); })
      .def_property_readonly("degree_u", &BezierPatch::degree_u)
      .def_property_readonly("degree_v", &BezierPatch::degree_v)
      .def_property_readonly("is_rational", &BezierPatch::is_rational)
      .def_property_readonly("domain_u", [](const BezierPatch&) { return py::make_tuple(0.0, 1.0); })
      .def_property_readonly("domain_v", [](const BezierPatch&) { return py::make_tuple(0.0, 1.0); })
      .def("evaluate",
           [](const BezierPatch& p, const py::object& u, const py::object& v) {
             return pointwise(
                 u, v, [&](double a, double b) { return p.evaluate(a, b); },
                 [&](std::span<const double> us, std::span<const double> vs, std::span<vec3> out) {
                   for (std::size_t k = 0; k < us.size(); ++k) out[k] = p.evaluate(us[k], vs[k]);
                 });
           },
           py::arg("u"), py::arg("v"), "Nested de Casteljau (rows, then the column): (3,) or shape + (3,).")
      .def("evaluate_columns_first",
           [](const BezierPatch& p, double u, double v) { return pygeom::from_vec3(p.evaluate_columns_first(u, v)); },
           py::arg("u"), py::arg("v"), "The same point with the columns (along u) evaluated first.")
      .def("derivatives", [](const BezierPatch& p, double u, double v, int order) { return derivs_out(p.derivatives(u, v, order), order); },
           py::arg("u"), py::arg("v"), py::arg("order") = 1, "(order+1, order+1, 3), [k][l] = d^{k+l}S/du^k dv^l.")
      .def("normal", [](const BezierPatch& p, double u, double v) { return pygeom::from_vec3(p.normal(u, v)); }, py::arg("u"), py::arg("v"))
      .def("curvature", [](const BezierPatch& p, double u, double v) { return curvature_out(p.curvature(u, v)); }, py::arg("u"), py::arg("v"))
      .def("subdivide", [](const BezierPatch& p, double u, double v) {
             auto q = p.subdivide(u, v);
             return py::make_tuple(q[0], q[1], q[2], q[3]);
           },
           py::arg("u") = 0.5, py::arg("v") = 0.5, "Four sub-patches: (low u, low v), (high u, low v), (low u, high v), (high u, high v).")
      .def("split_u", &BezierPatch::split_u, py::arg("u"))
      .def("split_v", &BezierPatch::split_v, py::arg("v"))
      .def("elevate_degree", &BezierPatch::elevate_degree, py::arg("times_u") = 1, py::arg("times_v") = 1)
      .def("iso_curve_u", &BezierPatch::iso_curve_u, py::arg("v"), "The curve along u at fixed v.")
      .def("iso_curve_v", &BezierPatch::iso_curve_v, py::arg("u"), "The curve along v at fixed u.")
      .def("boundary", &BezierPatch::boundary, py::arg("side"), "0: v=0, 1: u=1, 2: v=1, 3: u=0.")
      .def("bounding_box", &BezierPatch::bounding_box)
      .def("flatness", &BezierPatch::flatness)
      .def("transform", [](const BezierPatch& p, const py::object& mtx) { return p.transform(to_mat4(mtx)); }, py::arg("matrix"))
      .def("to_bspline", &BezierPatch::to_bspline)
      .def_property_readonly("knots_u", [](const BezierPatch& p) {
             std::vector<double> k(static_cast<std::size_t>(2 * (p.degree_u() + 1)), 0.0);
             std::fill(k.begin() + p.degree_u() + 1, k.end(), 1.0);
             return pygeom::from_doubles(std::move(k));
           }, "Clamped Bezier knots: degree_u + 1 zeros, then as many ones.")
      .def_property_readonly("knots_v", [](const BezierPatch& p) {
             std::vector<double> k(static_cast<std::size_t>(2 * (p.degree_v() + 1)), 0.0);
             std::fill(k.begin() + p.degree_v() + 1, k.end(), 1.0);
             return pygeom::from_doubles(std::move(k));
           }, "Clamped Bezier knots: degree_v + 1 zeros, then as many ones.")
      .def("evaluate_grid",
           [](const BezierPatch& p, const py::object& u, const py::object& v) {
             // The patch as a one-span B-spline surface: the same points, the tensor evaluator.
             const BSplineSurface s = p.to_bspline();
             const auto us = to_doubles(u, "us"), vs = to_doubles(v, "vs");
             py::array_t<double> out({static_cast<py::ssize_t>(us.size()), static_cast<py::ssize_t>(vs.size()), py::ssize_t{3}});
             auto* o = reinterpret_cast<vec3*>(out.mutable_data());
             {
               py::gil_scoped_release release;
               s.evaluate_grid(us, vs, std::span<vec3>(o, us.size() * vs.size()), Threads::Auto);
             }
             return out;
           },
           py::arg("us"), py::arg("vs"), "Tensor grid: (len(us), len(vs), 3).")
      .def("closest_point",
           [](const BezierPatch& p, const py::object& q) {
             const auto c = p.to_bspline().closest_point(pygeom::to_vec3(q, "point"));
             return py::make_tuple(c.u, c.v, pygeom::from_vec3(c.point), c.distance);
           },
           py::arg("point"), "(u, v, point, distance) of the nearest surface point.")
      .def("to_bezier", [](const BezierPatch& p) { return std::vector<std::vector<BezierPatch>>{{p}}; },
           "[[self]]: the patch is its own Bezier decomposition (as BSplineSurface.to_bezier).")
      .def("tessellate", [](const BezierPatch& p, double tol, std::optional<double> angle, int depth) {
             py::gil_scoped_release release;
             return tessellate(p, tess_options(tol, angle, depth));
           },
           py::arg("tolerance") = 1e-3, py::arg("angle") = py::none(), py::arg("max_depth") = 12)
      .def("__repr__", [](const BezierPatch& p) {
        return "BezierPatch(degree_u=" + std::to_string(p.degree_u()) + ", degree_v=" + std::to_string(p.degree_v()) +
               ", rational=" + (p.is_rational() ? "True" : "False") + ")";
      });

  py::class_<BSplineSurface>(m, "BSplineSurface",
                             "Tensor-product B-spline surface (NURBS with weights). control_grid is (nu, nv, 3) "
                             "indexed [i][j], i along u. Knots default to clamped uniform on [0, 1]; a periodic "
                             "direction takes the nu+1 (nv+1) breakpoints of one period as knots. Immutable.")
      .def(py::init([](const py::object& grid, int du, int dv, const py::object& ku, const py::object& kv,
                       const py::object& weights, bool pu, bool pv) {
             Grid g = to_grid(grid, "control_grid");
             BSplineSurface::Spec s;
             s.degree_u = du;
             s.degree_v = dv;
             // (An empty Spec knot vector means the default: an empty array given is a mistake, not that.)
             const auto knots = [](const py::object& k, const char* name) {
               std::vector<double> v = to_doubles(k, name);
               if (v.empty())
                 throw py::value_error(std::string(name) +
                                       ": got an empty array; pass None (the default) for clamped uniform knots");
               return v;
             };
             if (!ku.is_none()) s.knots_u = knots(ku, "knots_u");
             if (!kv.is_none()) s.knots_v = knots(kv, "knots_v");
             s.weights = to_weights(weights, g);
             s.periodic_u = pu;
             s.periodic_v = pv;
             return BSplineSurface(std::move(g.pts), g.nu, g.nv, s);
           }),
           py::arg("control_grid"), py::arg("degree_u") = 3, py::arg("degree_v") = 3, py::arg("knots_u") = py::none(),
           py::arg("knots_v") = py::none(), py::arg("weights") = py::none(), py::arg("periodic_u") = false,
           py::arg("periodic_v") = false)
      .def_property_readonly("control_grid", [](const BSplineSurface& s) { return grid_out(s.control_grid(), s.rows(), s.cols()); })
      .def_property_readonly("knots_u", [](const BSplineSurface& s) { return pygeom::from_doubles(std::vector<double>(s.knots_u())); })
      .def_property_readonly("knots_v", [](const BSplineSurface& s) { return pygeom::from_doubles(std::vector<double>(s.knots_v())); })
      .def_property_readonly("weights", [](const BSplineSurface& s) { return weights_out(s.weights(), s.rows(), s.cols()); })
      .def_property_readonly("degree_u", &BSplineSurface::degree_u)
      .def_property_readonly("degree_v", &BSplineSurface::degree_v)
      .def_property_readonly("is_rational", &BSplineSurface::is_rational)
      .def_property_readonly("is_periodic_u", &BSplineSurface::is_periodic_u)
      .def_property_readonly("is_periodic_v", &BSplineSurface::is_periodic_v)
      .def_property_readonly("domain_u", [](const BSplineSurface& s) { return py::make_tuple(s.domain_u().lo, s.domain_u().hi); })
      .def_property_readonly("domain_v", [](const BSplineSurface& s) { return py::make_tuple(s.domain_v().lo, s.domain_v().hi); })
      .def("evaluate",
           [](const BSplineSurface& s, const py::object& u, const py::object& v, bool parallel) {
             return pointwise(
                 u, v, [&](double a, double b) { return s.evaluate(a, b); },
                 [&](std::span<const double> us, std::span<const double> vs, std::span<vec3> out) {
                   s.evaluate(us, vs, out, parallel ? Threads::Auto : Threads::Single);
                 });
           },
           py::arg("u"), py::arg("v"), py::arg("parallel") = true,
           "Point at scalars (3,), or at equal-shaped arrays of (u, v) pairs: shape + (3,).")
      .def("evaluate_grid",
           [](const BSplineSurface& s, const py::object& u, const py::object& v, bool parallel) {
             const auto us = to_doubles(u, "us"), vs = to_doubles(v, "vs");
             py::array_t<double> out({static_cast<py::ssize_t>(us.size()), static_cast<py::ssize_t>(vs.size()), py::ssize_t{3}});
             auto* o = reinterpret_cast<vec3*>(out.mutable_data());
             {
               py::gil_scoped_release release;
               s.evaluate_grid(us, vs, std::span<vec3>(o, us.size() * vs.size()), parallel ? Threads::Auto : Threads::Single);
             }
             return out;
           },
           py::arg("us"), py::arg("vs"), py::arg("parallel") = true,
           "Tensor grid: (len(us), len(vs), 3); basis once per u and once per v.")
      .def("derivatives", [](const BSplineSurface& s, double u, double v, int order) { return derivs_out(s.derivatives(u, v, order), order); },
           py::arg("u"), py::arg("v"), py::arg("order") = 1, "(order+1, order+1, 3), [k][l] = d^{k+l}S/du^k dv^l.")
      .def("normal",
           [](const BSplineSurface& s, const py::object& u, const py::object& v) {
             return pointwise(
                 u, v, [&](double a, double b) { return s.normal(a, b); },
                 [&](std::span<const double> us, std::span<const double> vs, std::span<vec3> out) { s.normals(us, vs, out); });
           },
           py::arg("u"), py::arg("v"), "Unit normal Su x Sv (limit normal at poles).")
      .def("curvature", [](const BSplineSurface& s, double u, double v) { return curvature_out(s.curvature(u, v)); }, py::arg("u"), py::arg("v"),
           "dict with gaussian, mean, k1, k2, dir1, dir2.")
      .def("insert_knot_u", &BSplineSurface::insert_knot_u, py::arg("u"), py::arg("times") = 1)
      .def("insert_knot_v", &BSplineSurface::insert_knot_v, py::arg("v"), py::arg("times") = 1)
      .def("refine_knots_u", [](const BSplineSurface& s, const py::object& k) { return s.refine_knots_u(to_doubles(k, "knots")); }, py::arg("knots"))
      .def("refine_knots_v", [](const BSplineSurface& s, const py::object& k) { return s.refine_knots_v(to_doubles(k, "knots")); }, py::arg("knots"))
      .def("split_u", &BSplineSurface::split_u, py::arg("u"))
      .def("split_v", &BSplineSurface::split_v, py::arg("v"))
      .def("subdivide", [](const BSplineSurface& s, double u, double v) {
             auto [lo, hi] = s.split_u(u);
             auto [a, c] = lo.split_v(v);
             auto [b, d] = hi.split_v(v);
             return py::make_tuple(a, b, c, d);
           },
           py::arg("u"), py::arg("v"), "Four pieces: (low u, low v), (high u, low v), (low u, high v), (high u, high v).")
      .def("elevate_degree", &BSplineSurface::elevate_degree, py::arg("times_u") = 1, py::arg("times_v") = 1)
      .def("clamped", &BSplineSurface::clamped)
      .def("to_bezier", &BSplineSurface::to_bezier, "Bezier patches as a list (over u spans) of lists (over v spans).")
      .def("iso_curve_u", &BSplineSurface::iso_curve_u, py::arg("v"))
      .def("iso_curve_v", &BSplineSurface::iso_curve_v, py::arg("u"))
      .def("transform", [](const BSplineSurface& s, const py::object& mtx) { return s.transform(to_mat4(mtx)); }, py::arg("matrix"))
      .def("bounding_box", &BSplineSurface::bounding_box)
      .def("closest_point",
           [](const BSplineSurface& s, const py::object& p) {
             const auto c = s.closest_point(pygeom::to_vec3(p, "point"));
             return py::make_tuple(c.u, c.v, pygeom::from_vec3(c.point), c.distance);
           },
           py::arg("point"), "(u, v, point, distance) of the nearest surface point.")
      .def("tessellate", [](const BSplineSurface& s, double tol, std::optional<double> angle, int depth) {
             py::gil_scoped_release release;
             return tessellate(s, tess_options(tol, angle, depth));
           },
           py::arg("tolerance") = 1e-3, py::arg("angle") = py::none(), py::arg("max_depth") = 12,
           "Adaptive, crack-free Mesh within the chord tolerance (normals and uvs included).")
      .def("tessellate_uniform", [](const BSplineSurface& s, int nu, int nv) {
             py::gil_scoped_release release;
             return tessellate_uniform(s, nu, nv);
           },
           py::arg("samples_u"), py::arg("samples_v"))
      .def("__repr__", [](const BSplineSurface& s) {
        return "BSplineSurface(degree_u=" + std::to_string(s.degree_u()) + ", degree_v=" + std::to_string(s.degree_v()) +
               ", grid=(" + std::to_string(s.rows()) + ", " + std::to_string(s.cols()) + "), domain_u=(" + num(s.domain_u().lo) +
               ", " + num(s.domain_u().hi) + "), domain_v=(" + num(s.domain_v().lo) + ", " + num(s.domain_v().hi) +
               "), rational=" + (s.is_rational() ? "True" : "False") + ")";
      });

  m.def("revolve",
        [](const BSplineCurve& c, const py::object& o, const py::object& a, double angle) {
          return revolve(c, pygeom::to_vec3(o, "axis_point"), pygeom::to_vec3(a, "axis_dir"), angle);
        },
        py::arg("profile"), py::arg("axis_point") = py::make_tuple(0.0, 0.0, 0.0),
        py::arg("axis_dir") = py::make_tuple(0.0, 0.0, 1.0), py::arg("angle") = 2 * std::numbers::pi,
        "Exact surface of revolution: u around the axis, v along the profile.");
  m.def("extrude", [](const BSplineCurve& c, const py::object& v) { return extrude(c, pygeom::to_vec3(v, "vector")); },
        py::arg("curve"), py::arg("vector"));
  m.def("ruled", &ruled, py::arg("c0"), py::arg("c1"), "Ruled surface: S(u,0) = c0, S(u,1) = c1, straight in v.");
  m.def("coons", &coons, py::arg("c0"), py::arg("c1"), py::arg("d0"), py::arg("d1"), py::arg("tolerance") = 0.0,
        "Bilinear Coons patch: S(u,0)=c0, S(u,1)=c1, S(0,v)=d0, S(1,v)=d1. Rational (NURBS) curves need "
        "tolerance > 0: they are first approximated by polynomial cubics within it.");
  m.def("sweep",
        [](const BSplineCurve& profile, const BSplineCurve& path, const std::string& frame, int sections,
           double twist) {
          SweepOptions o;
          if (frame == "translation") o.frame = SweepOptions::Frame::Translation;
          else if (frame == "rmf" || frame == "rotation_minimizing") o.frame = SweepOptions::Frame::RotationMinimizing;
          else throw py::value_error("sweep: frame must be 'translation' or 'rmf', got '" + frame + "'");
          o.sections = sections;
          o.twist = twist;
          return sweep(profile, path, o);
        },
        py::arg("profile"), py::arg("path"), py::arg("frame") = "translation", py::arg("sections") = 0,
        py::arg("twist") = 0.0,
        "Sweep profile along path. frame='translation': profile(u) + path(v) - path(start), exact. "
        "frame='rmf': the profile (given about path(start), in the plane normal to the start "
        "tangent) turns with the rotation-minimizing frame, plus `twist` radians about the tangent "
        "from start to end; `sections` rigid copies skinned cubically (0: automatic).");
  m.def("interpolate_surface",
        [](const py::object& pts, int du, int dv) {
          Grid g = to_grid(pts, "points");
          return interpolate_surface(g.pts, g.nu, g.nv, du, dv);
        },
        py::arg("points"), py::arg("degree_u") = 3, py::arg("degree_v") = 3, "Global interpolation of an (nu, nv, 3) grid.");
}
