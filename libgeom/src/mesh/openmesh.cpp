#include <geom/mesh/openmesh.hpp>

#include <mutex>
#include <string>

#include <OpenMesh/Core/System/omstream.hh>

#include <geom/core/error.hpp>
#include <geom/mesh/check.hpp>

namespace geom {

namespace {
// OpenMesh's streams are created on first use, without a lock: two threads
// meeting there (the coarsening converts its slabs in parallel) corrupt
// them. Create them while the library loads, single-threaded.
[[maybe_unused]] const bool kStreamsReady = (::omerr(), ::omlog(), ::omout(), true);

// OpenMesh reports rejected faces on omerr(); the library must not print.
// Threads may convert meshes at once: the stream is switched off by the
// first of them and back on by the last (its state is global).
struct QuietOpenMesh {
  static std::mutex& lock() {
    static std::mutex m;
    return m;
  }
  static int depth;
  static bool was;
  QuietOpenMesh() {
    const std::lock_guard<std::mutex> g(lock());
    if (depth++ == 0) {
      was = ::omerr().is_enabled();
      ::omerr().disable();
    }
  }
  ~QuietOpenMesh() {
    const std::lock_guard<std::mutex> g(lock());
    if (--depth == 0 && was) ::omerr().enable();
  }
  QuietOpenMesh(const QuietOpenMesh&) = delete;
  QuietOpenMesh& operator=(const QuietOpenMesh&) = delete;
};
int QuietOpenMesh::depth = 0;
bool QuietOpenMesh::was = false;
}  // namespace

TriMesh to_openmesh(const Mesh& mesh) {
  mesh.validate();
  TriMesh om;
  om.reserve(mesh.positions.size(), 3 * mesh.triangles.size() / 2 + 3, mesh.triangles.size());
  const bool normals = mesh.has_normals(), uvs = mesh.has_uvs();
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const vec3& p = mesh.positions[i];
    const auto vh = om.add_vertex(TriMesh::Point(p.x, p.y, p.z));
    if (normals) om.set_normal(vh, TriMesh::Normal(mesh.normals[i].x, mesh.normals[i].y, mesh.normals[i].z));
    if (uvs) om.set_texcoord2D(vh, TriMesh::TexCoord2D(mesh.uvs[i].x, mesh.uvs[i].y));
  }
  {
    QuietOpenMesh quiet;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
      const auto& f = mesh.triangles[t];
      const auto fh = om.add_face(OpenMesh::VertexHandle(static_cast<int>(f[0])),
                                  OpenMesh::VertexHandle(static_cast<int>(f[1])),
                                  OpenMesh::VertexHandle(static_cast<int>(f[2])));
      if (!fh.is_valid())
        throw Error(ErrorCode::InvalidTopology,
                    "to_openmesh: OpenMesh rejects triangle " + std::to_string(t) + " (" +
                        std::to_string(f[0]) + ", " + std::to_string(f[1]) + ", " +
                        std::to_string(f[2]) +
                        "): a repeated corner, an edge with more than two triangles, an edge "
                        "used twice in the same direction or a non-manifold vertex");
    }
  }
  om.update_face_normals();
  if (!normals) om.update_vertex_normals();
  return om;
}

Mesh from_openmesh(const TriMesh& om, bool with_normals, bool with_uvs) {
  Mesh mesh;
  const bool normals = with_normals && om.has_vertex_normals();
  const bool uvs = with_uvs && om.has_vertex_texcoords2D();
  const bool status = om.has_vertex_status() && om.has_face_status();
  std::vector<index_t> remap(om.n_vertices(), ~index_t{0});
  mesh.positions.reserve(om.n_vertices());
  for (const auto vh : om.all_vertices()) {
    if (status && om.status(vh).deleted()) continue;
    remap[static_cast<std::size_t>(vh.idx())] = static_cast<index_t>(mesh.positions.size());
    const auto& p = om.point(vh);
    mesh.positions.emplace_back(p[0], p[1], p[2]);
    if (normals) {
      const auto& n = om.normal(vh);
      mesh.normals.emplace_back(n[0], n[1], n[2]);
    }
    if (uvs) {
      const auto& t = om.texcoord2D(vh);
      mesh.uvs.emplace_back(t[0], t[1]);
    }
  }
  mesh.triangles.reserve(om.n_faces());
  for (const auto fh : om.all_faces()) {
    if (status && om.status(fh).deleted()) continue;
    Mesh::Triangle tri{};
    std::size_t k = 0;
    for (const auto vh : om.fv_range(fh)) {
      if (k < 3) tri[k] = remap[static_cast<std::size_t>(vh.idx())];
      ++k;
    }
    LIBGEOM_ASSERT(k == 3, "from_openmesh: a face of a TriMesh has 3 vertices");
    mesh.triangles.push_back(tri);
  }
  return mesh;
}

}  // namespace geom
