// glTF 2.0 reader and writer (.gltf with embedded or external buffers, .glb),
// with tinygltf compiled into this translation unit (images not needed).
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <geom/mesh/mesh_ops.hpp>

#include "io_impl.hpp"

namespace geom::detail {

namespace {

constexpr std::string_view kReader = "glTF reader";

struct AccessorView {
  const unsigned char* base = nullptr;
  std::size_t stride = 0, count = 0;
  int component = 0, components = 0;
};

std::size_t component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: return 8;
    default: return 0;
  }
}

AccessorView view(const std::string& path, const tinygltf::Model& model, int index,
                  const std::string& what) {
  const auto fail = [&](const std::string& why) {
    io_fail(kReader, path, "accessor " + std::to_string(index) + " (" + what + ")", why);
  };
  if (index < 0 || static_cast<std::size_t>(index) >= model.accessors.size()) fail("does not exist");
  const auto& acc = model.accessors[static_cast<std::size_t>(index)];
  if (acc.sparse.isSparse) fail("sparse accessors are not supported");
  if (acc.bufferView < 0 || static_cast<std::size_t>(acc.bufferView) >= model.bufferViews.size())
    fail("has no valid bufferView");
  const auto& bv = model.bufferViews[static_cast<std::size_t>(acc.bufferView)];
  if (bv.buffer < 0 || static_cast<std::size_t>(bv.buffer) >= model.buffers.size())
    fail("its bufferView has no valid buffer");
  const auto& buf = model.buffers[static_cast<std::size_t>(bv.buffer)];
  AccessorView v;
  v.component = acc.componentType;
  v.components = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(acc.type));
  const std::size_t csize = component_size(acc.componentType);
  if (csize == 0 || v.components <= 0) fail("has an unknown component type");
  const std::size_t elem = csize * static_cast<std::size_t>(v.components);
  v.stride = bv.byteStride ? bv.byteStride : elem;
  v.count = acc.count;
  if (bv.byteOffset + bv.byteLength > buf.data.size())
    fail("its bufferView (offset " + std::to_string(bv.byteOffset) + ", length " +
         std::to_string(bv.byteLength) + ") exceeds the buffer of " + std::to_string(buf.data.size()) + " bytes");
  if (v.count > 0 && acc.byteOffset + v.stride * (v.count - 1) + elem > bv.byteLength)
    fail(std::to_string(v.count) + " elements exceed its bufferView of " + std::to_string(bv.byteLength) + " bytes");
  v.base = buf.data.data() + bv.byteOffset + acc.byteOffset;
  return v;
}

double component(const AccessorView& v, std::size_t i, int k) {
  const unsigned char* p = v.base + i * v.stride + static_cast<std::size_t>(k) * component_size(v.component);
  switch (v.component) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: { std::int8_t x; std::memcpy(&x, p, 1); return x; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *p;
    case TINYGLTF_COMPONENT_TYPE_SHORT: { std::int16_t x; std::memcpy(&x, p, 2); return x; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { std::uint16_t x; std::memcpy(&x, p, 2); return x; }
    case TINYGLTF_COMPONENT_TYPE_INT: { std::int32_t x; std::memcpy(&x, p, 4); return x; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { std::uint32_t x; std::memcpy(&x, p, 4); return x; }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float x; std::memcpy(&x, p, 4); return x; }
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: { double x; std::memcpy(&x, p, 8); return x; }
    default: return 0.0;
  }
}

Mesh read_primitive(const std::string& path, const tinygltf::Model& model,
                    const tinygltf::Primitive& prim, const std::string& where) {
  if (prim.mode != -1 && prim.mode != TINYGLTF_MODE_TRIANGLES)
    throw Error(ErrorCode::Unsupported, std::string(kReader) + ": " + path + ": " + where +
                                            ": primitive mode " + std::to_string(prim.mode) +
                                            " is not triangles");
  const auto pos = prim.attributes.find("POSITION");
  if (pos == prim.attributes.end()) io_fail(kReader, path, where, "a primitive has no POSITION");
  const AccessorView P = view(path, model, pos->second, "POSITION");
  if (P.components != 3) io_fail(kReader, path, where, "POSITION is not a VEC3");
  Mesh m;
  m.positions.resize(P.count);
  for (std::size_t i = 0; i < P.count; ++i) {
    for (int k = 0; k < 3; ++k) m.positions[i][k] = component(P, i, k);
    if (!std::isfinite(m.positions[i].x) || !std::isfinite(m.positions[i].y) || !std::isfinite(m.positions[i].z))
      io_fail(kReader, path, where, "POSITION " + std::to_string(i) + " is not finite");
  }
  if (const auto n = prim.attributes.find("NORMAL"); n != prim.attributes.end()) {
    const AccessorView N = view(path, model, n->second, "NORMAL");
    if (N.components == 3 && N.count == P.count) {
      m.normals.resize(N.count);
      for (std::size_t i = 0; i < N.count; ++i)
        for (int k = 0; k < 3; ++k) m.normals[i][k] = component(N, i, k);
    }
  }
  if (const auto t = prim.attributes.find("TEXCOORD_0"); t != prim.attributes.end()) {
    const AccessorView T = view(path, model, t->second, "TEXCOORD_0");
    if (T.components == 2 && T.count == P.count && T.component == TINYGLTF_COMPONENT_TYPE_FLOAT) {
      m.uvs.resize(T.count);
      for (std::size_t i = 0; i < T.count; ++i)
        m.uvs[i] = vec2(component(T, i, 0), component(T, i, 1));
    }
  }
  std::vector<std::uint64_t> idx;
  if (prim.indices >= 0) {
    const AccessorView I = view(path, model, prim.indices, "indices");
    if (I.components != 1 || I.component == TINYGLTF_COMPONENT_TYPE_FLOAT)
      io_fail(kReader, path, where, "indices must be scalar integers");
    idx.resize(I.count);
    for (std::size_t i = 0; i < I.count; ++i) {
      const double d = component(I, i, 0);
      if (d < 0 || d >= static_cast<double>(P.count))
        io_fail(kReader, path, where, "index " + std::to_string(i) + " = " +
                                          std::to_string(static_cast<long long>(d)) +
                                          " out of range (" + std::to_string(P.count) + " vertices)");
      idx[i] = static_cast<std::uint64_t>(d);
    }
  } else {
    idx.resize(P.count);
    for (std::size_t i = 0; i < P.count; ++i) idx[i] = i;
  }
  if (idx.size() % 3 != 0)
    io_fail(kReader, path, where, std::to_string(idx.size()) + " indices is not a multiple of 3");
  for (std::size_t i = 0; i < idx.size(); i += 3)
    m.triangles.push_back({static_cast<index_t>(idx[i]), static_cast<index_t>(idx[i + 1]),
                           static_cast<index_t>(idx[i + 2])});
  return m;
}

mat4 node_matrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    mat4 m;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = n.matrix[static_cast<std::size_t>(4 * c + r)];
    return m;
  }
  mat4 t(1.0), r(1.0), s(1.0);
  if (n.translation.size() == 3) t = glm::translate(mat4(1.0), vec3(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4)
    r = glm::mat4_cast(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]));
  if (n.scale.size() == 3) s = glm::scale(mat4(1.0), vec3(n.scale[0], n.scale[1], n.scale[2]));
  return t * r * s;
}

}  // namespace

Mesh read_gltf(const std::string& path, const std::string& data, bool binary) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const std::string base = std::filesystem::path(path).parent_path().string();
  if (data.size() > std::numeric_limits<unsigned int>::max())
    io_fail(kReader, path, "", "the file is too large");
  const bool ok = binary
      ? loader.LoadBinaryFromMemory(&model, &err, &warn, reinterpret_cast<const unsigned char*>(data.data()),
                                    static_cast<unsigned int>(data.size()), base)
      : loader.LoadASCIIFromString(&model, &err, &warn, data.data(),
                                   static_cast<unsigned int>(data.size()), base);
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    io_fail(kReader, path, "", "malformed " + std::string(binary ? "GLB" : "glTF") + ": " + err);
  }
  std::vector<Mesh> parts;
  const auto add_mesh = [&](int mesh_index, const mat4& xf) {
    if (mesh_index < 0 || static_cast<std::size_t>(mesh_index) >= model.meshes.size())
      io_fail(kReader, path, "", "a node refers to mesh " + std::to_string(mesh_index) + ", which does not exist");
    const auto& gm = model.meshes[static_cast<std::size_t>(mesh_index)];
    for (std::size_t p = 0; p < gm.primitives.size(); ++p)
      parts.push_back(transformed(
          read_primitive(path, model, gm.primitives[p],
                         "mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(p)),
          xf));
  };
  if (!model.scenes.empty()) {
    const std::size_t s = model.defaultScene >= 0 ? static_cast<std::size_t>(model.defaultScene) : 0;
    if (s >= model.scenes.size()) io_fail(kReader, path, "", "the default scene does not exist");
    std::function<void(int, const mat4&, int)> visit = [&](int ni, const mat4& parent, int depth) {
      if (ni < 0 || static_cast<std::size_t>(ni) >= model.nodes.size() || depth > 64)
        io_fail(kReader, path, "", "bad node " + std::to_string(ni) + " (missing or cyclic)");
      const auto& node = model.nodes[static_cast<std::size_t>(ni)];
      const mat4 m = parent * node_matrix(node);
      if (node.mesh >= 0) add_mesh(node.mesh, m);
      for (const int c : node.children) visit(c, m, depth + 1);
    };
    for (const int n : model.scenes[s].nodes) visit(n, mat4(1.0), 0);
  } else {
    for (std::size_t i = 0; i < model.meshes.size(); ++i) add_mesh(static_cast<int>(i), mat4(1.0));
  }
  return concatenate(parts);
}

void write_gltf_parts(std::span<const MeshPart> parts, AtomicWriter& out, bool binary,
                      const SaveOptions& options) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "libgeom";
  tinygltf::Buffer buffer;
  const auto append = [&](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    buffer.data.insert(buffer.data.end(), b, b + n);
    while (buffer.data.size() % 4) buffer.data.push_back(0);
  };
  const auto add_view = [&](std::size_t offset, std::size_t length, int target) {
    tinygltf::BufferView bv;
    bv.buffer = 0;
    bv.byteOffset = offset;
    bv.byteLength = length;
    bv.target = target;
    model.bufferViews.push_back(bv);
    return static_cast<int>(model.bufferViews.size() - 1);
  };
  const auto add_accessor = [&](int view_index, int ctype, std::size_t count, int type,
                                std::vector<double> mn = {}, std::vector<double> mx = {}) {
    tinygltf::Accessor a;
    a.bufferView = view_index;
    a.componentType = ctype;
    a.count = count;
    a.type = type;
    a.minValues = std::move(mn);
    a.maxValues = std::move(mx);
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size() - 1);
  };
  tinygltf::Scene scene;
  for (const MeshPart& part : parts) {
    const Mesh& mesh = *part.mesh;
    if (mesh.positions.size() > std::numeric_limits<std::uint32_t>::max() ||
        3 * mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max())
      throw Error(ErrorCode::Unsupported, "save_mesh (gltf): part '" + part.name + "' is too large for 32-bit accessors");
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    {
      std::vector<float> f;
      f.reserve(3 * mesh.positions.size());
      std::vector<double> mn(3, std::numeric_limits<double>::infinity()), mx(3, -std::numeric_limits<double>::infinity());
      for (const auto& p : mesh.positions)
        for (int k = 0; k < 3; ++k) {
          const float v = static_cast<float>(p[k]);
          f.push_back(v);
          mn[static_cast<std::size_t>(k)] = std::min(mn[static_cast<std::size_t>(k)], static_cast<double>(v));
          mx[static_cast<std::size_t>(k)] = std::max(mx[static_cast<std::size_t>(k)], static_cast<double>(v));
        }
      if (mesh.positions.empty()) mn = mx = {0, 0, 0};
      const std::size_t off = buffer.data.size();
      append(f.data(), f.size() * sizeof(float));
      prim.attributes["POSITION"] = add_accessor(add_view(off, f.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                                 TINYGLTF_COMPONENT_TYPE_FLOAT, mesh.positions.size(),
                                                 TINYGLTF_TYPE_VEC3, mn, mx);
    }
    if (options.write_normals && mesh.has_normals()) {
      std::vector<float> f;
      for (const auto& n : mesh.normals)
        for (int k = 0; k < 3; ++k) f.push_back(static_cast<float>(n[k]));
      const std::size_t off = buffer.data.size();
      append(f.data(), f.size() * sizeof(float));
      prim.attributes["NORMAL"] = add_accessor(add_view(off, f.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                               TINYGLTF_COMPONENT_TYPE_FLOAT, mesh.normals.size(), TINYGLTF_TYPE_VEC3);
    }
    if (options.write_uvs && mesh.has_uvs()) {
      std::vector<float> f;
      for (const auto& t : mesh.uvs) {
        f.push_back(static_cast<float>(t.x));
        f.push_back(static_cast<float>(t.y));
      }
      const std::size_t off = buffer.data.size();
      append(f.data(), f.size() * sizeof(float));
      prim.attributes["TEXCOORD_0"] = add_accessor(add_view(off, f.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                                   TINYGLTF_COMPONENT_TYPE_FLOAT, mesh.uvs.size(), TINYGLTF_TYPE_VEC2);
    }
    {
      std::vector<std::uint32_t> idx;
      idx.reserve(3 * mesh.triangles.size());
      for (const auto& t : mesh.triangles) idx.insert(idx.end(), t.begin(), t.end());
      const std::size_t off = buffer.data.size();
      append(idx.data(), idx.size() * sizeof(std::uint32_t));
      prim.indices = add_accessor(add_view(off, idx.size() * sizeof(std::uint32_t), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                                  TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, idx.size(), TINYGLTF_TYPE_SCALAR);
    }
    tinygltf::Mesh gm;
    gm.name = part.name;
    gm.primitives.push_back(prim);
    model.meshes.push_back(gm);
    tinygltf::Node node;
    node.mesh = static_cast<int>(model.meshes.size() - 1);
    node.name = part.name;
    model.nodes.push_back(node);
    scene.nodes.push_back(static_cast<int>(model.nodes.size() - 1));
  }
  model.buffers.push_back(std::move(buffer));
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  std::ostringstream s;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, s, !binary, binary))
    throw Error(ErrorCode::Io, "save_mesh (gltf): tinygltf failed to serialise the mesh");
  out.put(s.str());
}

void write_gltf(const Mesh& mesh, AtomicWriter& out, bool binary, const SaveOptions& options) {
  const MeshPart part{options.name, &mesh};
  write_gltf_parts(std::span<const MeshPart>(&part, 1), out, binary, options);
}

}  // namespace geom::detail
