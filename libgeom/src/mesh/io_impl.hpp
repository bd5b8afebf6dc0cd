#pragma once
// Shared pieces of the mesh readers and writers: whole-file reading, error
// messages with file and position, atomic buffered writing, number parsing.

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include <geom/core/error.hpp>
#include <geom/mesh/io.hpp>

namespace geom::detail {

/// "<reader>: <path>: <where>: <what>" as Error(Io).
[[noreturn]] void io_fail(std::string_view reader, const std::string& path,
                          const std::string& where, const std::string& what);
[[noreturn]] inline void fail_line(std::string_view reader, const std::string& path,
                                   std::size_t line, const std::string& what) {
  io_fail(reader, path, "line " + std::to_string(line), what);
}
[[noreturn]] inline void fail_byte(std::string_view reader, const std::string& path,
                                   std::size_t offset, const std::string& what) {
  io_fail(reader, path, "byte " + std::to_string(offset), what);
}

/// The whole file. @throws Error(Io) if it cannot be opened or read.
std::string read_file(const std::string& path, std::string_view reader);

/// Quote a token for an error message (shortened, non-printable escaped).
std::string quote(std::string_view token);

/// Buffered writer to a temporary file beside `path`, renamed over `path` by
/// commit(); destroyed without commit, it removes the temporary file. A
/// `path` that is a device, a FIFO or a socket (/dev/null, /dev/stdout) is
/// written directly: renaming over it would replace the device node.
class AtomicWriter {
 public:
  AtomicWriter(const std::string& path, std::string_view writer);
  ~AtomicWriter();
  AtomicWriter(const AtomicWriter&) = delete;
  AtomicWriter& operator=(const AtomicWriter&) = delete;

  void write(const void* data, std::size_t size) {
    if (size > buf_.size() - used_) {
      flush();
      if (size > buf_.size()) {
        raw_write(data, size);
        return;
      }
    }
    std::memcpy(buf_.data() + used_, data, size);
    used_ += size;
  }
  void put(std::string_view s) { write(s.data(), s.size()); }
  void put(char c) { write(&c, 1); }
  /// Shortest text that parses back to exactly d when precision >= 17;
  /// otherwise %.{precision}g.
  void put_double(double d, int precision);
  void put_uint(std::uint64_t v) {
    char tmp[24];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    write(tmp, static_cast<std::size_t>(r.ptr - tmp));
  }
  template <class T>
  void put_le(T v) {
    write(&v, sizeof v);  // the build targets little-endian machines
  }
  template <class T>
  void put_be(T v) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof v);
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    write(b, sizeof b);
  }
  void commit();

 private:
  void flush();
  void raw_write(const void* data, std::size_t size);
  [[noreturn]] void fail(const std::string& what);
  std::string path_, temp_;
  std::string writer_;
  std::FILE* file_ = nullptr;
  std::vector<char> buf_;
  std::size_t used_ = 0;
  bool committed_ = false;
  bool direct_ = false;  ///< writing into a special file itself (no temporary)
};

/// Line-by-line cursor over text with 1-based line numbers; handles \n,
/// \r\n and \r line ends.
struct LineCursor {
  std::string_view data;
  std::size_t pos = 0;
  std::size_t line = 0;
  bool next(std::string_view& out) {
    if (pos >= data.size()) return false;
    const std::size_t start = pos;
    while (pos < data.size() && data[pos] != '\n' && data[pos] != '\r') ++pos;
    out = data.substr(start, pos - start);
    if (pos < data.size() && data[pos] == '\r') {
      ++pos;
      if (pos < data.size() && data[pos] == '\n') ++pos;
    } else if (pos < data.size()) {
      ++pos;  // '\n'
    }
    ++line;
    return true;
  }
};

inline bool is_space(char c) noexcept {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}
inline void skip_space(std::string_view& s) noexcept {
  std::size_t i = 0;
  while (i < s.size() && is_space(s[i])) ++i;
  s.remove_prefix(i);
}
/// Next whitespace-separated token (empty at the end).
inline std::string_view next_token(std::string_view& s) noexcept {
  skip_space(s);
  std::size_t i = 0;
  while (i < s.size() && !is_space(s[i])) ++i;
  const std::string_view t = s.substr(0, i);
  s.remove_prefix(i);
  return t;
}
/// Parse a whole token as a double (accepts a leading '+'); false if it is
/// not a number. NaN and infinities parse (the caller rejects them).
inline bool parse_double(std::string_view tok, double& out) noexcept {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}
template <class Int>
inline bool parse_int(std::string_view tok, Int& out) noexcept {
  if (!tok.empty() && tok[0] == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return r.ec == std::errc() && r.ptr == tok.data() + tok.size();
}
inline bool starts_with_ci(std::string_view s, std::string_view prefix) noexcept {
  if (s.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    char a = s[i];
    if (a >= 'A' && a <= 'Z') a = static_cast<char>(a - 'A' + 'a');
    if (a != prefix[i]) return false;
  }
  return true;
}

/// triangulate() without validation, moving the buffers (triangulate.cpp).
Mesh triangulate_valid(PolygonMesh&& mesh);

// Per-format readers and writers (io_<format>.cpp). `data` is the whole file.
Mesh read_stl(const std::string& path, const std::string& data, const LoadOptions& options);
void write_stl(const Mesh& mesh, AtomicWriter& out, bool binary, const SaveOptions& options);
PolygonMesh read_obj(const std::string& path, const std::string& data);
void write_obj(const PolygonMesh& mesh, AtomicWriter& out, const SaveOptions& options);
void write_obj(const Mesh& mesh, AtomicWriter& out, const SaveOptions& options);
void write_obj_parts(std::span<const MeshPart> parts, AtomicWriter& out, const SaveOptions& options);
PolygonMesh read_ply(const std::string& path, const std::string& data);
void write_ply(const Mesh& mesh, AtomicWriter& out, MeshFormat format, const SaveOptions& options);
void write_ply(const PolygonMesh& mesh, AtomicWriter& out, MeshFormat format, const SaveOptions& options);
PolygonMesh read_off(const std::string& path, const std::string& data);
void write_off(const PolygonMesh& mesh, AtomicWriter& out, const SaveOptions& options);
void write_off(const Mesh& mesh, AtomicWriter& out, const SaveOptions& options);
Mesh read_3mf(const std::string& path, const std::string& data);
void write_3mf(const Mesh& mesh, AtomicWriter& out, const SaveOptions& options);
void write_3mf_parts(std::span<const MeshPart> parts, AtomicWriter& out, const SaveOptions& options);
/// Millimetres per unit of SaveOptions::units. @throws Error(InvalidArgument)
/// for an unknown unit.
double millimetres_per_unit(const std::string& units);
Mesh read_gltf(const std::string& path, const std::string& data, bool binary);
void write_gltf(const Mesh& mesh, AtomicWriter& out, bool binary, const SaveOptions& options);
void write_gltf_parts(std::span<const MeshPart> parts, AtomicWriter& out, bool binary,
                      const SaveOptions& options);

}  // namespace geom::detail
