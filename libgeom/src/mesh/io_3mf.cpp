// 3MF reader and writer (lib3mf 1.x C interface). Both go through memory so
// that the writer can use the atomic file writer and errors can name the file.
#include <cstring>
#include <limits>

#include <Model/COM/NMR_DLLInterfaces.h>

#include <geom/mesh/mesh_ops.hpp>

#include "io_impl.hpp"

namespace geom::detail {

namespace {

using namespace NMR;

constexpr std::string_view kReader = "3MF reader";

// Owns a lib3mf handle.
struct Handle {
  PLib3MFBase* p = nullptr;
  Handle() = default;
  explicit Handle(void* q) : p(static_cast<PLib3MFBase*>(q)) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() {
    if (p) lib3mf_release(p);
  }
};

std::string last_error(void* instance) {
  DWORD code = 0;
  LPCSTR msg = nullptr;
  if (instance && lib3mf_getlasterror(static_cast<PLib3MFBase*>(instance), &code, &msg) == LIB3MF_OK && msg)
    return std::string(msg) + " (lib3mf error " + std::to_string(code) + ")";
  return "lib3mf error";
}

mat4 to_mat4(const MODELTRANSFORM& t) {
  mat4 m(1.0);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) m[c][r] = t.m_fFields[r][c];
  return m;
}

void collect(const std::string& path, PLib3MFModelObjectResource* obj, const mat4& xf,
             std::vector<Mesh>& parts, int depth) {
  if (depth > 32) io_fail(kReader, path, "", "components nest too deeply (cyclic?)");
  BOOL is_mesh = false, is_components = false;
  lib3mf_object_ismeshobject(obj, &is_mesh);
  lib3mf_object_iscomponentsobject(obj, &is_components);
  if (is_mesh) {
    DWORD nv = 0, nt = 0;
    if (lib3mf_meshobject_getvertexcount(obj, &nv) != LIB3MF_OK ||
        lib3mf_meshobject_gettrianglecount(obj, &nt) != LIB3MF_OK)
      io_fail(kReader, path, "", last_error(obj));
    std::vector<MODELMESHVERTEX> v(nv);
    std::vector<MODELMESHTRIANGLE> t(nt);
    if ((nv && lib3mf_meshobject_getvertices(obj, v.data(), nv, nullptr) != LIB3MF_OK) ||
        (nt && lib3mf_meshobject_gettriangleindices(obj, t.data(), nt, nullptr) != LIB3MF_OK))
      io_fail(kReader, path, "", last_error(obj));
    Mesh m;
    m.positions.reserve(nv);
    for (DWORD i = 0; i < nv; ++i) {
      const vec3 p(v[i].m_fPosition[0], v[i].m_fPosition[1], v[i].m_fPosition[2]);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        io_fail(kReader, path, "", "vertex " + std::to_string(i) + " is not finite");
      m.positions.push_back(p);
    }
    m.triangles.reserve(nt);
    for (DWORD i = 0; i < nt; ++i) {
      for (int k = 0; k < 3; ++k)
        if (t[i].m_nIndices[k] >= nv)
          io_fail(kReader, path, "", "triangle " + std::to_string(i) + " has vertex index " +
                                         std::to_string(t[i].m_nIndices[k]) + " out of range (" +
                                         std::to_string(nv) + " vertices)");
      m.triangles.push_back({t[i].m_nIndices[0], t[i].m_nIndices[1], t[i].m_nIndices[2]});
    }
    parts.push_back(transformed(std::move(m), xf));
  } else if (is_components) {
    DWORD n = 0;
    lib3mf_componentsobject_getcomponentcount(obj, &n);
    for (DWORD i = 0; i < n; ++i) {
      PLib3MFModelComponent* comp = nullptr;
      if (lib3mf_componentsobject_getcomponent(obj, i, &comp) != LIB3MF_OK) io_fail(kReader, path, "", last_error(obj));
      Handle hc(comp);
      PLib3MFModelObjectResource* child = nullptr;
      if (lib3mf_component_getobjectresource(comp, &child) != LIB3MF_OK) io_fail(kReader, path, "", last_error(comp));
      Handle hch(child);
      BOOL has = false;
      lib3mf_component_hastransform(comp, &has);
      mat4 m = xf;
      if (has) {
        MODELTRANSFORM t;
        lib3mf_component_gettransform(comp, &t);
        m = xf * to_mat4(t);
      }
      collect(path, child, m, parts, depth + 1);
    }
  }
}

}  // namespace

Mesh read_3mf(const std::string& path, const std::string& data) {
  PLib3MFModel* model_p = nullptr;
  if (lib3mf_createmodel(&model_p) != LIB3MF_OK) io_fail(kReader, path, "", "lib3mf cannot create a model");
  Handle model(model_p);
  PLib3MFModelReader* reader_p = nullptr;
  if (lib3mf_model_queryreader(model_p, "3mf", &reader_p) != LIB3MF_OK)
    io_fail(kReader, path, "", last_error(model_p));
  Handle reader(reader_p);
  std::string copy = data;  // lib3mf wants a mutable buffer
  if (lib3mf_reader_readfrombuffer(reader_p, reinterpret_cast<BYTE*>(copy.data()), copy.size()) != LIB3MF_OK)
    io_fail(kReader, path, "", "malformed 3MF: " + last_error(reader_p));
  std::vector<Mesh> parts;
  PLib3MFModelBuildItemIterator* it_p = nullptr;
  if (lib3mf_model_getbuilditems(model_p, &it_p) != LIB3MF_OK) io_fail(kReader, path, "", last_error(model_p));
  Handle it(it_p);
  BOOL more = false;
  while (lib3mf_builditemiterator_movenext(it_p, &more) == LIB3MF_OK && more) {
    PLib3MFModelBuildItem* item = nullptr;
    if (lib3mf_builditemiterator_getcurrent(it_p, &item) != LIB3MF_OK) io_fail(kReader, path, "", last_error(it_p));
    Handle hi(item);
    PLib3MFModelObjectResource* obj = nullptr;
    if (lib3mf_builditem_getobjectresource(item, &obj) != LIB3MF_OK) io_fail(kReader, path, "", last_error(item));
    Handle ho(obj);
    BOOL has = false;
    lib3mf_builditem_hasobjecttransform(item, &has);
    mat4 m(1.0);
    if (has) {
      MODELTRANSFORM t;
      lib3mf_builditem_getobjecttransform(item, &t);
      m = to_mat4(t);
    }
    collect(path, obj, m, parts, 0);
  }
  return concatenate(parts);
}

double millimetres_per_unit(const std::string& units) {
  if (units.empty() || units == "mm" || units == "unitless") return 1.0;
  if (units == "cm") return 10.0;
  if (units == "m") return 1000.0;
  if (units == "um") return 1e-3;
  if (units == "in") return 25.4;
  if (units == "ft") return 304.8;
  throw Error(ErrorCode::InvalidArgument,
              "save_mesh: units must be mm, cm, m, um, in, ft or unitless, got '" + units + "'");
}

void write_3mf_parts(std::span<const MeshPart> parts, AtomicWriter& out, const SaveOptions& options) {
  const auto fail = [](void* inst) {
    throw Error(ErrorCode::Io, "save_mesh (3mf): " + last_error(inst));
  };
  const double scale = millimetres_per_unit(options.units);
  PLib3MFModel* model_p = nullptr;
  if (lib3mf_createmodel(&model_p) != LIB3MF_OK) fail(nullptr);
  Handle model(model_p);
  // (A new lib3mf model's unit is the millimetre: the file says so.)
  for (const MeshPart& part : parts) {
    const Mesh& mesh = *part.mesh;
    if (mesh.positions.size() > std::numeric_limits<DWORD>::max() ||
        mesh.triangles.size() > std::numeric_limits<DWORD>::max())
      throw Error(ErrorCode::Unsupported, "save_mesh (3mf): part '" + part.name + "' is too large for lib3mf");
    PLib3MFModelMeshObject* obj_p = nullptr;
    if (lib3mf_model_addmeshobject(model_p, &obj_p) != LIB3MF_OK) fail(model_p);
    Handle obj(obj_p);
    lib3mf_object_setnameutf8(obj_p, part.name.c_str());
    std::vector<MODELMESHVERTEX> v(mesh.positions.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      for (int k = 0; k < 3; ++k) v[i].m_fPosition[k] = static_cast<float>(scale * mesh.positions[i][k]);
    std::vector<MODELMESHTRIANGLE> t(mesh.triangles.size());
    for (std::size_t i = 0; i < t.size(); ++i)
      for (std::size_t k = 0; k < 3; ++k) t[i].m_nIndices[k] = mesh.triangles[i][k];
    if (lib3mf_meshobject_setgeometry(obj_p, v.data(), static_cast<DWORD>(v.size()), t.data(),
                                      static_cast<DWORD>(t.size())) != LIB3MF_OK)
      fail(obj_p);
    PLib3MFModelBuildItem* item_p = nullptr;
    if (lib3mf_model_addbuilditem(model_p, obj_p, nullptr, &item_p) != LIB3MF_OK) fail(model_p);
    Handle item(item_p);
  }
  PLib3MFModelWriter* writer_p = nullptr;
  if (lib3mf_model_querywriter(model_p, "3mf", &writer_p) != LIB3MF_OK) fail(model_p);
  Handle writer(writer_p);
  ULONG64 size = 0;
  if (lib3mf_writer_getstreamsize(writer_p, &size) != LIB3MF_OK) fail(writer_p);
  std::vector<BYTE> buf(size);
  if (lib3mf_writer_writetobuffer(writer_p, buf.data(), size) != LIB3MF_OK) fail(writer_p);
  out.write(buf.data(), buf.size());
}

void write_3mf(const Mesh& mesh, AtomicWriter& out, const SaveOptions& options) {
  const MeshPart part{options.name, &mesh};
  write_3mf_parts(std::span<const MeshPart>(&part, 1), out, options);
}

}  // namespace geom::detail
