// geom::Scene: the document, saving, and meshing of scene objects.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <unordered_map>

#include <fmt/format.h>

#include <geom/core/error.hpp>
#include <geom/implicit/query.hpp>
#include <geom/scene/scene.hpp>
#include <geom/surface/tessellate.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "core/atomic_file_impl.hpp"
#include "scene_impl.hpp"

namespace geom {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string_view to_string(SceneObjectKind kind) noexcept {
  switch (kind) {
    case SceneObjectKind::Solid: return "solid";
    case SceneObjectKind::Surface: return "surface";
    case SceneObjectKind::Subdivision: return "subdivision";
    case SceneObjectKind::Terrain: return "terrain";
  }
  return "solid";
}

namespace detail {

json expr_to_dag(const Expr& root, std::size_t* depth_out) {
  // Post-order numbering of the distinct nodes (explicit stack: deep DAGs).
  std::unordered_map<const void*, std::size_t> index;
  std::vector<std::size_t> depth;  // per node
  json nodes = json::array();
  struct Frame {
    Expr e;
    bool expanded;
  };
  std::vector<Frame> stack{{root, false}};
  while (!stack.empty()) {
    Frame f = stack.back();
    stack.pop_back();
    if (index.count(f.e.id())) continue;
    const int n = arity(f.e.op());
    if (!f.expanded) {
      stack.push_back({f.e, true});
      for (int k = n - 1; k >= 0; --k)
        if (!index.count(f.e.operand(k).id())) stack.push_back({f.e.operand(k), false});
      continue;
    }
    json entry = json::array({op_name(f.e.op())});
    std::size_t d = 1;
    for (int k = 0; k < n; ++k) {
      const std::size_t i = index.at(f.e.operand(k).id());
      entry.push_back(i);
      d = std::max(d, depth[i] + 1);
    }
    depth.push_back(d);
    if (f.e.op() == Op::Const) entry.push_back(f.e.value());
    if (f.e.op() == Op::Pow) entry.push_back(f.e.exponent());
    if (f.e.op() == Op::Noise) entry.push_back(f.e.node().constant);  // kind · 2³² + seed
    index.emplace(f.e.id(), nodes.size());
    nodes.push_back(std::move(entry));
  }
  if (depth_out) *depth_out = depth.empty() ? 0 : depth.back();
  return json{{"nodes", std::move(nodes)}};
}

}  // namespace detail

namespace {

json box_json(const Box3& b) {
  return json::array({b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z});
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec))
    throw Error(ErrorCode::Io, fmt::format("Scene::load: '{}' is a folder, not a scene file", path));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::Io, fmt::format("Scene::load: cannot read '{}': no such file or not readable", path));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

Scene::Scene() : impl_(std::make_shared<Impl>()) {
  auto impl = std::const_pointer_cast<Impl>(impl_);
  impl->document = json{{"libgeom", 1}, {"units", "mm"}, {"objects", json::array()}};
}

Scene::Scene(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}

Scene Scene::load(const std::string& path) {
  const std::string text = read_file(path);
  const fs::path p(path);
  std::string base = p.parent_path().string();
  return parse(text, path, base.empty() ? "." : base);
}

Scene Scene::parse(std::string_view text, const std::string& source, const std::string& base_dir) {
  auto impl = std::make_shared<Impl>();
  detail::load_scene(text, source, base_dir, *impl);
  return Scene(std::move(impl));
}

std::string Scene::to_json(int indent, const std::string& base_dir) const {
  json doc = impl_->document;
  if (!base_dir.empty()) {
    std::error_code ec;
    const fs::path base = fs::absolute(fs::path(base_dir), ec).lexically_normal();
    for (std::size_t k = 0; k < impl_->cage_pointers.size(); ++k) {
      const fs::path rel = fs::path(impl_->cage_paths[k]).lexically_relative(base);
      if (!rel.empty()) doc[json::json_pointer(impl_->cage_pointers[k])] = rel.generic_string();
    }
  }
  return doc.dump(indent < 0 ? -1 : indent) + "\n";
}

void Scene::save(const std::string& path) const {
  std::string dir = fs::path(path).parent_path().string();
  const std::string text = to_json(2, dir.empty() ? "." : dir);
  // (Through links; a device is written into; the replaced file keeps its mode.)
  detail::write_file_atomic(path, {reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}, "Scene::save");
}

const std::vector<SceneObject>& Scene::objects() const noexcept { return impl_->objects; }
const std::string& Scene::units() const noexcept { return impl_->units; }

const SceneObject& Scene::object(std::string_view name) const {
  std::string known;
  for (const SceneObject& o : impl_->objects) {
    if (o.name == name) return o;
    known += (known.empty() ? "" : ", ") + o.name;
  }
  throw Error(ErrorCode::InvalidArgument, fmt::format("Scene: no object named \"{}\" (objects: {})", name,
                                                      known.empty() ? "none" : known));
}

Scene Scene::add(const std::string& name, const Solid& solid, const SceneMeshSettings& mesh) const {
  if (name.empty() || name[0] == '.' ||
      name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.") !=
          std::string::npos)
    throw Error(ErrorCode::InvalidArgument,
                fmt::format("Scene::add: name must be letters, digits, '_', '-', '.' (not starting with '.'), got \"{}\"",
                            name));
  for (const SceneObject& o : impl_->objects)
    if (o.name == name)
      throw Error(ErrorCode::InvalidArgument, fmt::format("Scene::add: an object named \"{}\" already exists", name));
  if (mesh.cell < 0.0 || mesh.resolution < 0 || (mesh.cell > 0.0 && mesh.resolution > 0))
    throw Error(ErrorCode::InvalidArgument,
                fmt::format("Scene::add: give cell > 0 or resolution > 0 (not both), got cell={} resolution={}",
                            mesh.cell, mesh.resolution));
  auto impl = std::make_shared<Impl>(*impl_);
  std::size_t depth = 0;
  json node = detail::expr_to_dag(solid.field(), &depth);
  // A scene that could not be loaded again is refused here, not at load.
  if (node["nodes"].size() > detail::kMaxExprNodes || depth > detail::kMaxDagDepth)
    throw Error(ErrorCode::InvalidArgument,
                fmt::format("Scene::add: the solid of \"{}\" has {} distinct nodes, {} deep; a scene file holds at "
                            "most {} nodes, {} deep (mesh it directly instead)",
                            name, node["nodes"].size(), depth, detail::kMaxExprNodes, detail::kMaxDagDepth));
  if (solid.bounds_hint().is_finite()) node["bounds"] = box_json(solid.bounds_hint());
  json obj{{"name", name}, {"solid", {{"dag", std::move(node)}}}};
  json m = json::object();
  if (mesh.cell > 0.0) m["cell"] = mesh.cell;
  if (mesh.resolution > 0) m["resolution"] = mesh.resolution;
  if (!mesh.bounds.is_empty()) m["bounds"] = box_json(mesh.bounds);
  if (!m.empty()) obj["mesh"] = std::move(m);
  const std::size_t index = impl->document["objects"].size();
  impl->document["objects"].push_back(std::move(obj));
  SceneObject o;
  o.name = name;
  o.kind = SceneObjectKind::Solid;
  o.solid = solid;
  o.mesh = mesh;
  o.location = fmt::format("<scene>: /objects/{}", index);
  impl->objects.push_back(std::move(o));
  return Scene(std::move(impl));
}

SceneLattice solid_lattice(const SceneObject& object, const SceneMeshOptions& options) {
  if (object.kind != SceneObjectKind::Solid || !object.solid)
    throw Error(ErrorCode::InvalidArgument,
                fmt::format("{}: object \"{}\" is a {}, not a solid", object.location, object.name, to_string(object.kind)));
  if (options.cell < 0.0 || options.resolution < 0)
    throw Error(ErrorCode::InvalidArgument,
                fmt::format("mesh_object: cell and resolution must be >= 0, got cell={} resolution={}", options.cell,
                            options.resolution));
  SceneLattice l;
  bool pad = false;
  if (!options.bounds.is_empty()) {
    l.bounds = options.bounds;
  } else if (!object.mesh.bounds.is_empty()) {
    l.bounds = object.mesh.bounds;
  } else {
    const SolidBounds b = solid_bounds(*object.solid);
    // (Empty first: an empty box is not finite either.)
    if (b.bounded && b.box.is_empty())
      throw Error(ErrorCode::InvalidArgument,
                  fmt::format("{}: object \"{}\": the solid is empty (interval arithmetic proves no point is inside)",
                              object.location, object.name));
    if (!b.bounded || !b.box.is_finite())
      throw Error(ErrorCode::InvalidArgument,
                  fmt::format("{}: object \"{}\": the solid is unbounded or reaches beyond 1e6 (e.g. a half-space, an "
                              "infinite cylinder or a lattice not intersected with a part); give \"mesh\": "
                              "{{\"bounds\": [x0, y0, z0, x1, y1, z1]}} in the scene or --bounds",
                              object.location, object.name));
    l.bounds = b.box;
    pad = true;
  }
  const double longest = std::max({l.bounds.size().x, l.bounds.size().y, l.bounds.size().z});
  if (options.cell > 0.0)
    l.cell = options.cell;
  else if (options.resolution > 0)
    l.cell = longest / options.resolution;
  else if (object.mesh.cell > 0.0)
    l.cell = object.mesh.cell;
  else if (object.mesh.resolution > 0)
    l.cell = longest / object.mesh.resolution;
  else
    l.cell = longest / kDefaultSceneResolution;
  if (!(l.cell > 0.0) || !std::isfinite(l.cell))
    throw Error(ErrorCode::InvalidArgument,
                fmt::format("{}: object \"{}\": cannot derive a cell size from bounds of size {}", object.location,
                            object.name, longest));
  if (pad) l.bounds = l.bounds.padded(l.cell);
  const vec3 s = l.bounds.size() / l.cell;
  auto cells = [](double v) { return v > 2e9 ? 2000000000 : std::max(1, static_cast<int>(std::ceil(v - 1e-9))); };
  l.nx = cells(s.x);
  l.ny = cells(s.y);
  l.nz = cells(s.z);
  return l;
}

Mesh mesh_object(const SceneObject& object, const SceneMeshOptions& options, SceneMeshStats* stats) {
  SceneMeshStats local;
  SceneMeshStats& st = stats ? *stats : local;
  st = {};
  switch (object.kind) {
    case SceneObjectKind::Solid: {
      const SceneLattice l = solid_lattice(object, options);
      TessellateSettings ts;
      ts.bounds = l.bounds;
      ts.cell = l.cell;
      ts.threads = options.threads;
      ts.features = options.features;
      ts.feature_angle = options.feature_angle;
      ts.max_error = options.max_error;
      ts.max_cell = options.max_cell;
      ts.remove_fragments = options.remove_fragments;
      ts.progress = options.progress;
      ts.cancel = options.cancel;
      TessellateStats tstats;
      Mesh m = tessellate(*object.solid, ts, &tstats);
      st.cell = tstats.cell;
      st.nx = tstats.nx;
      st.ny = tstats.ny;
      st.nz = tstats.nz;
      st.bounds = tstats.bounds;
      st.clipped = tstats.clipped;
      st.summary = tstats.summary();
      return m;
    }
    case SceneObjectKind::Surface: {
      options.cancel.throw_if_cancelled("mesh_object");
      TessellationOptions to;
      const Box3 box = object.surface->bounding_box();
      to.tolerance = object.mesh.tolerance > 0.0 ? object.mesh.tolerance : 1e-3 * std::max(box.diagonal(), 1e-300);
      if (object.mesh.angle > 0.0) to.angle = object.mesh.angle * 3.141592653589793 / 180.0;
      Mesh m = tessellate(*object.surface, to);
      st.bounds = box;
      return m;
    }
    case SceneObjectKind::Terrain: {
      options.cancel.throw_if_cancelled("mesh_object");
      const SceneTerrain& t = *object.terrain;
      Mesh m;
      try {
        m = t.method == SceneTerrain::Method::Midpoint ? midpoint_terrain(t.midpoint) : fbm_terrain(t.fbm);
        if (t.slab_base || t.slab_thickness) {
          double base = t.slab_base.value_or(0.0);
          if (t.slab_thickness) {
            double lowest = std::numeric_limits<double>::infinity();
            for (const vec3& p : m.positions) lowest = std::min(lowest, p.z);
            base = lowest - *t.slab_thickness;
          }
          m = terrain_slab(m, base);
        }
      } catch (const Error& e) {
        throw Error(e.code(), object.location + "/terrain: " + e.what());
      }
      for (const vec3& p : m.positions) st.bounds.expand(p);
      return m;
    }
    case SceneObjectKind::Subdivision: {
      options.cancel.throw_if_cancelled("mesh_object");
      RefineOptions ro;
      ro.limit = object.subdivision_limit;
      ro.uvs = false;
      Mesh m = object.subdivision->refine(object.subdivision_levels, ro);
      for (const vec3& p : m.positions) st.bounds.expand(p);
      return m;
    }
  }
  throw Error(ErrorCode::Internal, "mesh_object: unknown object kind");
}

}  // namespace geom
