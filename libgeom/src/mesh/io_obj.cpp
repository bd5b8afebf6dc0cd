// Wavefront OBJ reader (polygon faces) and writer.
#include <cmath>
#include <cstdint>
#include <limits>

#include "io_impl.hpp"

namespace geom::detail {

namespace {

constexpr std::string_view kReader = "OBJ reader";
constexpr std::int64_t kAbsent = -1;

struct Corner {
  std::int64_t v, vt, vn;  // 0-based, kAbsent when not given
};

// Resolve a 1-based (or negative, relative) OBJ index against `count`
// elements read so far.
std::int64_t resolve(const std::string& path, std::size_t line, std::string_view tok,
                     std::string_view what, std::string_view whats, std::size_t count) {
  std::int64_t i;
  if (!parse_int(tok, i))
    fail_line(kReader, path, line, "expected an integer " + std::string(what) + " index, got " + quote(tok));
  const auto n = static_cast<std::int64_t>(count);
  const std::int64_t r = i > 0 ? i - 1 : n + i;
  if (i == 0 || r < 0 || r >= n)
    fail_line(kReader, path, line,
              std::string(what) + " index " + std::to_string(i) + " out of range (" +
                  std::to_string(n) + " " + std::string(whats) + " defined so far)");
  return r;
}

}  // namespace

PolygonMesh read_obj(const std::string& path, const std::string& data) {
  std::vector<vec3> v, vn;
  std::vector<vec2> vt;
  std::vector<index_t> sizes;
  std::vector<Corner> corners;
  LineCursor cur{data};
  std::string_view line;
  std::string joined;
  while (cur.next(line)) {
    // Line continuation with a trailing backslash.
    if (!line.empty() && line.back() == '\\') {
      joined.assign(line.substr(0, line.size() - 1));
      std::string_view more;
      while (cur.next(more)) {
        if (!more.empty() && more.back() == '\\') {
          joined += ' ';
          joined.append(more.substr(0, more.size() - 1));
        } else {
          joined += ' ';
          joined.append(more);
          break;
        }
      }
      line = joined;
    }
    std::string_view rest = line;
    const std::string_view kw = next_token(rest);
    if (kw.empty() || kw[0] == '#') continue;
    const auto read_numbers = [&](double* out, int need, int max, const char* what) {
      int k = 0;
      for (;; ++k) {
        const std::string_view tok = next_token(rest);
        if (tok.empty() || tok[0] == '#') break;
        double d;
        if (!parse_double(tok, d)) fail_line(kReader, path, cur.line, "expected a number in '" + std::string(what) + "', got " + quote(tok));
        if (!std::isfinite(d))
          fail_line(kReader, path, cur.line, std::string(what) + " coordinate " + quote(tok) + " is not finite");
        if (k < max) out[k] = d;
      }
      if (k < need)
        fail_line(kReader, path, cur.line, "'" + std::string(what) + "' needs at least " + std::to_string(need) +
                                               " numbers, got " + std::to_string(k));
    };
    if (kw == "v") {
      double c[3] = {0, 0, 0};
      read_numbers(c, 3, 3, "v");  // w and vertex colours are ignored
      v.emplace_back(c[0], c[1], c[2]);
    } else if (kw == "vn") {
      double c[3] = {0, 0, 0};
      read_numbers(c, 3, 3, "vn");
      vn.emplace_back(c[0], c[1], c[2]);
    } else if (kw == "vt") {
      double c[2] = {0, 0};
      read_numbers(c, 1, 2, "vt");
      vt.emplace_back(c[0], c[1]);
    } else if (kw == "f") {
      index_t k = 0;
      for (;;) {
        std::string_view tok = next_token(rest);
        if (tok.empty() || tok[0] == '#') break;
        Corner c{kAbsent, kAbsent, kAbsent};
        const std::size_t s1 = tok.find('/');
        c.v = resolve(path, cur.line, tok.substr(0, s1), "vertex", "vertices", v.size());
        if (s1 != std::string_view::npos) {
          const std::string_view after = tok.substr(s1 + 1);
          const std::size_t s2 = after.find('/');
          const std::string_view t = after.substr(0, s2);
          if (!t.empty()) c.vt = resolve(path, cur.line, t, "texture coordinate", "texture coordinates", vt.size());
          if (s2 != std::string_view::npos) {
            const std::string_view nn = after.substr(s2 + 1);
            if (!nn.empty()) c.vn = resolve(path, cur.line, nn, "normal", "normals", vn.size());
          }
        }
        corners.push_back(c);
        ++k;
      }
      if (k < 3)
        fail_line(kReader, path, cur.line, "a face needs at least 3 vertices, got " + std::to_string(k));
      sizes.push_back(k);
    } else if (kw == "l" || kw == "p" || kw == "g" || kw == "o" || kw == "s" ||
               kw == "usemtl" || kw == "mtllib" || kw == "vp" || kw == "mg" ||
               kw == "cstype" || kw == "deg" || kw == "curv" || kw == "surf" ||
               kw == "parm" || kw == "end" || kw == "lod" || kw == "usemap" ||
               kw == "maplib" || kw == "bevel" || kw == "c_interp" || kw == "d_interp" ||
               kw == "shadow_obj" || kw == "trace_obj") {
      continue;  // not geometry of a polygon mesh
    } else {
      fail_line(kReader, path, cur.line, "unknown statement " + quote(kw));
    }
  }
  if (v.size() > std::numeric_limits<index_t>::max())
    fail_line(kReader, path, cur.line, "too many vertices for 32-bit indices");

  // Keep the OBJ numbering where each position is used with one (vt, vn)
  // pair; append a vertex for every further distinct pair.
  PolygonMesh mesh;
  mesh.positions = v;
  mesh.face_sizes = std::move(sizes);
  mesh.face_indices.resize(corners.size());
  bool any_vt = false, any_vn = false;
  for (const auto& c : corners) {
    any_vt = any_vt || c.vt != kAbsent;
    any_vn = any_vn || c.vn != kAbsent;
  }
  std::vector<vec2> uv(any_vt ? v.size() : 0, vec2(0.0));
  std::vector<vec3> nrm(any_vn ? v.size() : 0, vec3(0.0));
  if (!any_vt && !any_vn) {
    for (std::size_t i = 0; i < corners.size(); ++i)
      mesh.face_indices[i] = static_cast<index_t>(corners[i].v);
    return mesh;
  }
  struct Pair {
    std::int64_t vt, vn;
    index_t vertex;
  };
  std::vector<std::vector<Pair>> seen(v.size());
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const Corner& c = corners[i];
    auto& list = seen[static_cast<std::size_t>(c.v)];
    index_t id = ~index_t{0};
    for (const auto& p : list)
      if (p.vt == c.vt && p.vn == c.vn) id = p.vertex;
    if (id == ~index_t{0}) {
      if (list.empty()) {
        id = static_cast<index_t>(c.v);
      } else {
        id = static_cast<index_t>(mesh.positions.size());
        mesh.positions.push_back(v[static_cast<std::size_t>(c.v)]);
        if (any_vt) uv.emplace_back(0.0);
        if (any_vn) nrm.emplace_back(0.0);
      }
      list.push_back({c.vt, c.vn, id});
      if (c.vt != kAbsent) uv[id] = vt[static_cast<std::size_t>(c.vt)];
      if (c.vn != kAbsent) nrm[id] = vn[static_cast<std::size_t>(c.vn)];
    }
    mesh.face_indices[i] = id;
  }
  mesh.uvs = std::move(uv);
  mesh.normals = std::move(nrm);
  return mesh;
}

namespace {

// One `o` group; vertex, uv and normal ids share the numbering (offset by
// the vertices of earlier groups), so wn/wt must be the same for every group.
template <class Faces>
void write_obj_group(const std::vector<vec3>& P, const std::vector<vec3>& N,
                     const std::vector<vec2>& UV, const Faces& faces, AtomicWriter& out,
                     const SaveOptions& options, const std::string& name, std::uint64_t offset,
                     bool wn, bool wt) {
  const int prec = options.precision;
  out.put("o ");
  out.put(name);
  out.put('\n');
  const auto triple = [&](const char* kw, const vec3& p) {
    out.put(kw);
    for (int k = 0; k < 3; ++k) {
      out.put(' ');
      out.put_double(p[k], prec);
    }
    out.put('\n');
  };
  for (const auto& p : P) triple("v", p);
  if (wt)
    for (const auto& t : UV) {
      out.put("vt ");
      out.put_double(t.x, prec);
      out.put(' ');
      out.put_double(t.y, prec);
      out.put('\n');
    }
  if (wn)
    for (const auto& n : N) triple("vn", n);
  faces([&](const index_t* idx, std::size_t k) {
    out.put('f');
    for (std::size_t i = 0; i < k; ++i) {
      const std::uint64_t id = std::uint64_t{idx[i]} + 1 + offset;
      out.put(' ');
      out.put_uint(id);
      if (wt || wn) {
        out.put('/');
        if (wt) out.put_uint(id);
        if (wn) {
          out.put('/');
          out.put_uint(id);
        }
      }
    }
    out.put('\n');
  });
}

template <class Faces>
void write_obj_impl(const std::vector<vec3>& P, const std::vector<vec3>& N,
                    const std::vector<vec2>& UV, const Faces& faces, AtomicWriter& out,
                    const SaveOptions& options) {
  out.put("# written by libgeom\n");
  write_obj_group(P, N, UV, faces, out, options, options.name, 0, options.write_normals && !N.empty(),
                  options.write_uvs && !UV.empty());
}

}  // namespace

void write_obj_parts(std::span<const MeshPart> parts, AtomicWriter& out, const SaveOptions& options) {
  // Normals and uvs only when every part has them (ids are shared).
  bool wn = options.write_normals, wt = options.write_uvs;
  for (const MeshPart& p : parts) {
    wn = wn && p.mesh->has_normals();
    wt = wt && p.mesh->has_uvs();
  }
  out.put("# written by libgeom\n");
  std::uint64_t offset = 0;
  for (const MeshPart& p : parts) {
    const Mesh& mesh = *p.mesh;
    write_obj_group(mesh.positions, mesh.normals, mesh.uvs,
                    [&](auto&& emit) {
                      for (const auto& t : mesh.triangles) emit(t.data(), 3);
                    },
                    out, options, p.name, offset, wn, wt);
    offset += mesh.positions.size();
  }
}

void write_obj(const Mesh& mesh, AtomicWriter& out, const SaveOptions& options) {
  write_obj_impl(mesh.positions, mesh.normals, mesh.uvs,
                 [&](auto&& emit) {
                   for (const auto& t : mesh.triangles) emit(t.data(), 3);
                 },
                 out, options);
}

void write_obj(const PolygonMesh& mesh, AtomicWriter& out, const SaveOptions& options) {
  write_obj_impl(mesh.positions, mesh.normals, mesh.uvs,
                 [&](auto&& emit) {
                   std::size_t o = 0;
                   for (const index_t k : mesh.face_sizes) {
                     emit(mesh.face_indices.data() + o, k);
                     o += k;
                   }
                 },
                 out, options);
}

}  // namespace geom::detail
