// Python bindings of the tessellate module: libgeom.mesh(solid, ...) and
// libgeom.marching_cubes(volume, ...).
#include <cmath>
#include <string>

#include <geom/core/box.hpp>
#include <geom/core/error.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using namespace geom;

namespace {

// Bounds from a Box3, a pair (lo, hi), a (2, 3) array or six numbers.
Box3 to_bounds(const py::handle& obj) {
  if (py::isinstance<Box3>(obj)) return obj.cast<Box3>();
  auto a = pygeom::f64array::ensure(obj);
  if (!a || a.size() != 6)
    throw py::value_error("bounds: expected a Box3, (lo, hi), a (2, 3) array or 6 numbers, got " +
                          (a ? pygeom::shape_str(a) : std::string(py::str(py::type::of(obj)))));
  const double* p = a.data();
  return Box3(vec3(p[0], p[1], p[2]), vec3(p[3], p[4], p[5]));
}

py::dict stats_dict(const TessellateStats& s) {
  py::dict d;
  d["lattice"] = py::make_tuple(s.nx, s.ny, s.nz);
  d["cell"] = s.cell;
  d["bounds"] = py::make_tuple(pygeom::from_vec3(s.bounds.min), pygeom::from_vec3(s.bounds.max));
  d["nodes_visited"] = s.nodes_visited;
  d["nodes_culled"] = s.nodes_culled;
  d["bricks"] = s.bricks;
  d["corner_evaluations"] = s.corner_evaluations;
  d["surface_cells"] = s.surface_cells;
  d["planar_bricks"] = s.planar_bricks;
  d["tape_length"] = s.tape_length;
  d["mean_leaf_tape_length"] = s.mean_leaf_tape_length;
  d["clipped"] = s.clipped;
  d["feature_vertices"] = s.feature_vertices;
  d["feature_gap_vertices"] = s.feature_gap_vertices;
  d["feature_rounds"] = s.feature_rounds;
  d["fragments_removed"] = s.fragments_removed;
  d["time_bounds"] = s.time_bounds;
  d["time_octree"] = s.time_octree;
  d["time_cells"] = s.time_cells;
  d["time_merge"] = s.time_merge;
  d["time_total"] = s.time_total;
  d["triangles_before_coarsening"] = s.triangles_before_coarsening;
  d["collapses"] = s.collapses;
  d["flat_nodes"] = s.flat_nodes;
  d["flatten_rounds"] = s.flatten_rounds;
  d["triangles_after_flattening"] = s.triangles_after_flattening;
  d["planar_regions"] = s.planar_regions;
  d["time_coarsen"] = s.time_coarsen;
  d["time_flatten"] = s.time_flatten;
  d["summary"] = s.summary();
  return d;
}

}  // namespace

void bind_tessellate(py::module_& m) {
  m.def(
      "mesh",
      [](const Solid& solid, py::object cell, py::object resolution, py::object bounds,
         py::object threads, py::object progress, bool polish, bool normals, bool features,
         double feature_angle, double max_error, py::object min_cell, double max_cell, bool remove_fragments,
         bool return_stats) {
        TessellateSettings s;
        if (!cell.is_none() && !min_cell.is_none())
          throw py::value_error("mesh: give cell or min_cell (the same setting: the finest cell), not both");
        // (0 means "not given" in TessellateSettings: given here, it is an error.)
        const auto positive = [](const py::object& v, const char* name) {
          const double d = v.cast<double>();
          if (!(d > 0.0) || !std::isfinite(d))
            throw py::value_error(std::string("mesh: ") + name + " must be a positive number, got " +
                                  pygeom::num(d));
          return d;
        };
        if (!cell.is_none()) s.cell = positive(cell, "cell");
        if (!min_cell.is_none()) s.cell = positive(min_cell, "min_cell");
        if (!resolution.is_none()) {
          const long long r = pygeom::to_integer(resolution, "mesh: resolution");
          if (r < 4 || r > (1 << 24))
            throw py::value_error("mesh: resolution must be in [4, 2^24], got " + std::to_string(r));
          s.resolution = static_cast<int>(r);
        }
        if (!bounds.is_none()) s.bounds = to_bounds(bounds);
        if (!threads.is_none()) s.threads = threads.cast<int>();
        s.polish = polish;
        s.normals = normals;
        s.features = features;
        s.feature_angle = feature_angle;
        s.max_error = max_error;
        s.max_cell = max_cell;
        s.remove_fragments = remove_fragments;
        if (!progress.is_none()) {
          if (!PyCallable_Check(progress.ptr()))
            throw py::type_error("progress: expected a callable(phase, fraction) or None");
          // The callback runs with the GIL; an exception or a False return
          // cancels the job (the exception is re-raised afterwards).
          auto error = std::make_shared<py::object>();
          s.progress = [progress, error](const ProgressInfo& info) {
            py::gil_scoped_acquire gil;
            try {
              py::object r = progress(std::string(info.phase), info.fraction);
              return r.is_none() || r.cast<bool>();
            } catch (py::error_already_set& e) {
              *error = py::reinterpret_borrow<py::object>(e.value());
              return false;
            }
          };
          TessellateStats st;
          Mesh out;
          try {
            py::gil_scoped_release release;
            out = tessellate(solid, s, &st);
          } catch (const Error& e) {
            if (e.code() == ErrorCode::Cancelled && *error) {
              PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(error->ptr())), error->ptr());
              throw py::error_already_set();
            }
            throw;
          }
          if (return_stats) return py::object(py::make_tuple(std::move(out), stats_dict(st)));
          return py::cast(std::move(out));
        }
        TessellateStats st;
        Mesh out;
        {
          py::gil_scoped_release release;
          out = tessellate(solid, s, &st);
        }
        if (return_stats) return py::object(py::make_tuple(std::move(out), stats_dict(st)));
        return py::cast(std::move(out));
      },
      py::arg("solid"), py::kw_only(), py::arg("cell") = py::none(),
      py::arg("resolution") = py::none(), py::arg("bounds") = py::none(),
      py::arg("threads") = py::none(), py::arg("progress") = py::none(),
      py::arg("polish") = true, py::arg("normals") = true, py::arg("features") = false,
      py::arg("feature_angle") = 0.5235987755982988, py::arg("max_error") = 0.0, py::arg("min_cell") = py::none(),
      py::arg("max_cell") = 0.0, py::arg("remove_fragments") = true,
      py::arg("return_stats") = false,
      R"doc(Mesh a solid: a closed, oriented, 2-manifold triangle Mesh.

cell: lattice cell size; resolution: cells along the longest axis (default 128);
bounds: region to mesh (Box3, (lo, hi) or 6 numbers; default: the solid's own
bounds, padded by a cell; a solid crossing the bounds is cut and closed);
threads: worker threads (default all; the result is identical for any number);
progress: callable(phase, fraction) -> bool, False (or an exception) cancels;
polish: root-find vertices onto the exact surface; normals: gradient normals;
features: place vertices on sharp edges and corners (cells whose normals spread
by more than feature_angle radians) and flip edges along them;
max_error: adaptive resolution: coarsen where the surface allows, every new
triangle within max_error of the true surface, sharp edges and corners kept,
still closed and manifold (cell is then the finest size); min_cell: another
name for cell (the finest size), not with cell; max_cell: longest edge allowed
by the coarsening (0: unlimited);
remove_fragments: drop the small pieces into which marching cubes cuts a part
thinner than a cell when the true field joins them to another piece (within a
cell, sampled at 1/8 cell), so each body is one component (default True);
return_stats: return (mesh, stats dict). Releases the GIL.)doc");

  m.def(
      "marching_cubes",
      [](py::handle volume, double level, py::handle spacing, py::handle origin) {
        auto a = pygeom::f64array::ensure(volume);
        if (!a || a.ndim() != 3)
          throw py::value_error("volume: expected a 3-D array (nx, ny, nz), got " +
                                (a ? pygeom::shape_str(a) : std::string("a non-array")));
        const int nx = static_cast<int>(a.shape(0)), ny = static_cast<int>(a.shape(1)),
                  nz = static_cast<int>(a.shape(2));
        // numpy is C-ordered with the last index fastest; the C++ function
        // wants x fastest: pass the array as (nz', ny, nx') = (nx, ny, nz)
        // reversed and swap axes back on the output.
        const vec3 sp = pygeom::to_vec3(spacing, "spacing");
        const vec3 org = pygeom::to_vec3(origin, "origin");
        Mesh mesh;
        {
          py::gil_scoped_release release;
          mesh = marching_cubes(std::span<const double>(a.data(), static_cast<std::size_t>(a.size())),
                                nz, ny, nx, vec3(sp.z, sp.y, sp.x), vec3(org.z, org.y, org.x), level);
          // Back to (x, y, z) = array axes (0, 1, 2); swapping two axes flips
          // orientation, so reverse the triangles too.
          for (auto& p : mesh.positions) std::swap(p.x, p.z);
          for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
        }
        return mesh;
      },
      py::arg("volume"), py::arg("level") = 0.0, py::arg("spacing") = py::make_tuple(1.0, 1.0, 1.0),
      py::arg("origin") = py::make_tuple(0.0, 0.0, 0.0),
      R"doc(Marching cubes on a sampled (nx, ny, nz) array: the solid is where
volume < level; array axis 0 is x. Closed even where the solid meets the array
edge (capped half a spacing outside). Same cell algorithm as mesh().)doc");
}
