// Python bindings of the L-systems of the procedural module: LSystem
// (immutable; derive returns a new system), TurtleSegments (numpy views of
// the turtle's segments) and the geometry (tubes, solid).
#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include <geom/core/error.hpp>
#include <geom/procedural/lsystem.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using namespace geom;

namespace {

/// The segments of one interpretation, with numpy accessors.
struct TurtleSegments {
  std::vector<TurtleSegment> segments;
};

std::vector<LRule> to_rules(const py::handle& obj) {
  std::vector<LRule> out;
  if (py::isinstance<py::str>(obj)) {
    // One rule per line; blank lines and lines starting with '#' are skipped.
    std::istringstream in(obj.cast<std::string>());
    std::string line;
    while (std::getline(in, line)) {
      const auto b = line.find_first_not_of(" \t\r");
      if (b == std::string::npos || line[b] == '#') continue;
      out.emplace_back(line);
    }
    return out;
  }
  if (!py::isinstance<py::sequence>(obj))
    throw py::type_error("rules: expected a string or a sequence of strings and (string, probability) pairs, got " +
                         std::string(py::str(py::type::of(obj).attr("__name__"))));
  std::size_t i = 0;
  for (const auto item : obj.cast<py::sequence>()) {
    if (py::isinstance<py::str>(item)) {
      out.emplace_back(item.cast<std::string>());
    } else if (py::isinstance<py::sequence>(item) && py::len(item) == 2 &&
               py::isinstance<py::str>(item.cast<py::sequence>()[0])) {
      const auto pair = item.cast<py::sequence>();
      out.emplace_back(pair[0].cast<std::string>(), pair[1].cast<double>());
    } else {
      throw py::type_error("rules[" + std::to_string(i) +
                           "]: expected a string or a (string, probability) pair, got " +
                           std::string(py::str(py::type::of(item).attr("__name__"))));
    }
    ++i;
  }
  return out;
}

TurtleSettings turtle(double angle, double step, double width, double width_factor, bool taper,
                      const py::handle& position, const py::handle& heading, const py::handle& up,
                      const py::handle& tropism, double elasticity, const std::string& draw,
                      const std::string& move) {
  TurtleSettings t;
  t.angle = angle;
  t.step = step;
  t.width = width;
  t.width_factor = width_factor;
  t.taper = taper;
  t.position = pygeom::to_vec3(position, "position");
  t.heading = pygeom::to_vec3(heading, "heading");
  t.up = pygeom::to_vec3(up, "up");
  t.tropism = pygeom::to_vec3(tropism, "tropism");
  t.elasticity = elasticity;
  t.draw = draw;
  t.move = move;
  return t;
}

py::object segment_array(const TurtleSegments& s, int what) {
  const auto n = static_cast<py::ssize_t>(s.segments.size());
  if (what <= 1) {
    std::vector<vec3> p(s.segments.size());
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = what == 0 ? s.segments[i].a : s.segments[i].b;
    return pygeom::from_points(std::move(p));
  }
  if (what == 2) {
    std::vector<double> r(2 * s.segments.size());
    for (std::size_t i = 0; i < s.segments.size(); ++i) {
      r[2 * i] = s.segments[i].radius_a;
      r[2 * i + 1] = s.segments[i].radius_b;
    }
    return pygeom::adopt(std::move(r), {n, 2});
  }
  std::vector<std::int64_t> v(s.segments.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = what == 3 ? s.segments[i].depth : s.segments[i].parent;
  return pygeom::adopt(std::move(v), {n});
}

#define LIBGEOM_TURTLE_ARGS                                                                                  \
  py::arg("angle") = 90.0, py::arg("step") = 1.0, py::arg("width") = 0.1, py::arg("width_factor") = 0.7,   \
      py::arg("taper") = true, py::arg("position") = std::vector<double>{0, 0, 0},                           \
      py::arg("heading") = std::vector<double>{0, 0, 1}, py::arg("up") = std::vector<double>{0, -1, 0},      \
      py::arg("tropism") = std::vector<double>{0, 0, 0}, py::arg("elasticity") = 0.0, py::arg("draw") = "F",  \
      py::arg("move") = "f"

}  // namespace

void bind_procedural_lsystem(py::module_& m) {
  py::class_<TurtleSegments>(
      m, "TurtleSegments",
      "Segments drawn by the turtle: a, b (n, 3) end points, radii (n, 2) start/end radius, depth (n,) branch "
      "nesting, parent (n,) index of the segment each starts from (-1 at a root).")
      .def(py::init([](const py::handle& a, const py::handle& b, const py::handle& radii, const py::handle& depth,
                       const py::handle& parent) {
             TurtleSegments out;
             const auto pa = pygeom::to_points(a, "a");
             const auto pb = pygeom::to_points(b, "b");
             const std::size_t n = pa.size();
             if (pb.size() != n)
               throw py::value_error("b: expected shape (" + std::to_string(n) + ", 3) like a, got (" +
                                     std::to_string(pb.size()) + ", 3)");
             auto r = pygeom::f64array::ensure(radii);
             if (!r || !((r.ndim() == 2 && r.shape(0) == static_cast<py::ssize_t>(n) && r.shape(1) == 2) ||
                         (r.ndim() == 1 && r.shape(0) == static_cast<py::ssize_t>(n))))
               throw py::value_error("radii: expected shape (" + std::to_string(n) + ", 2) or (" + std::to_string(n) +
                                     ",), got " + (r ? pygeom::shape_str(r) : std::string("a non-array")));
             const auto ints = [n](const py::handle& h, const char* name) {
               std::vector<std::int64_t> v(n, 0);
               if (h.is_none()) return v;
               auto arr = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(h);
               if (!arr || arr.ndim() != 1 || arr.shape(0) != static_cast<py::ssize_t>(n))
                 throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(n) + ",), got " +
                                       (arr ? pygeom::shape_str(arr) : std::string("a non-array")));
               std::copy(arr.data(), arr.data() + n, v.begin());
               return v;
             };
             const auto d = ints(depth, "depth");
             std::vector<std::int64_t> p = ints(parent, "parent");
             if (parent.is_none()) p.assign(n, -1);
             out.segments.resize(n);
             for (std::size_t i = 0; i < n; ++i) {
               auto& sg = out.segments[i];
               sg.a = pa[i];
               sg.b = pb[i];
               sg.radius_a = r.ndim() == 2 ? r.data()[2 * i] : r.data()[i];
               sg.radius_b = r.ndim() == 2 ? r.data()[2 * i + 1] : r.data()[i];
               sg.depth = static_cast<int>(d[i]);
               sg.parent = p[i];
             }
             return out;
           }),
           py::arg("a"), py::arg("b"), py::arg("radii"), py::arg("depth") = py::none(), py::arg("parent") = py::none(),
           "Segments from arrays: a, b (n, 3), radii (n, 2) or (n,), optional depth and parent (n,) integers "
           "(parent -1 = none; a segment continues its parent's tube when the depths match and it starts at the "
           "parent's end).")
      .def_property_readonly("a", [](const TurtleSegments& s) { return segment_array(s, 0); })
      .def_property_readonly("b", [](const TurtleSegments& s) { return segment_array(s, 1); })
      .def_property_readonly("radii", [](const TurtleSegments& s) { return segment_array(s, 2); })
      .def_property_readonly("depth", [](const TurtleSegments& s) { return segment_array(s, 3); })
      .def_property_readonly("parent", [](const TurtleSegments& s) { return segment_array(s, 4); })
      .def("__len__", [](const TurtleSegments& s) { return s.segments.size(); })
      .def(
          "tubes",
          [](const TurtleSegments& s, int sides, double max_joint_angle) {
            py::gil_scoped_release nogil;
            return tubes(s.segments, {.sides = sides, .max_joint_angle = max_joint_angle});
          },
          py::kw_only(), py::arg("sides") = 8, py::arg("max_joint_angle") = 75.0,
          "Swept tubes (a Mesh): one closed tube per branch chain, mitred joints up to max_joint_angle degrees.")
      .def(
          "solid",
          [](const TurtleSegments& s, double min_radius) {
            py::gil_scoped_release nogil;
            return branch_solid(s.segments, {.min_radius = min_radius});
          },
          py::kw_only(), py::arg("min_radius") = 0.0,
          "Blobby Solid whose skeleton is the segments (thickness = segment radius; mesh it with libgeom.mesh).")
      .def("__repr__", [](const TurtleSegments& s) {
        int depth = 0;
        for (const auto& g : s.segments) depth = std::max(depth, g.depth);
        return "TurtleSegments(n=" + std::to_string(s.segments.size()) + ", max_depth=" + std::to_string(depth) + ")";
      });

  m.def(
      "leaves",
      [](const py::sequence& polygons, double thickness) {
        std::vector<std::vector<vec3>> polys;
        for (std::size_t i = 0; i < py::len(polygons); ++i)
          polys.push_back(pygeom::to_points(polygons[i], ("polygons[" + std::to_string(i) + "]").c_str()));
        py::gil_scoped_release nogil;
        return leaves(polys, thickness);
      },
      py::arg("polygons"), py::arg("thickness"),
      "Each polygon ((k, 3) array) as a closed slab of the given thickness centred on its plane (a Mesh).");

  py::class_<LSystem>(
      m, "LSystem",
      "A parametric, stochastic, context-sensitive L-system (rule syntax: docs/procedural-lsystem.md).\n\n"
      "LSystem(axiom, rules, *, seed=0, ignore='', constants=None, max_length=10_000_000); rules is a list of\n"
      "rule strings or (rule, probability) pairs, or one string with a rule per line. Immutable: derive(n)\n"
      "returns a new system.")
      .def(py::init([](const std::string& axiom, const py::object& rules, std::uint64_t seed, const std::string& ignore,
                       const py::object& constants, std::size_t max_length) {
             LSystemOptions o;
             o.seed = seed;
             o.ignore = ignore;
             o.max_length = max_length;
             if (!constants.is_none())
               for (const auto& [k, v] : constants.cast<py::dict>()) {
                 const std::string name = py::str(k);
                 if (!py::isinstance<py::float_>(v) && !py::isinstance<py::int_>(v) &&
                     !py::isinstance(v, py::module_::import("numpy").attr("number")))
                   throw py::type_error("constants['" + name + "']: expected a number, got " +
                                        std::string(py::str(py::type::of(v).attr("__name__"))));
                 o.constants[name] = v.cast<double>();
               }
             return LSystem(axiom, to_rules(rules), o);
           }),
           py::arg("axiom"), py::arg("rules") = py::list(), py::kw_only(), py::arg("seed") = 0,
           py::arg("ignore") = "", py::arg("constants") = py::none(), py::arg("max_length") = 10'000'000)
      .def(
          "derive",
          [](const LSystem& s, int n) {
            py::gil_scoped_release nogil;
            return s.derive(n);
          },
          py::arg("n") = 1, "A new LSystem n derivation steps further (this one is unchanged).")
      .def_property_readonly("word", [](const LSystem& s) { return s.word().str(); },
                             "The current word as text, parameters in shortest round-trip form: 'F(1.5)+F'.")
      .def_property_readonly("symbols", [](const LSystem& s) { return s.word().symbols(); },
                             "The symbols of the current word without parameters.")
      .def_property_readonly(
          "modules",
          [](const LSystem& s) {
            py::list out;
            for (std::size_t i = 0; i < s.word().size(); ++i) {
              const auto p = s.word().params(i);
              out.append(py::make_tuple(std::string(1, s.word().symbol(i)), py::tuple(py::cast(std::vector<double>(p.begin(), p.end())))));
            }
            return out;
          },
          "The current word as a list of (symbol, params tuple).")
      .def_property_readonly("steps", &LSystem::steps, "Derivation steps applied since the axiom.")
      .def_property_readonly("axiom", [](const LSystem& s) { return s.axiom().str(); })
      .def_property_readonly("seed", [](const LSystem& s) { return s.options().seed; })
      .def_property_readonly(
          "productions",
          [](const LSystem& s) {
            py::list out;
            for (const auto& p : s.productions()) {
              py::dict d;
              d["predecessor"] = std::string(1, p.predecessor);
              d["left_context"] = p.left_context;
              d["right_context"] = p.right_context;
              d["condition"] = p.condition;
              d["successor"] = p.successor;
              d["probability"] = p.probability;
              out.append(d);
            }
            return out;
          },
          "The parsed productions as dicts.")
      .def("__len__", [](const LSystem& s) { return s.word().size(); })
      .def(
          "segments",
          [](const LSystem& s, double angle, double step, double width, double width_factor, bool taper,
             const py::object& position, const py::object& heading, const py::object& up, const py::object& tropism,
             double elasticity, const std::string& draw, const std::string& move) {
            const TurtleSettings t = turtle(angle, step, width, width_factor, taper, position, heading, up, tropism, elasticity, draw, move);
            py::gil_scoped_release nogil;
            return TurtleSegments{interpret(s.word(), t)};
          },
          py::kw_only(), LIBGEOM_TURTLE_ARGS,
          "Interpret the word with the 3-D turtle (angle in degrees; width is a diameter) -> TurtleSegments.")
      .def(
          "tubes",
          [](const LSystem& s, int sides, double max_joint_angle, double angle, double step, double width,
             double width_factor, bool taper, const py::object& position, const py::object& heading,
             const py::object& up, const py::object& tropism, double elasticity, const std::string& draw,
             const std::string& move) {
            const TurtleSettings t = turtle(angle, step, width, width_factor, taper, position, heading, up, tropism, elasticity, draw, move);
            py::gil_scoped_release nogil;
            return tubes(interpret(s.word(), t), {.sides = sides, .max_joint_angle = max_joint_angle});
          },
          py::kw_only(), py::arg("sides") = 8, py::arg("max_joint_angle") = 75.0, LIBGEOM_TURTLE_ARGS,
          "Swept tubes of the turtle's segments as a Mesh (one closed tube per branch chain).")
      .def(
          "solid",
          [](const LSystem& s, double min_radius, double angle, double step, double width, double width_factor,
             bool taper, const py::object& position, const py::object& heading, const py::object& up,
             const py::object& tropism, double elasticity, const std::string& draw, const std::string& move) {
            const TurtleSettings t = turtle(angle, step, width, width_factor, taper, position, heading, up, tropism, elasticity, draw, move);
            py::gil_scoped_release nogil;
            return branch_solid(interpret(s.word(), t), {.min_radius = min_radius});
          },
          py::kw_only(), py::arg("min_radius") = 0.0, LIBGEOM_TURTLE_ARGS,
          "Blobby Solid over the turtle's segments (one closed manifold for a connected plant after meshing).")
      .def(
          "polygons",
          [](const LSystem& s, double angle, double step, double width, double width_factor, bool taper,
             const py::object& position, const py::object& heading, const py::object& up, const py::object& tropism,
             double elasticity, const std::string& draw, const std::string& move) {
            const TurtleSettings t = turtle(angle, step, width, width_factor, taper, position, heading, up, tropism, elasticity, draw, move);
            TurtleResult r;
            {
              py::gil_scoped_release nogil;
              r = interpret_all(s.word(), t);
            }
            py::list out;
            for (auto& p : r.polygons) out.append(pygeom::from_points(std::move(p)));
            return out;
          },
          py::kw_only(), LIBGEOM_TURTLE_ARGS, "The polygons drawn with { . } (leaves), a list of (k, 3) arrays.")
      .def(
          "leaves",
          [](const LSystem& s, double thickness, double angle, double step, double width, double width_factor,
             bool taper, const py::object& position, const py::object& heading, const py::object& up,
             const py::object& tropism, double elasticity, const std::string& draw, const std::string& move) {
            const TurtleSettings t = turtle(angle, step, width, width_factor, taper, position, heading, up, tropism, elasticity, draw, move);
            py::gil_scoped_release nogil;
            return leaves(interpret_all(s.word(), t).polygons, thickness);
          },
          py::kw_only(), py::arg("thickness") = 0.01, LIBGEOM_TURTLE_ARGS,
          "The polygons as closed slabs of the given thickness (a Mesh).")
      .def("__repr__", [](const LSystem& s) {
        std::string w = s.word().str();
        if (w.size() > 40) w = w.substr(0, 37) + "...";
        return "LSystem(axiom='" + s.axiom().str() + "', productions=" + std::to_string(s.productions().size()) +
               ", steps=" + std::to_string(s.steps()) + ", length=" + std::to_string(s.word().size()) + ", word='" +
               w + "'" + (s.options().seed ? ", seed=" + std::to_string(s.options().seed) : std::string()) + ")";
      });
}
