// Python bindings of the procedural module's fractals and particles:
// libgeom.terrain(...), terrain_slab, koch(...), substitute, similarity
// dimensions and libgeom.ParticleSystem.
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <geom/core/error.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/procedural/koch.hpp>
#include <geom/procedural/particles.hpp>
#include <geom/procedural/terrain.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using namespace geom;

namespace {

// (n, 2) float64 → vec2s. @throws ValueError naming `name` and the shape.
std::vector<vec2> to_vec2s(const py::handle& obj, const char* name) {
  auto a = pygeom::f64array::ensure(obj);
  if (!a) throw py::value_error(std::string(name) + ": expected an (n, 2) array of numbers");
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw py::value_error(std::string(name) + ": expected shape (n, 2), got " + pygeom::shape_str(a));
  std::vector<vec2> out(static_cast<std::size_t>(a.shape(0)));
  const double* p = a.data();
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = vec2(p[2 * i], p[2 * i + 1]);
  return out;
}

vec2 to_vec2(const py::handle& obj, const char* name) {
  auto a = pygeom::f64array::ensure(obj);
  if (!a || a.size() != 2)
    throw py::value_error(std::string(name) + ": expected 2 numbers, got " +
                          (a ? pygeom::shape_str(a) : std::string(py::str(py::type::of(obj)))));
  return {a.data()[0], a.data()[1]};
}

// vec2s → (n, 2), or (n, 3) with z = 0 when dims == 3.
py::array_t<double> polyline_out(std::vector<vec2>&& pts, int dims) {
  if (dims == 2) {
    static_assert(sizeof(vec2) == 2 * sizeof(double));
    const auto n = static_cast<py::ssize_t>(pts.size());
    auto* heap = new std::vector<vec2>(std::move(pts));
    py::capsule owner(heap, [](void* p) { delete static_cast<std::vector<vec2>*>(p); });
    return py::array_t<double>({n, py::ssize_t{2}}, reinterpret_cast<const double*>(heap->data()), owner);
  }
  std::vector<vec3> p3(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) p3[i] = vec3(pts[i], 0.0);
  return pygeom::from_points(std::move(p3));
}

int check_dims(int dims) {
  if (dims != 2 && dims != 3) throw py::value_error("dims: expected 2 or 3, got " + std::to_string(dims));
  return dims;
}

template <class E>
E pick(const std::string& arg, const std::string& value,
       std::initializer_list<std::pair<const char*, E>> names) {
  std::string known;
  for (const auto& [n, e] : names) {
    if (value == n) return e;
    known += known.empty() ? "" : ", ";
    known += std::string("'") + n + "'";
  }
  throw py::value_error(arg + ": expected one of " + known + ", got '" + value + "'");
}

double lowest_z(const Mesh& m) {
  double z = std::numeric_limits<double>::infinity();
  for (const auto& p : m.positions) z = std::min(z, p.z);
  return z;
}

const char* shape_name(EmitterShape s) {
  switch (s) {
    case EmitterShape::Point: return "point";
    case EmitterShape::Sphere: return "sphere";
    case EmitterShape::Box: return "box";
    case EmitterShape::Disc: return "disc";
  }
  return "?";
}

std::string fmt_double(double v) {
  std::string s = py::str(py::float_(v));
  return s;
}

template <class F>
py::array_t<double> gather3(const ParticleSystem& ps, F f) {
  std::vector<vec3> out;
  out.reserve(ps.size());
  for (const Particle& q : ps.particles()) out.push_back(f(q));
  return pygeom::from_points(std::move(out));
}
template <class F>
py::array_t<double> gather1(const ParticleSystem& ps, F f) {
  std::vector<double> out;
  out.reserve(ps.size());
  for (const Particle& q : ps.particles()) out.push_back(f(q));
  return pygeom::from_doubles(std::move(out));
}

}  // namespace

void bind_procedural_fractal(py::module_& m) {
  // ------------------------------------------------------------- terrain --
  m.def(
      "terrain",
      [](const std::string& kind, double size, py::object levels, py::object resolution, py::object roughness,
         double amplitude, std::uint64_t seed, bool slab, py::object base, py::object shape, py::object displacement,
         py::object frequency, py::object octaves, py::object lacunarity, py::object gain, py::object noise,
         py::object offset, std::size_t max_triangles) {
        const bool midpoint = pick<bool>("kind", kind, {{"midpoint", true}, {"fbm", false}});
        // Options of the other method are refused rather than ignored.
        const std::pair<const char*, const py::object*> only_midpoint[] = {
            {"levels", &levels}, {"roughness", &roughness}, {"shape", &shape}, {"displacement", &displacement}};
        const std::pair<const char*, const py::object*> only_fbm[] = {
            {"resolution", &resolution}, {"frequency", &frequency}, {"octaves", &octaves},
            {"lacunarity", &lacunarity}, {"gain", &gain}, {"noise", &noise}, {"offset", &offset}};
        using Named = std::span<const std::pair<const char*, const py::object*>>;
        for (const auto& [name, v] : midpoint ? Named(only_fbm) : Named(only_midpoint))
          if (!v->is_none())
            throw py::value_error(std::string(name) + ": applies to kind='" + (midpoint ? "fbm" : "midpoint") +
                                  "', not kind='" + kind + "'");
        auto get = [](const py::object& v, auto fallback) {
          return v.is_none() ? fallback : v.cast<decltype(fallback)>();
        };
        Mesh mesh;
        if (midpoint) {
          MidpointTerrainOptions o;
          o.shape = pick<TerrainShape>("shape", get(shape, std::string("square")),
                                       {{"square", TerrainShape::Square}, {"triangle", TerrainShape::Triangle}});
          o.displacement = pick<Displacement>("displacement", get(displacement, std::string("gaussian")),
                                              {{"gaussian", Displacement::Gaussian},
                                               {"uniform", Displacement::Uniform}});
          o.size = size;
          o.levels = get(levels, 6);
          o.roughness = get(roughness, 0.5);
          o.amplitude = amplitude;
          o.seed = seed;
          o.max_triangles = max_triangles;
          py::gil_scoped_release release;
          mesh = midpoint_terrain(o);
        } else {
          FbmTerrainOptions o;
          o.kind = pick<NoiseKind>("noise", get(noise, std::string("gradient")),
                                   {{"gradient", NoiseKind::Gradient}, {"value", NoiseKind::Value}});
          o.size = size;
          o.resolution = get(resolution, 64);
          o.amplitude = amplitude;
          o.frequency = get(frequency, 4.0);
          o.octaves = get(octaves, 6);
          o.lacunarity = get(lacunarity, 2.0);
          o.gain = get(gain, 0.5);
          if (seed > 0xFFFFFFFFull)
            throw py::value_error("seed: the fbm terrain takes a 32-bit seed, got " + std::to_string(seed));
          o.seed = static_cast<std::uint32_t>(seed);
          if (!offset.is_none()) o.offset = pygeom::to_vec3(offset, "offset");
          o.max_triangles = max_triangles;
          py::gil_scoped_release release;
          mesh = fbm_terrain(o);
        }
        if (slab) {
          const double z = base.is_none() ? lowest_z(mesh) - 0.1 * size : base.cast<double>();
          py::gil_scoped_release release;
          mesh = terrain_slab(mesh, z);
        } else if (!base.is_none()) {
          throw py::value_error("base: only meaningful with slab=True");
        }
        return mesh;
      },
      py::arg("kind") = "midpoint", py::kw_only(), py::arg("size") = 1.0, py::arg("levels") = py::none(),
      py::arg("resolution") = py::none(), py::arg("roughness") = py::none(), py::arg("amplitude") = 0.1,
      py::arg("seed") = 0, py::arg("slab") = false, py::arg("base") = py::none(), py::arg("shape") = py::none(),
      py::arg("displacement") = py::none(), py::arg("frequency") = py::none(), py::arg("octaves") = py::none(),
      py::arg("lacunarity") = py::none(), py::arg("gain") = py::none(), py::arg("noise") = py::none(),
      py::arg("offset") = py::none(), py::arg("max_triangles") = kTerrainMaxTriangles,
      R"doc(Fractal terrain as a Mesh (a height field over the xy plane, triangles counter-clockwise from above).

kind="midpoint": recursive midpoint displacement of a square ([-size/2, size/2]², shape="square")
or an equilateral triangle (shape="triangle") to `levels` (default 6) levels: each level inserts a vertex at
every edge midpoint raised by a random amount (displacement="gaussian" or "uniform") of scale
amplitude·roughness^(level-1) (roughness default 0.5); shared edges are displaced once, so there
are no cracks.
kind="fbm": a (resolution+1)² grid (default 64) with z = amplitude·fbm((x, y, 0)·frequency + offset,
octaves, lacunarity, gain, noise, seed) (defaults 4, 6, 2, 0.5, "gradient"; seed < 2^32).
Options of the other kind raise ValueError.
slab=True closes the terrain into a watertight solid with a flat base at z = base (default: the
lowest point minus size/10) and side walls. Deterministic for a seed. Releases the GIL.)doc");

  m.def(
      "midpoint_displace",
      [](const Mesh& base, int levels, double roughness, double amplitude, std::uint64_t seed,
         const std::string& displacement, std::size_t max_triangles) {
        MidpointTerrainOptions o;
        o.levels = levels;
        o.roughness = roughness;
        o.amplitude = amplitude;
        o.seed = seed;
        o.displacement = pick<Displacement>("displacement", displacement,
                                            {{"gaussian", Displacement::Gaussian}, {"uniform", Displacement::Uniform}});
        o.max_triangles = max_triangles;
        py::gil_scoped_release release;
        return midpoint_displace(base, o);
      },
      py::arg("mesh"), py::kw_only(), py::arg("levels") = 4, py::arg("roughness") = 0.5,
      py::arg("amplitude") = 0.1, py::arg("seed") = 0, py::arg("displacement") = "gaussian",
      py::arg("max_triangles") = kTerrainMaxTriangles,
      "Midpoint displacement (along z) of any triangle mesh, e.g. a grid of triangles.");

  m.def(
      "terrain_slab",
      [](const Mesh& terrain, double base) {
        py::gil_scoped_release release;
        return terrain_slab(terrain, base);
      },
      py::arg("terrain"), py::arg("base"),
      "Close a height-field mesh into a watertight slab (flat base at z = base, side walls); "
      "base must lie below the lowest point.");

  // ---------------------------------------------------------------- Koch --
  m.attr("KOCH_DIMENSION") = kKochDimension;
  m.def(
      "koch",
      [](int level, bool snowflake, py::object side, py::object start, py::object end, int dims,
         std::size_t max_segments) {
        check_dims(dims);
        std::vector<vec2> pts;
        if (snowflake) {
          if (!start.is_none() || !end.is_none())
            throw py::value_error("start, end: apply to snowflake=False (the snowflake takes side)");
          pts = koch_snowflake(level, side.is_none() ? 1.0 : side.cast<double>(), max_segments);
        } else {
          if (!side.is_none()) throw py::value_error("side: applies to snowflake=True (the curve takes start, end)");
          const vec2 a = start.is_none() ? vec2(0.0) : to_vec2(start, "start");
          const vec2 b = end.is_none() ? vec2(1.0, 0.0) : to_vec2(end, "end");
          pts = koch_curve(level, a, b, max_segments);
        }
        return polyline_out(std::move(pts), dims);
      },
      py::arg("level"), py::kw_only(), py::arg("snowflake") = true, py::arg("side") = py::none(),
      py::arg("start") = py::none(), py::arg("end") = py::none(),
      py::arg("dims") = 2, py::arg("max_segments") = kMaxPolylineSegments,
      R"doc(The von Koch snowflake (closed, counter-clockwise, 3·4^level segments, last point = first,
triangle of side `side` (default 1) centred at the origin) or, with snowflake=False, the Koch
curve from `start` to `end` (default (0, 0) to (1, 0); 4^level segments). Returns an (n, 2) array, or (n, 3) with z = 0 for dims=3.)doc");

  m.def(
      "koch_generator", [] { return polyline_out(koch_generator(), 2); },
      "The von Koch generator: 5 points from (0, 0) to (1, 0), the spike on +y.");

  m.def(
      "substitute",
      [](py::handle polyline, py::handle generator, int level, bool mirror, std::size_t max_segments) {
        const auto p = to_vec2s(polyline, "polyline"), g = to_vec2s(generator, "generator");
        return polyline_out(substitute(p, g, level, mirror, max_segments), 2);
      },
      py::arg("polyline"), py::arg("generator"), py::arg("level"), py::kw_only(), py::arg("mirror") = false,
      py::arg("max_segments") = kMaxPolylineSegments,
      "Replace every segment of an (n, 2) polyline by the (k, 2) generator (mapped from its first to its last "
      "point, its left to the segment's left; mirrored with mirror=True), `level` times.");

  m.def(
      "similarity_dimension",
      [](py::object a, py::object s) -> double {
        if (s.is_none()) {
          auto arr = pygeom::f64array::ensure(a);
          if (!arr || arr.ndim() != 1)
            throw py::value_error("scales: expected a 1-D array of scales, got " +
                                  (arr ? pygeom::shape_str(arr) : std::string(py::str(py::type::of(a)))));
          std::vector<double> v(arr.data(), arr.data() + arr.size());
          return similarity_dimension(v);
        }
        return similarity_dimension(a.cast<double>(), s.cast<double>());
      },
      py::arg("pieces"), py::arg("scale") = py::none(),
      R"doc(similarity_dimension(a, s) = log a / log(1/s) for a self-similar set of a pieces scaled by s
(Koch: similarity_dimension(4, 1/3) = log 4/log 3 ≈ 1.2618595); similarity_dimension([s1, s2, ...])
solves Moran's equation Σ sᵢ^D = 1 for pieces of different scales.)doc");

  m.def(
      "generator_dimension",
      [](py::handle generator) { return generator_dimension(to_vec2s(generator, "generator")); },
      py::arg("generator"), "Similarity dimension of the limit curve of a (k, 2) polyline generator.");

  // ---------------------------------------------------- ParticleSystem --
  py::class_<Particle>(m, "Particle", "One live particle (a copy).")
      .def_readonly("id", &Particle::id)
      .def_property_readonly("position", [](const Particle& q) { return pygeom::from_vec3(q.position); })
      .def_property_readonly("velocity", [](const Particle& q) { return pygeom::from_vec3(q.velocity); })
      .def_property_readonly("color", [](const Particle& q) { return pygeom::from_vec3(q.color); })
      .def_readonly("size", &Particle::size)
      .def_readonly("age", &Particle::age)
      .def_readonly("lifetime", &Particle::lifetime)
      .def("__repr__", [](const Particle& q) {
        return "Particle(id=" + std::to_string(q.id) + ", position=(" + fmt_double(q.position.x) + ", " +
               fmt_double(q.position.y) + ", " + fmt_double(q.position.z) + "), size=" + fmt_double(q.size) +
               ", age=" + fmt_double(q.age) + ")";
      });

  py::class_<ParticleSystem>(
      m, "ParticleSystem",
      R"doc(A particle system after Reeves (1983). Each step(dt) ages and moves the live particles (exact
motion under constant accelerations and linear drag), kills those past their lifetime, shrunk to
nothing or farther than max_distance from the emitter, then emits round(U[births ± births_variance])
new ones at the emitter. Every "x ± x_variance" attribute is uniform in [x - var, x + var].
Deterministic: the same settings and steps give identical particles on every platform.

emitter: "point", "sphere" (radius), "box" (half_extents) or "disc" (radius, normal), at position;
direction_variance in [0, 1): the unit direction plus a random vector of the unit ball of that radius.)doc")
      .def(py::init([](const std::string& emitter, py::handle position, double radius, py::handle half_extents,
                       py::handle normal, double births, double births_variance, py::handle direction,
                       double direction_variance, double speed, double speed_variance, double size,
                       double size_variance, double size_growth, py::handle color, py::handle color_variance,
                       double lifetime, double lifetime_variance, py::handle gravity, py::object accelerations,
                       double drag, double max_distance, std::size_t max_particles, std::uint64_t seed) {
             ParticleSettings s;
             s.emitter.shape = pick<EmitterShape>("emitter", emitter,
                                                  {{"point", EmitterShape::Point}, {"sphere", EmitterShape::Sphere},
                                                   {"box", EmitterShape::Box}, {"disc", EmitterShape::Disc}});
             s.emitter.position = pygeom::to_vec3(position, "position");
             s.emitter.radius = radius;
             s.emitter.half_extents = pygeom::to_vec3(half_extents, "half_extents");
             s.emitter.normal = pygeom::to_vec3(normal, "normal");
             s.births_mean = births;
             s.births_variance = births_variance;
             s.direction = pygeom::to_vec3(direction, "direction");
             s.direction_variance = direction_variance;
             s.speed_mean = speed;
             s.speed_variance = speed_variance;
             s.size_mean = size;
             s.size_variance = size_variance;
             s.size_growth = size_growth;
             s.color_mean = pygeom::to_vec3(color, "color");
             s.color_variance = pygeom::to_vec3(color_variance, "color_variance");
             s.lifetime_mean = lifetime;
             s.lifetime_variance = lifetime_variance;
             s.gravity = pygeom::to_vec3(gravity, "gravity");
             if (!accelerations.is_none()) s.accelerations = pygeom::to_points(accelerations, "accelerations");
             s.drag = drag;
             s.max_distance = max_distance;
             s.max_particles = max_particles;
             s.seed = seed;
             return ParticleSystem(std::move(s));
           }),
           py::kw_only(), py::arg("emitter") = "point", py::arg("position") = std::vector<double>{0, 0, 0},
           py::arg("radius") = 0.0, py::arg("half_extents") = std::vector<double>{0, 0, 0},
           py::arg("normal") = std::vector<double>{0, 0, 1}, py::arg("births") = 10.0,
           py::arg("births_variance") = 0.0, py::arg("direction") = std::vector<double>{0, 0, 1},
           py::arg("direction_variance") = 0.0, py::arg("speed") = 1.0, py::arg("speed_variance") = 0.0,
           py::arg("size") = 0.05, py::arg("size_variance") = 0.0, py::arg("size_growth") = 0.0,
           py::arg("color") = std::vector<double>{1, 1, 1}, py::arg("color_variance") = std::vector<double>{0, 0, 0},
           py::arg("lifetime") = 1.0, py::arg("lifetime_variance") = 0.0,
           py::arg("gravity") = std::vector<double>{0, 0, 0}, py::arg("accelerations") = py::none(),
           py::arg("drag") = 0.0, py::arg("max_distance") = std::numeric_limits<double>::infinity(),
           py::arg("max_particles") = std::size_t(1) << 20, py::arg("seed") = 0)
      .def(
          "step",
          [](ParticleSystem& ps, double dt, int n) -> ParticleSystem& {
            py::gil_scoped_release release;
            ps.step(dt, n);
            return ps;
          },
          py::arg("dt") = 1.0 / 30.0, py::arg("n") = 1, py::return_value_policy::reference_internal,
          "Advance n steps of dt seconds (in place); returns self.")
      .def_property_readonly("points", [](const ParticleSystem& ps) { return gather3(ps, [](const Particle& q) { return q.position; }); },
                             "(n, 3) positions of the live particles, in birth order.")
      .def_property_readonly("velocities", [](const ParticleSystem& ps) { return gather3(ps, [](const Particle& q) { return q.velocity; }); },
                             "(n, 3) velocities.")
      .def_property_readonly("colors", [](const ParticleSystem& ps) { return gather3(ps, [](const Particle& q) { return q.color; }); },
                             "(n, 3) RGB colours in [0, 1].")
      .def_property_readonly("sizes", [](const ParticleSystem& ps) { return gather1(ps, [](const Particle& q) { return q.size; }); },
                             "(n,) radii.")
      .def_property_readonly("ages", [](const ParticleSystem& ps) { return gather1(ps, [](const Particle& q) { return q.age; }); },
                             "(n,) ages (each < its lifetime).")
      .def_property_readonly("lifetimes", [](const ParticleSystem& ps) { return gather1(ps, [](const Particle& q) { return q.lifetime; }); },
                             "(n,) lifetimes.")
      .def_property_readonly("ids",
                             [](const ParticleSystem& ps) {
                               std::vector<std::uint64_t> ids;
                               ids.reserve(ps.size());
                               for (const Particle& q : ps.particles()) ids.push_back(q.id);
                               const auto n = static_cast<py::ssize_t>(ids.size());
                               return pygeom::adopt(std::move(ids), {n});
                             },
                             "(n,) uint64 ids (0, 1, 2, ... in birth order).")
      .def_property_readonly("particles",
                             [](const ParticleSystem& ps) {
                               return std::vector<Particle>(ps.particles().begin(), ps.particles().end());
                             },
                             "The live particles as a list of Particle (copies).")
      .def_property_readonly("time", &ParticleSystem::time)
      .def_property_readonly("steps", &ParticleSystem::steps)
      .def_property_readonly("born", &ParticleSystem::born)
      .def_property_readonly("died", &ParticleSystem::died)
      .def_property_readonly("dropped", &ParticleSystem::dropped)
      .def_property_readonly("last_births", &ParticleSystem::last_births)
      .def("__len__", &ParticleSystem::size)
      .def(
          "solid", [](const ParticleSystem& ps, double influence, double iso) { return ps.solid(influence, iso); },
          py::kw_only(), py::arg("influence") = 2.0, py::arg("iso") = 0.5,
          "Metaball Solid of the live particles (Wyvill falloff, radius of influence influence·size; with the "
          "defaults an isolated particle is a ball of radius size).")
      .def(
          "write_ply",
          [](const ParticleSystem& ps, const std::string& path, bool binary) {
            py::gil_scoped_release release;
            ps.write_ply(path, binary ? PlyEncoding::BinaryLittleEndian : PlyEncoding::Ascii);
          },
          py::arg("path"), py::kw_only(), py::arg("binary") = true,
          "Write the live particles as a PLY point cloud (x y z vx vy vz red green blue radius age lifetime id), "
          "atomically.")
      .def("copy", [](const ParticleSystem& ps) { return ParticleSystem(ps); })
      .def("__copy__", [](const ParticleSystem& ps) { return ParticleSystem(ps); })
      .def("__deepcopy__", [](const ParticleSystem& ps, py::dict) { return ParticleSystem(ps); }, py::arg("memo"))
      .def("__repr__", [](const ParticleSystem& ps) {
        return std::string("ParticleSystem(emitter='") + shape_name(ps.settings().emitter.shape) +
               "', live=" + std::to_string(ps.size()) + ", born=" + std::to_string(ps.born()) +
               ", steps=" + std::to_string(ps.steps()) + ", time=" + fmt_double(ps.time()) +
               ", seed=" + std::to_string(ps.settings().seed) + ")";
      });
}
