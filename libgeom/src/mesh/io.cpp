#include <geom/mesh/io.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <set>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <geom/core/error.hpp>
#include <geom/mesh/mesh_ops.hpp>
#include <geom/mesh/triangulate.hpp>

#include "io_impl.hpp"
#include "core/output_target_impl.hpp"

namespace geom {

namespace detail {

void io_fail(std::string_view reader, const std::string& path, const std::string& where,
             const std::string& what) {
  std::string msg(reader);
  msg += ": ";
  msg += path;
  if (!where.empty()) msg += ": " + where;
  msg += ": " + what;
  throw Error(ErrorCode::Io, msg);
}

std::string read_file(const std::string& path, std::string_view reader) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) io_fail(reader, path, "", std::string("cannot open: ") + std::strerror(errno));
  // (A folder opens on Linux; its size reads as 2^63 - 1.)
  if (struct stat st {}; ::fstat(::fileno(f), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISFIFO(st.st_mode) &&
                         !S_ISCHR(st.st_mode)) {
    std::fclose(f);
    io_fail(reader, path, "", S_ISDIR(st.st_mode) ? "is a directory, not a file" : "not a regular file");
  }
  std::string data;
  char buf[1 << 16];
  std::size_t got;
  if (std::fseek(f, 0, SEEK_END) == 0) {
    const long size = std::ftell(f);
    if (size > 0) data.reserve(static_cast<std::size_t>(size));
    std::fseek(f, 0, SEEK_SET);
  }
  while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) data.append(buf, got);
  const bool bad = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (bad) io_fail(reader, path, "", std::string("read failed: ") + std::strerror(err));
  return data;
}

std::string quote(std::string_view token) {
  std::string s = "'";
  const std::size_t n = std::min<std::size_t>(token.size(), 40);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<unsigned char>(token[i]);
    if (c >= 32 && c < 127) {
      s += static_cast<char>(c);
    } else {
      char tmp[8];
      std::snprintf(tmp, sizeof tmp, "\\x%02x", c);
      s += tmp;
    }
  }
  if (token.size() > n) s += "...";
  return s + "'";
}

namespace {
std::atomic<unsigned> temp_counter{0};
}

AtomicWriter::AtomicWriter(const std::string& path, std::string_view writer)
    : path_(output_target(path)), writer_(writer), buf_(std::size_t{1} << 20) {
  const std::filesystem::path p(path_);
  if (p.filename().empty())
    throw Error(ErrorCode::Io, writer_ + ": " + path + ": not a file name");
  if (is_special_file(path_)) {
    direct_ = true;
    file_ = std::fopen(path_.c_str(), "wb");
    if (!file_) throw Error(ErrorCode::Io, writer_ + ": " + path + ": cannot open: " + std::strerror(errno));
    return;
  }
  const std::filesystem::path dir = p.parent_path();
  // Hidden, unique per process and writer, in the target's folder so that
  // the final rename stays on one file system. (Appended piecewise: GCC 12
  // -O3 warns falsely on "." + std::string&&.)
  std::string name(1, '.');
  name += p.filename().string();
  name += ".tmp";
  name += std::to_string(::getpid());
  name += '_';
  name += std::to_string(temp_counter++);
  temp_ = (dir / name).string();
  file_ = std::fopen(temp_.c_str(), "wb");
  if (!file_)
    throw Error(ErrorCode::Io, writer_ + ": " + path + ": cannot create a file in its folder: " +
                                   std::strerror(errno));
}

AtomicWriter::~AtomicWriter() {
  if (file_) std::fclose(file_);
  if (!committed_ && !direct_) std::remove(temp_.c_str());
}

void AtomicWriter::fail(const std::string& what) {
  const int err = errno;
  if (file_) std::fclose(file_);
  file_ = nullptr;
  if (!direct_) std::remove(temp_.c_str());
  throw Error(ErrorCode::Io, writer_ + ": " + path_ + ": " + what + ": " + std::strerror(err));
}

void AtomicWriter::raw_write(const void* data, std::size_t size) {
  if (!file_) fail("write after close");
  if (std::fwrite(data, 1, size, file_) != size) fail("write failed");
}

void AtomicWriter::flush() {
  if (used_ == 0) return;
  raw_write(buf_.data(), used_);
  used_ = 0;
}

void AtomicWriter::put_double(double d, int precision) {
  char tmp[40];
  if (precision >= 17) {
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, d);
    write(tmp, static_cast<std::size_t>(r.ptr - tmp));
  } else {
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, d, std::chars_format::general, precision);
    write(tmp, static_cast<std::size_t>(r.ptr - tmp));
  }
}

void AtomicWriter::commit() {
  flush();
  if (std::fflush(file_) != 0) fail("write failed");
  if (!direct_) {
    if (::fsync(::fileno(file_)) != 0 && errno != EINVAL) fail("sync failed");
    if (!keep_mode(::fileno(file_), path_)) fail("cannot keep the replaced file's permissions");
  }
  const int rc = std::fclose(file_);
  file_ = nullptr;
  if (rc != 0) fail("close failed");
  if (!direct_ && std::rename(temp_.c_str(), path_.c_str()) != 0) fail("rename failed");
  committed_ = true;
}

}  // namespace detail

namespace {

struct FormatName {
  MeshFormat format;
  std::string_view name;
};
constexpr FormatName kNames[] = {
    {MeshFormat::Auto, "auto"},         {MeshFormat::StlBinary, "stl"},
    {MeshFormat::StlAscii, "stl_ascii"}, {MeshFormat::Obj, "obj"},
    {MeshFormat::PlyAscii, "ply_ascii"}, {MeshFormat::PlyBinary, "ply"},
    {MeshFormat::PlyBinaryBigEndian, "ply_be"}, {MeshFormat::Off, "off"},
    {MeshFormat::ThreeMF, "3mf"},       {MeshFormat::Gltf, "gltf"},
    {MeshFormat::Glb, "glb"},
};

std::string lower(std::string_view s) {
  std::string r(s);
  for (auto& c : r)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return r;
}

std::string known_names() {
  std::string s;
  for (const auto& n : kNames) {
    if (!s.empty()) s += ", ";
    s += n.name;
  }
  return s;
}

bool is_text_stl(const std::string& data) {
  // ASCII when it starts with "solid" (after whitespace) and the size is not
  // exactly that of a binary file with the count in its header, and the
  // text has a facet or ends the solid.
  std::size_t i = 0;
  while (i < data.size() && i < 256 && detail::is_space(data[i])) ++i;
  if (!detail::starts_with_ci(std::string_view(data).substr(i), "solid")) return false;
  if (data.size() >= 84) {
    std::uint32_t n;
    std::memcpy(&n, data.data() + 80, 4);
    if (84 + 50ull * n == data.size()) return false;
  }
  const std::string_view head = std::string_view(data).substr(0, 4096);
  return head.find("facet") != std::string_view::npos ||
         head.find("endsolid") != std::string_view::npos ||
         data.find_first_of(std::string_view("\0", 1)) == std::string::npos;
}

// Format from the first bytes, for files without a known extension.
MeshFormat sniff_format(const std::string& data) {
  std::string_view s(data);
  if (s.size() >= 4 && s.compare(0, 4, "glTF") == 0) return MeshFormat::Glb;
  if (s.size() >= 4 && s.compare(0, 4, "PK\x03\x04") == 0) return MeshFormat::ThreeMF;
  if (s.size() >= 4 && (s.compare(0, 4, "ply\n") == 0 || s.compare(0, 4, "ply\r") == 0))
    return MeshFormat::PlyBinary;
  if (s.size() >= 84) {
    std::uint32_t n;
    std::memcpy(&n, data.data() + 80, 4);
    if (84 + 50ull * n <= data.size() && 84 + 50ull * n + 64 > data.size() && !is_text_stl(data))
      return MeshFormat::StlBinary;
  }
  std::size_t i = 0;
  while (i < s.size() && i < 4096 && detail::is_space(s[i])) ++i;
  s.remove_prefix(i);
  if (detail::starts_with_ci(s, "solid")) return MeshFormat::StlAscii;
  if (s.starts_with("{")) return MeshFormat::Gltf;
  std::string_view first = s.substr(0, s.find_first_of(" \t\r\n"));
  if (first.size() >= 3 && first.substr(first.size() - 3) == "OFF" && first.size() <= 6) return MeshFormat::Off;
  // OBJ: the first statement (after comments) is a known keyword.
  detail::LineCursor cur{s};
  std::string_view line;
  while (cur.next(line) && cur.line < 1000) {
    std::string_view rest = line;
    const std::string_view kw = detail::next_token(rest);
    if (kw.empty() || kw[0] == '#') continue;
    if (kw == "v" || kw == "vn" || kw == "vt" || kw == "f" || kw == "o" || kw == "g" ||
        kw == "mtllib" || kw == "usemtl" || kw == "s")
      return MeshFormat::Obj;
    break;
  }
  return MeshFormat::Auto;
}

}  // namespace

std::string_view to_string(MeshFormat format) noexcept {
  for (const auto& n : kNames)
    if (n.format == format) return n.name;
  return "unknown";
}

MeshFormat mesh_format_from_string(std::string_view name) {
  const std::string l = lower(name);
  for (const auto& n : kNames)
    if (n.name == l) return n.format;
  if (l == "stl_binary") return MeshFormat::StlBinary;
  if (l == "ply_binary" || l == "ply_le") return MeshFormat::PlyBinary;
  throw Error(ErrorCode::InvalidArgument, "mesh format: unknown name '" + std::string(name) +
                                              "' (known: " + known_names() + ")");
}

MeshFormat mesh_format_from_path(const std::string& path) {
  const std::string ext = lower(std::filesystem::path(path).extension().string());
  if (ext == ".stl") return MeshFormat::StlBinary;
  if (ext == ".obj") return MeshFormat::Obj;
  if (ext == ".ply") return MeshFormat::PlyBinary;
  if (ext == ".off") return MeshFormat::Off;
  if (ext == ".3mf") return MeshFormat::ThreeMF;
  if (ext == ".gltf") return MeshFormat::Gltf;
  if (ext == ".glb") return MeshFormat::Glb;
  throw Error(ErrorCode::InvalidArgument,
              "mesh format: cannot tell the format of '" + path + "' from its extension '" +
                  ext + "' (known: .stl, .obj, .ply, .off, .3mf, .gltf, .glb)");
}

namespace {
// glTF accessors must have at least one element and lib3mf refuses a mesh
// object without triangles: those formats cannot hold an empty mesh.
bool needs_triangles(MeshFormat f) {
  return f == MeshFormat::ThreeMF || f == MeshFormat::Gltf || f == MeshFormat::Glb;
}
}  // namespace

void save_mesh(const Mesh& mesh, const std::string& path, MeshFormat format) {
  SaveOptions o;
  o.format = format;
  save_mesh(mesh, path, o);
}

void save_mesh(const Mesh& mesh, const std::string& path, const SaveOptions& options) {
  mesh.validate();
  if (options.precision < 1 || options.precision > 17)
    throw Error(ErrorCode::InvalidArgument, "save_mesh: precision must be in [1, 17] (precision=" +
                                                std::to_string(options.precision) + ")");
  const MeshFormat f =
      options.format == MeshFormat::Auto ? mesh_format_from_path(path) : options.format;
  const std::string who = "save_mesh (" + std::string(to_string(f)) + ")";
  (void)detail::millimetres_per_unit(options.units);  // (validated before the target is touched)
  if (mesh.triangles.empty() && needs_triangles(f))
    throw Error(ErrorCode::InvalidArgument,
                who + ": the mesh has no triangles, and a " + std::string(to_string(f)) +
                    " file needs at least one (stl, obj, ply and off can hold an empty mesh)");
  detail::AtomicWriter out(path, who);
  switch (f) {
    case MeshFormat::StlBinary: detail::write_stl(mesh, out, true, options); break;
    case MeshFormat::StlAscii: detail::write_stl(mesh, out, false, options); break;
    case MeshFormat::Obj: detail::write_obj(mesh, out, options); break;
    case MeshFormat::PlyAscii:
    case MeshFormat::PlyBinary:
    case MeshFormat::PlyBinaryBigEndian: detail::write_ply(mesh, out, f, options); break;
    case MeshFormat::Off: detail::write_off(mesh, out, options); break;
    case MeshFormat::ThreeMF: detail::write_3mf(mesh, out, options); break;
    case MeshFormat::Gltf: detail::write_gltf(mesh, out, false, options); break;
    case MeshFormat::Glb: detail::write_gltf(mesh, out, true, options); break;
    case MeshFormat::Auto: break;
  }
  out.commit();
}

bool format_has_parts(MeshFormat format) noexcept {
  switch (format) {
    case MeshFormat::Obj: case MeshFormat::StlAscii: case MeshFormat::ThreeMF:
    case MeshFormat::Gltf: case MeshFormat::Glb: return true;
    default: return false;
  }
}

void save_mesh_parts(std::span<const MeshPart> parts, const std::string& path, const SaveOptions& options) {
  if (parts.empty()) throw Error(ErrorCode::InvalidArgument, "save_mesh_parts: needs at least one part");
  if (options.precision < 1 || options.precision > 17)
    throw Error(ErrorCode::InvalidArgument, "save_mesh_parts: precision must be in [1, 17] (precision=" +
                                                std::to_string(options.precision) + ")");
  std::set<std::string> names;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const MeshPart& p = parts[i];
    const std::string which = "save_mesh_parts: part " + std::to_string(i);
    if (!p.mesh) throw Error(ErrorCode::InvalidArgument, which + " has no mesh");
    if (p.name.empty()) throw Error(ErrorCode::InvalidArgument, which + " has an empty name");
    if (!names.insert(p.name).second)
      throw Error(ErrorCode::InvalidArgument, which + ": the name '" + p.name + "' is used by an earlier part");
    p.mesh->validate();
  }
  const MeshFormat f = options.format == MeshFormat::Auto ? mesh_format_from_path(path) : options.format;
  if (!format_has_parts(f))
    throw Error(ErrorCode::InvalidArgument,
                "save_mesh_parts: the " + std::string(to_string(f)) +
                    " format holds one mesh per file (formats with parts: obj, stl_ascii, 3mf, gltf, glb)");
  const std::string who = "save_mesh_parts (" + std::string(to_string(f)) + ")";
  (void)detail::millimetres_per_unit(options.units);
  if (needs_triangles(f))
    for (const MeshPart& p : parts)
      if (p.mesh->triangles.empty())
        throw Error(ErrorCode::InvalidArgument, who + ": part '" + p.name + "' has no triangles, and a " +
                                                    std::string(to_string(f)) + " file needs at least one per part");
  detail::AtomicWriter out(path, who);
  switch (f) {
    case MeshFormat::Obj: detail::write_obj_parts(parts, out, options); break;
    case MeshFormat::StlAscii:
      for (const MeshPart& p : parts) {
        SaveOptions o = options;
        o.name = p.name;
        detail::write_stl(*p.mesh, out, false, o);
      }
      break;
    case MeshFormat::ThreeMF: detail::write_3mf_parts(parts, out, options); break;
    case MeshFormat::Gltf: detail::write_gltf_parts(parts, out, false, options); break;
    case MeshFormat::Glb: detail::write_gltf_parts(parts, out, true, options); break;
    default: break;
  }
  out.commit();
}

Mesh load_mesh(const std::string& path, MeshFormat format) {
  LoadOptions o;
  o.format = format;
  return load_mesh(path, o);
}

Mesh load_mesh(const std::string& path, const LoadOptions& options) {
  MeshFormat f = options.format;
  const std::string data = detail::read_file(path, "load_mesh");
  if (data.empty()) detail::io_fail("load_mesh", path, "", "the file is empty");
  if (f == MeshFormat::Auto) {
    try {
      f = mesh_format_from_path(path);
    } catch (const Error&) {
      f = sniff_format(data);
      if (f == MeshFormat::Auto)
        detail::io_fail("load_mesh", path, "",
                        "unknown format: the extension is not one of .stl, .obj, .ply, .off, "
                        ".3mf, .gltf, .glb and the content is not recognised");
    }
  }
  switch (f) {
    case MeshFormat::StlBinary:
    case MeshFormat::StlAscii: return detail::read_stl(path, data, options);
    case MeshFormat::Obj: return detail::triangulate_valid(detail::read_obj(path, data));
    case MeshFormat::PlyAscii:
    case MeshFormat::PlyBinary:
    case MeshFormat::PlyBinaryBigEndian: return detail::triangulate_valid(detail::read_ply(path, data));
    case MeshFormat::Off: return detail::triangulate_valid(detail::read_off(path, data));
    case MeshFormat::ThreeMF: return detail::read_3mf(path, data);
    case MeshFormat::Gltf:
    case MeshFormat::Glb:
      return detail::read_gltf(path, data, data.size() >= 4 && data.compare(0, 4, "glTF") == 0);
    case MeshFormat::Auto: break;
  }
  LIBGEOM_ASSERT(false, "load_mesh: unhandled format");
  return {};
}

PolygonMesh load_obj_polygons(const std::string& path) {
  const std::string data = detail::read_file(path, "load_obj_polygons");
  if (data.empty()) detail::io_fail("OBJ reader", path, "", "the file is empty");
  return detail::read_obj(path, data);
}

PolygonMesh load_polygons(const std::string& path) {
  const MeshFormat f = mesh_format_from_path(path);
  const std::string data = detail::read_file(path, "load_polygons");
  if (data.empty()) detail::io_fail("load_polygons", path, "", "the file is empty");
  switch (f) {
    case MeshFormat::Obj: return detail::read_obj(path, data);
    case MeshFormat::Off: return detail::read_off(path, data);
    case MeshFormat::PlyAscii:
    case MeshFormat::PlyBinary:
    case MeshFormat::PlyBinaryBigEndian: return detail::read_ply(path, data);
    default: return to_polygon_mesh(load_mesh(path));
  }
}

void save_polygons(const PolygonMesh& mesh, const std::string& path) {
  mesh.validate();
  const MeshFormat f = mesh_format_from_path(path);
  const SaveOptions options;
  detail::AtomicWriter out(path, "save_polygons");
  switch (f) {
    case MeshFormat::Obj: detail::write_obj(mesh, out, options); break;
    case MeshFormat::Off: detail::write_off(mesh, out, options); break;
    case MeshFormat::PlyAscii:
    case MeshFormat::PlyBinary:
    case MeshFormat::PlyBinaryBigEndian: detail::write_ply(mesh, out, f, options); break;
    default:
      throw Error(ErrorCode::Unsupported,
                  "save_polygons: format " + std::string(to_string(f)) +
                      " stores triangles only (use .obj, .off or .ply)");
  }
  out.commit();
}

namespace detail {
bool stl_is_ascii(const std::string& data) { return is_text_stl(data); }
}  // namespace detail

}  // namespace geom
