// PLY reader and writer: ASCII, binary little and big endian. Vertex
// positions, normals and uvs and face index lists are read; every other
// element and property is skipped.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "io_impl.hpp"

namespace geom::detail {

namespace {

constexpr std::string_view kReader = "PLY reader";

enum class Type { I8, U8, I16, U16, I32, U32, F32, F64 };

bool parse_type(std::string_view s, Type& t) {
  if (s == "char" || s == "int8") t = Type::I8;
  else if (s == "uchar" || s == "uint8") t = Type::U8;
  else if (s == "short" || s == "int16") t = Type::I16;
  else if (s == "ushort" || s == "uint16") t = Type::U16;
  else if (s == "int" || s == "int32") t = Type::I32;
  else if (s == "uint" || s == "uint32") t = Type::U32;
  else if (s == "float" || s == "float32") t = Type::F32;
  else if (s == "double" || s == "float64") t = Type::F64;
  else return false;
  return true;
}
std::size_t type_size(Type t) {
  switch (t) {
    case Type::I8: case Type::U8: return 1;
    case Type::I16: case Type::U16: return 2;
    case Type::I32: case Type::U32: case Type::F32: return 4;
    case Type::F64: return 8;
  }
  return 1;
}
bool is_integer(Type t) { return t != Type::F32 && t != Type::F64; }

enum class Role { Ignore, X, Y, Z, NX, NY, NZ, U, V, Indices };

struct Property {
  std::string name;
  Type type = Type::F32;
  bool list = false;
  Type count_type = Type::U8;
  Role role = Role::Ignore;
};
struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> props;
  std::size_t line = 0;
};

enum class Encoding { Ascii, LittleEndian, BigEndian };

// Binary value reader with bounds checks and byte offsets in errors.
struct BinaryCursor {
  const std::string& path;
  const unsigned char* data;
  std::size_t size, pos;
  bool swap;
  double read(Type t, const char* what) {
    const std::size_t n = type_size(t);
    if (pos + n > size)
      fail_byte(kReader, path, pos,
                std::string("unexpected end of file while reading ") + what + " (" +
                    std::to_string(size) + " bytes in the file)");
    unsigned char b[8];
    std::memcpy(b, data + pos, n);
    if (swap)
      for (std::size_t i = 0; i < n / 2; ++i) std::swap(b[i], b[n - 1 - i]);
    pos += n;
    switch (t) {
      case Type::I8: { std::int8_t v; std::memcpy(&v, b, 1); return v; }
      case Type::U8: return b[0];
      case Type::I16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::U16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
      case Type::I32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::U32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
      case Type::F32: { float v; std::memcpy(&v, b, 4); return v; }
      case Type::F64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0.0;
  }
};

}  // namespace

PolygonMesh read_ply(const std::string& path, const std::string& data) {
  LineCursor cur{data};
  std::string_view line;
  if (!cur.next(line) || line != "ply")
    fail_line(kReader, path, 1, "expected 'ply' as the first line, got " + quote(line));
  Encoding enc = Encoding::Ascii;
  bool have_format = false;
  std::vector<Element> elements;
  bool ended = false;
  while (cur.next(line)) {
    std::string_view rest = line;
    const std::string_view kw = next_token(rest);
    if (kw.empty() || kw == "comment" || kw == "obj_info") continue;
    if (kw == "format") {
      const std::string_view f = next_token(rest), ver = next_token(rest);
      if (f == "ascii") enc = Encoding::Ascii;
      else if (f == "binary_little_endian") enc = Encoding::LittleEndian;
      else if (f == "binary_big_endian") enc = Encoding::BigEndian;
      else fail_line(kReader, path, cur.line, "unknown format " + quote(f));
      if (ver != "1.0") fail_line(kReader, path, cur.line, "unsupported version " + quote(ver) + " (expected 1.0)");
      have_format = true;
    } else if (kw == "element") {
      Element e;
      e.name = std::string(next_token(rest));
      const std::string_view c = next_token(rest);
      if (e.name.empty() || !parse_int(c, e.count))
        fail_line(kReader, path, cur.line, "expected 'element <name> <count>', got " + quote(line));
      e.line = cur.line;
      elements.push_back(std::move(e));
    } else if (kw == "property") {
      if (elements.empty()) fail_line(kReader, path, cur.line, "'property' before any 'element'");
      Property p;
      std::string_view t = next_token(rest);
      if (t == "list") {
        p.list = true;
        const std::string_view ct = next_token(rest);
        if (!parse_type(ct, p.count_type) || !is_integer(p.count_type))
          fail_line(kReader, path, cur.line, "bad list count type " + quote(ct));
        t = next_token(rest);
      }
      if (!parse_type(t, p.type)) fail_line(kReader, path, cur.line, "unknown property type " + quote(t));
      p.name = std::string(next_token(rest));
      if (p.name.empty()) fail_line(kReader, path, cur.line, "property without a name");
      const std::string& en = elements.back().name;
      if (en == "vertex" && !p.list) {
        const std::string& n = p.name;
        if (n == "x") p.role = Role::X;
        else if (n == "y") p.role = Role::Y;
        else if (n == "z") p.role = Role::Z;
        else if (n == "nx") p.role = Role::NX;
        else if (n == "ny") p.role = Role::NY;
        else if (n == "nz") p.role = Role::NZ;
        else if (n == "u" || n == "s" || n == "texture_u" || n == "texture_s") p.role = Role::U;
        else if (n == "v" || n == "t" || n == "texture_v" || n == "texture_t") p.role = Role::V;
      } else if (en == "face" && p.list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        if (!is_integer(p.type))
          fail_line(kReader, path, cur.line, "face indices must have an integer type");
        p.role = Role::Indices;
      }
      elements.back().props.push_back(std::move(p));
    } else if (kw == "end_header") {
      ended = true;
      break;
    } else {
      fail_line(kReader, path, cur.line, "unknown header keyword " + quote(kw));
    }
  }
  if (!ended) fail_line(kReader, path, cur.line, "the header has no 'end_header'");
  if (!have_format) fail_line(kReader, path, cur.line, "the header has no 'format' line");

  PolygonMesh mesh;
  std::uint64_t nv = 0;
  bool has_xyz[3] = {false, false, false}, has_n = false, has_uv = false;
  for (const auto& e : elements)
    if (e.name == "vertex") {
      nv = e.count;
      for (const auto& p : e.props) {
        if (p.role == Role::X) has_xyz[0] = true;
        if (p.role == Role::Y) has_xyz[1] = true;
        if (p.role == Role::Z) has_xyz[2] = true;
        if (p.role == Role::NX) has_n = true;
        if (p.role == Role::U) has_uv = true;
      }
      if (!(has_xyz[0] && has_xyz[1] && has_xyz[2]))
        fail_line(kReader, path, e.line, "the vertex element lacks an x, y or z property");
    }
  if (nv > std::numeric_limits<index_t>::max())
    fail_line(kReader, path, 2, "too many vertices for 32-bit indices (" + std::to_string(nv) + ")");
  // Never trust counts for allocation beyond what the file can hold.
  const std::size_t body = data.size() - cur.pos;
  const std::size_t min_bytes = enc == Encoding::Ascii ? 2 : 1;
  if (nv > body / min_bytes + 1)
    fail_line(kReader, path, 2, "the header announces " + std::to_string(nv) +
                                    " vertices, more than the file can hold");
  mesh.positions.reserve(nv);
  if (has_n) mesh.normals.reserve(nv);
  if (has_uv) mesh.uvs.reserve(nv);

  const auto store = [&](Role role, double value, vec3& p, vec3& n, vec2& t) {
    switch (role) {
      case Role::X: p.x = value; break;
      case Role::Y: p.y = value; break;
      case Role::Z: p.z = value; break;
      case Role::NX: n.x = value; break;
      case Role::NY: n.y = value; break;
      case Role::NZ: n.z = value; break;
      case Role::U: t.x = value; break;
      case Role::V: t.y = value; break;
      default: break;
    }
  };
  // Positions in errors: a line number (ASCII) or byte offset (binary),
  // formatted only when an error is thrown.
  const bool ascii_body = enc == Encoding::Ascii;
  const auto where_of = [ascii_body](std::size_t at) {
    return (ascii_body ? "line " : "byte ") + std::to_string(at);
  };
  const auto finish_vertex = [&](const vec3& p, const vec3& n, const vec2& t, std::size_t at) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      io_fail(kReader, path, where_of(at), "vertex " + std::to_string(mesh.positions.size()) +
                                        " has a coordinate that is not finite");
    mesh.positions.push_back(p);
    if (has_n) mesh.normals.push_back(n);
    if (has_uv) mesh.uvs.push_back(t);
  };
  const auto add_index = [&](double value, std::size_t at) {
    if (!(value >= 0.0) || value >= static_cast<double>(nv) || value != std::floor(value))
      io_fail(kReader, path, where_of(at),
              "face " + std::to_string(mesh.face_sizes.size()) + " has vertex index " +
                  std::to_string(static_cast<long long>(value)) + " out of range (" +
                  std::to_string(nv) + " vertices)");
    mesh.face_indices.push_back(static_cast<index_t>(value));
  };
  const auto check_face_size = [&](double k, std::size_t at) {
    if (!(k >= 3.0))
      io_fail(kReader, path, where_of(at), "face " + std::to_string(mesh.face_sizes.size()) +
                                        " has " + std::to_string(static_cast<long long>(k)) +
                                        " vertices (at least 3 needed)");
  };

  if (enc == Encoding::Ascii) {
    for (const auto& e : elements) {
      for (std::uint64_t i = 0; i < e.count; ++i) {
        std::string_view l;
        do {
          if (!cur.next(l))
            fail_line(kReader, path, cur.line + 1,
                      "unexpected end of file: element '" + e.name + "' announces " +
                          std::to_string(e.count) + " entries, found " + std::to_string(i));
          skip_space(l);
        } while (l.empty());
        const std::size_t where = cur.line;
        const auto number = [&](Type t) {
          const std::string_view tok = next_token(l);
          if (tok.empty())
            fail_line(kReader, path, cur.line, "too few values for element '" + e.name + "'");
          double d;
          if (!parse_double(tok, d)) fail_line(kReader, path, cur.line, "expected a number, got " + quote(tok));
          if (is_integer(t) && d != std::floor(d))
            fail_line(kReader, path, cur.line, "expected an integer, got " + quote(tok));
          return d;
        };
        vec3 p(0.0), n(0.0);
        vec2 t(0.0);
        for (const auto& pr : e.props) {
          if (pr.list) {
            const double k = number(pr.count_type);
            if (pr.role == Role::Indices) check_face_size(k, where);
            if (k < 0) fail_line(kReader, path, cur.line, "negative list length");
            for (std::uint64_t j = 0; j < static_cast<std::uint64_t>(k); ++j) {
              const double d = number(pr.type);
              if (pr.role == Role::Indices) add_index(d, where);
            }
            if (pr.role == Role::Indices) mesh.face_sizes.push_back(static_cast<index_t>(k));
          } else {
            store(pr.role, number(pr.type), p, n, t);
          }
        }
        if (!next_token(l).empty())
          fail_line(kReader, path, cur.line, "too many values for element '" + e.name + "'");
        if (e.name == "vertex") finish_vertex(p, n, t, where);
      }
    }
  } else {
    BinaryCursor bc{path, reinterpret_cast<const unsigned char*>(data.data()), data.size(),
                    cur.pos, enc == Encoding::BigEndian};
    for (const auto& e : elements) {
      const bool is_vertex = e.name == "vertex";
      // Fast path: records of fixed size (no lists) checked for size once.
      bool fixed = true;
      std::size_t record = 0;
      for (const auto& pr : e.props) {
        fixed = fixed && !pr.list;
        record += type_size(pr.type);
      }
      if (fixed && e.count > 0) {
        if (bc.pos + e.count * record > bc.size) {
          const std::size_t whole = (bc.size - bc.pos) / record;
          fail_byte(kReader, path, bc.pos + whole * record,
                    "unexpected end of file: element '" + e.name + "' announces " +
                        std::to_string(e.count) + " entries of " + std::to_string(record) +
                        " bytes, the file holds " + std::to_string(whole));
        }
        for (std::uint64_t i = 0; i < e.count; ++i) {
          const std::size_t start = bc.pos;
          vec3 p(0.0), n(0.0);
          vec2 t(0.0);
          for (const auto& pr : e.props) {
            if (pr.role == Role::Ignore) bc.pos += type_size(pr.type);
            else store(pr.role, bc.read(pr.type, "a vertex property"), p, n, t);
          }
          if (is_vertex) finish_vertex(p, n, t, start);
        }
        continue;
      }
      // Fast path: the common face layout (uchar count, 32-bit indices).
      if (e.props.size() == 1 && e.props[0].role == Role::Indices && e.props[0].count_type == Type::U8 &&
          (e.props[0].type == Type::I32 || e.props[0].type == Type::U32)) {
        const bool sw = bc.swap;
        const bool is_signed = e.props[0].type == Type::I32;
        mesh.face_sizes.reserve(e.count);
        mesh.face_indices.reserve(3 * e.count);
        for (std::uint64_t i = 0; i < e.count; ++i) {
          const std::size_t start = bc.pos;
          if (bc.pos >= bc.size) fail_byte(kReader, path, bc.pos, "unexpected end of file while reading a list length");
          const unsigned k = bc.data[bc.pos++];
          check_face_size(k, start);
          if (bc.pos + 4ull * k > bc.size)
            fail_byte(kReader, path, bc.pos, "unexpected end of file while reading a face index");
          for (unsigned j = 0; j < k; ++j) {
            unsigned char b[4];
            std::memcpy(b, bc.data + bc.pos, 4);
            if (sw) {
              std::swap(b[0], b[3]);
              std::swap(b[1], b[2]);
            }
            std::uint32_t u;
            std::memcpy(&u, b, 4);
            if ((is_signed && static_cast<std::int32_t>(u) < 0) || u >= nv)
              add_index(is_signed ? static_cast<double>(static_cast<std::int32_t>(u)) : u, bc.pos);  // throws
            mesh.face_indices.push_back(u);
            bc.pos += 4;
          }
          mesh.face_sizes.push_back(static_cast<index_t>(k));
        }
        continue;
      }
      for (std::uint64_t i = 0; i < e.count; ++i) {
        const std::size_t start = bc.pos;
        vec3 p(0.0), n(0.0);
        vec2 t(0.0);
        for (const auto& pr : e.props) {
          if (pr.list) {
            const double k = bc.read(pr.count_type, "a list length");
            if (pr.role == Role::Indices) check_face_size(k, start);
            if (k < 0) fail_byte(kReader, path, start, "negative list length");
            const auto kk = static_cast<std::uint64_t>(k);
            if (pr.role != Role::Indices) {
              if (bc.pos + kk * type_size(pr.type) > bc.size)
                fail_byte(kReader, path, bc.pos, "unexpected end of file in a list");
              bc.pos += kk * type_size(pr.type);
              continue;
            }
            for (std::uint64_t j = 0; j < kk; ++j) {
              const std::size_t at = bc.pos;
              add_index(bc.read(pr.type, "a face index"), at);
            }
            mesh.face_sizes.push_back(static_cast<index_t>(kk));
          } else if (pr.role == Role::Ignore) {
            if (bc.pos + type_size(pr.type) > bc.size)
              fail_byte(kReader, path, bc.pos, "unexpected end of file in element '" + e.name + "'");
            bc.pos += type_size(pr.type);
          } else {
            store(pr.role, bc.read(pr.type, "a vertex property"), p, n, t);
          }
        }
        if (is_vertex) finish_vertex(p, n, t, start);
      }
    }
  }
  return mesh;
}

namespace {

template <class Faces>
void write_ply_impl(const std::vector<vec3>& P, const std::vector<vec3>& N,
                    const std::vector<vec2>& UV, std::size_t num_faces, std::size_t max_face,
                    const Faces& faces, AtomicWriter& out, MeshFormat format,
                    const SaveOptions& options) {
  const bool wn = options.write_normals && !N.empty();
  const bool wt = options.write_uvs && !UV.empty();
  const bool ascii = format == MeshFormat::PlyAscii;
  const bool be = format == MeshFormat::PlyBinaryBigEndian;
  out.put("ply\nformat ");
  out.put(ascii ? "ascii" : be ? "binary_big_endian" : "binary_little_endian");
  out.put(" 1.0\ncomment written by libgeom: ");
  out.put(options.name);
  out.put("\nelement vertex ");
  out.put_uint(P.size());
  out.put("\nproperty double x\nproperty double y\nproperty double z\n");
  if (wn) out.put("property double nx\nproperty double ny\nproperty double nz\n");
  if (wt) out.put("property double s\nproperty double t\n");
  out.put("element face ");
  out.put_uint(num_faces);
  const bool small = max_face < 256;
  out.put(small ? "\nproperty list uchar int vertex_indices\nend_header\n"
                : "\nproperty list int int vertex_indices\nend_header\n");
  const int prec = options.precision;
  const auto num = [&](double d, bool last) {
    if (ascii) {
      out.put_double(d, prec);
      out.put(last ? '\n' : ' ');
    } else if (be) {
      out.put_be(d);
    } else {
      out.put_le(d);
    }
  };
  for (std::size_t i = 0; i < P.size(); ++i) {
    num(P[i].x, false);
    num(P[i].y, false);
    num(P[i].z, !wn && !wt);
    if (wn) {
      num(N[i].x, false);
      num(N[i].y, false);
      num(N[i].z, !wt);
    }
    if (wt) {
      num(UV[i].x, false);
      num(UV[i].y, true);
    }
  }
  faces([&](const index_t* idx, std::size_t k) {
    if (ascii) {
      out.put_uint(k);
      for (std::size_t j = 0; j < k; ++j) {
        out.put(' ');
        out.put_uint(idx[j]);
      }
      out.put('\n');
      return;
    }
    if (small) {
      out.put_le(static_cast<std::uint8_t>(k));
    } else if (be) {
      out.put_be(static_cast<std::int32_t>(k));
    } else {
      out.put_le(static_cast<std::int32_t>(k));
    }
    for (std::size_t j = 0; j < k; ++j) {
      if (be) out.put_be(static_cast<std::int32_t>(idx[j]));
      else out.put_le(static_cast<std::int32_t>(idx[j]));
    }
  });
}

}  // namespace

void write_ply(const Mesh& mesh, AtomicWriter& out, MeshFormat format, const SaveOptions& options) {
  if (mesh.positions.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw Error(ErrorCode::Unsupported, "save_mesh (ply): more than 2^31-1 vertices");
  write_ply_impl(mesh.positions, mesh.normals, mesh.uvs, mesh.triangles.size(), 3,
                 [&](auto&& emit) {
                   for (const auto& t : mesh.triangles) emit(t.data(), 3);
                 },
                 out, format, options);
}

void write_ply(const PolygonMesh& mesh, AtomicWriter& out, MeshFormat format,
               const SaveOptions& options) {
  std::size_t mx = 0;
  for (const index_t k : mesh.face_sizes) mx = std::max<std::size_t>(mx, k);
  write_ply_impl(mesh.positions, mesh.normals, mesh.uvs, mesh.face_sizes.size(), mx,
                 [&](auto&& emit) {
                   std::size_t o = 0;
                   for (const index_t k : mesh.face_sizes) {
                     emit(mesh.face_indices.data() + o, k);
                     o += k;
                   }
                 },
                 out, format, options);
}

}  // namespace geom::detail
