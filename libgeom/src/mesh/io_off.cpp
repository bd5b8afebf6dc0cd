// OFF reader (OFF, COFF, NOFF, CNOFF, STOFF...; with or without the edge
// count, '#' comments) and writer.
#include <cmath>
#include <cstdint>
#include <limits>

#include "io_impl.hpp"

namespace geom::detail {

namespace {
constexpr std::string_view kReader = "OFF reader";

// Next non-empty line with comments stripped.
bool next_content(LineCursor& cur, std::string_view& line) {
  while (cur.next(line)) {
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    skip_space(line);
    if (!line.empty()) return true;
  }
  return false;
}
}  // namespace

PolygonMesh read_off(const std::string& path, const std::string& data) {
  LineCursor cur{data};
  std::string_view line;
  if (!next_content(cur, line)) fail_line(kReader, path, cur.line, "no 'OFF' header found");
  std::string_view rest = line;
  const std::string_view kw = next_token(rest);
  // The keyword is [ST][C][N][4][n]OFF; colours and uvs are skipped.
  if (kw.size() < 3 || kw.substr(kw.size() - 3) != "OFF")
    fail_line(kReader, path, cur.line, "expected an 'OFF' header, got " + quote(kw));
  const std::string_view prefix = kw.substr(0, kw.size() - 3);
  if (prefix.find('4') != std::string_view::npos || prefix.find('n') != std::string_view::npos)
    fail_line(kReader, path, cur.line, "only 3D OFF files are supported, got " + quote(kw));
  const bool has_st = prefix.find("ST") != std::string_view::npos;
  const bool has_c = prefix.find('C') != std::string_view::npos;
  const bool has_n = prefix.find('N') != std::string_view::npos;
  // Counts may follow the keyword on the same line.
  skip_space(rest);
  if (rest.empty()) {
    if (!next_content(cur, line)) fail_line(kReader, path, cur.line + 1, "missing the counts line");
    rest = line;
  }
  std::uint64_t nv = 0, nf = 0, ne = 0;
  {
    const std::string_view a = next_token(rest), b = next_token(rest), c = next_token(rest);
    if (!parse_int(a, nv) || !parse_int(b, nf) || (!c.empty() && !parse_int(c, ne)))
      fail_line(kReader, path, cur.line,
                "expected counts '<vertices> <faces> [<edges>]', got " + quote(line));
    if (!next_token(rest).empty())
      fail_line(kReader, path, cur.line, "too many values on the counts line");
  }
  (void)ne;  // the edge count is informative only
  if (nv > std::numeric_limits<index_t>::max() || nv > data.size() || nf > data.size())
    fail_line(kReader, path, cur.line, "the counts (" + std::to_string(nv) + " vertices, " +
                                           std::to_string(nf) + " faces) exceed what the file can hold");
  PolygonMesh mesh;
  mesh.positions.reserve(nv);
  if (has_n) mesh.normals.reserve(nv);
  if (has_st) mesh.uvs.reserve(nv);
  const auto number = [&](std::string_view& r, const char* what) {
    const std::string_view tok = next_token(r);
    if (tok.empty()) fail_line(kReader, path, cur.line, std::string("missing ") + what);
    double d;
    if (!parse_double(tok, d)) fail_line(kReader, path, cur.line, "expected a number for " + std::string(what) + ", got " + quote(tok));
    if (!std::isfinite(d)) fail_line(kReader, path, cur.line, std::string(what) + " " + quote(tok) + " is not finite");
    return d;
  };
  for (std::uint64_t i = 0; i < nv; ++i) {
    if (!next_content(cur, line))
      fail_line(kReader, path, cur.line + 1, "unexpected end of file: " + std::to_string(nv) +
                                                 " vertices announced, " + std::to_string(i) + " found");
    rest = line;
    vec3 p;
    for (int k = 0; k < 3; ++k) p[k] = number(rest, "a coordinate");
    mesh.positions.push_back(p);
    if (has_n) {
      vec3 n;
      for (int k = 0; k < 3; ++k) n[k] = number(rest, "a normal component");
      mesh.normals.push_back(n);
    }
    (void)has_c;  // colours (3 or 4 values) follow; ignored
    if (has_st) {
      // Texture coordinates come last, after any colour.
      std::vector<double> tail;
      for (std::string_view tok = next_token(rest); !tok.empty(); tok = next_token(rest)) {
        double d;
        if (!parse_double(tok, d)) fail_line(kReader, path, cur.line, "expected a number, got " + quote(tok));
        tail.push_back(d);
      }
      if (tail.size() < 2) fail_line(kReader, path, cur.line, "missing texture coordinates");
      mesh.uvs.emplace_back(tail[tail.size() - 2], tail[tail.size() - 1]);
    }
  }
  for (std::uint64_t f = 0; f < nf; ++f) {
    if (!next_content(cur, line))
      fail_line(kReader, path, cur.line + 1, "unexpected end of file: " + std::to_string(nf) +
                                                 " faces announced, " + std::to_string(f) + " found");
    rest = line;
    const std::string_view ktok = next_token(rest);
    std::uint64_t k;
    if (!parse_int(ktok, k)) fail_line(kReader, path, cur.line, "expected a vertex count, got " + quote(ktok));
    if (k < 3) fail_line(kReader, path, cur.line, "face " + std::to_string(f) + " has " + std::to_string(k) + " vertices (at least 3 needed)");
    for (std::uint64_t j = 0; j < k; ++j) {
      const std::string_view tok = next_token(rest);
      std::int64_t idx;
      if (tok.empty())
        fail_line(kReader, path, cur.line, "face " + std::to_string(f) + " announces " + std::to_string(k) +
                                               " vertices, has " + std::to_string(j));
      if (!parse_int(tok, idx)) fail_line(kReader, path, cur.line, "expected a vertex index, got " + quote(tok));
      if (idx < 0 || static_cast<std::uint64_t>(idx) >= nv)
        fail_line(kReader, path, cur.line, "vertex index " + std::to_string(idx) + " out of range (" +
                                               std::to_string(nv) + " vertices)");
      mesh.face_indices.push_back(static_cast<index_t>(idx));
    }
    mesh.face_sizes.push_back(static_cast<index_t>(k));
    // Anything after the indices is a face colour: ignored.
  }
  return mesh;
}

namespace {
template <class Faces>
void write_off_impl(const std::vector<vec3>& P, std::size_t nf, const Faces& faces,
                    AtomicWriter& out, const SaveOptions& options) {
  out.put("OFF\n# written by libgeom: ");
  out.put(options.name);
  out.put('\n');
  out.put_uint(P.size());
  out.put(' ');
  out.put_uint(nf);
  out.put(" 0\n");
  for (const auto& p : P) {
    for (int k = 0; k < 3; ++k) {
      if (k) out.put(' ');
      out.put_double(p[k], options.precision);
    }
    out.put('\n');
  }
  faces([&](const index_t* idx, std::size_t k) {
    out.put_uint(k);
    for (std::size_t j = 0; j < k; ++j) {
      out.put(' ');
      out.put_uint(idx[j]);
    }
    out.put('\n');
  });
}
}  // namespace

void write_off(const Mesh& mesh, AtomicWriter& out, const SaveOptions& options) {
  write_off_impl(mesh.positions, mesh.triangles.size(),
                 [&](auto&& emit) {
                   for (const auto& t : mesh.triangles) emit(t.data(), 3);
                 },
                 out, options);
}

void write_off(const PolygonMesh& mesh, AtomicWriter& out, const SaveOptions& options) {
  write_off_impl(mesh.positions, mesh.face_sizes.size(),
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
