// STL reader and writer (binary and ASCII).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include <geom/mesh/mesh_ops.hpp>

#include "io_impl.hpp"
#include "core/format_impl.hpp"

namespace geom::detail {

bool stl_is_ascii(const std::string& data);

namespace {

constexpr std::string_view kReader = "STL reader";

Mesh read_binary(const std::string& path, const std::string& data) {
  if (data.size() < 84)
    fail_byte(kReader, path, data.size(),
              "truncated binary STL: a header of 84 bytes is needed, the file has " +
                  std::to_string(data.size()) + " bytes");
  std::uint32_t n;
  std::memcpy(&n, data.data() + 80, 4);
  const std::uint64_t need = 84 + 50ull * n;
  if (data.size() < need)
    fail_byte(kReader, path, data.size(),
              "truncated binary STL: the header announces " + std::to_string(n) +
                  " triangles (" + std::to_string(need) + " bytes), the file has " +
                  std::to_string(data.size()) + " bytes");
  // Trailing bytes after the last triangle (seen in real files) are ignored.
  Mesh mesh;
  mesh.positions.resize(3ull * n);
  mesh.triangles.resize(n);
  const char* p = data.data() + 84;
  for (std::uint32_t t = 0; t < n; ++t, p += 50) {
    float v[9];
    std::memcpy(v, p + 12, sizeof v);
    for (int k = 0; k < 9; ++k)
      if (!std::isfinite(v[k]))
        fail_byte(kReader, path, static_cast<std::size_t>(p + 12 + 4 * k - data.data()),
                  "coordinate " + std::to_string(k % 3) + " of corner " + std::to_string(k / 3) +
                      " of triangle " + std::to_string(t) + " is not finite (" +
                      detail::num(v[k]) + ")");
    for (int c = 0; c < 3; ++c)
      mesh.positions[3ull * t + static_cast<std::size_t>(c)] =
          vec3(v[3 * c], v[3 * c + 1], v[3 * c + 2]);
    mesh.triangles[t] = {3 * t, 3 * t + 1, 3 * t + 2};
  }
  return mesh;
}

Mesh read_ascii(const std::string& path, const std::string& data) {
  Mesh mesh;
  LineCursor cur{data};
  std::string_view line;
  enum class State { Outside, InSolid, InFacet, InLoop, AfterLoop };
  State st = State::Outside;
  int corners = 0;
  std::size_t facet_line = 0;
  const auto expect = [&](const std::string& what, std::string_view got) {
    fail_line(kReader, path, cur.line, "expected " + what + ", got " + quote(got));
  };
  while (cur.next(line)) {
    std::string_view rest = line;
    const std::string_view raw = next_token(rest);
    if (raw.empty()) continue;
    // Keywords are case-insensitive in practice (some exporters shout).
    char kwbuf[16] = {};
    std::string_view kw = raw;
    if (raw.size() < sizeof kwbuf) {
      for (std::size_t i = 0; i < raw.size(); ++i)
        kwbuf[i] = (raw[i] >= 'A' && raw[i] <= 'Z') ? static_cast<char>(raw[i] - 'A' + 'a') : raw[i];
      kw = std::string_view(kwbuf, raw.size());
    }
    switch (st) {
      case State::Outside:
        if (kw != "solid") expect("'solid'", raw);
        st = State::InSolid;
        break;
      case State::InSolid:
        if (kw == "endsolid") {
          st = State::Outside;
        } else if (kw == "facet") {
          facet_line = cur.line;
          st = State::InFacet;  // the normal is recomputed, so not checked
        } else {
          expect("'facet' or 'endsolid'", raw);
        }
        break;
      case State::InFacet:
        if (kw != "outer" || !starts_with_ci(next_token(rest), "loop")) expect("'outer loop'", line);
        st = State::InLoop;
        corners = 0;
        break;
      case State::InLoop:
        if (kw == "vertex") {
          if (corners == 3) fail_line(kReader, path, cur.line, "a facet has more than 3 vertices");
          vec3 p;
          for (int k = 0; k < 3; ++k) {
            const std::string_view tok = next_token(rest);
            if (tok.empty())
              fail_line(kReader, path, cur.line, "vertex needs 3 coordinates, got " + std::to_string(k));
            if (!parse_double(tok, p[k])) expect("a number", tok);
            if (!std::isfinite(p[k]))
              fail_line(kReader, path, cur.line, "coordinate " + quote(tok) + " is not finite");
          }
          if (!next_token(rest).empty()) expect("the end of the line after 3 coordinates", rest);
          mesh.positions.push_back(p);
          ++corners;
        } else if (kw == "endloop") {
          if (corners != 3)
            fail_line(kReader, path, cur.line,
                      "a facet needs 3 vertices, got " + std::to_string(corners));
          st = State::AfterLoop;
        } else {
          expect("'vertex' or 'endloop'", raw);
        }
        break;
      case State::AfterLoop: {
        if (kw != "endfacet") expect("'endfacet'", raw);
        const auto b = static_cast<index_t>(mesh.positions.size() - 3);
        mesh.triangles.push_back({b, b + 1, b + 2});
        st = State::InSolid;
        break;
      }
    }
  }
  if (st == State::InFacet || st == State::InLoop || st == State::AfterLoop)
    fail_line(kReader, path, cur.line,
              "unexpected end of file inside the facet that starts at line " +
                  std::to_string(facet_line));
  if (mesh.triangles.empty() && st == State::Outside && cur.line == 0)
    fail_line(kReader, path, 1, "no 'solid' found");
  return mesh;
}

}  // namespace

Mesh read_stl(const std::string& path, const std::string& data, const LoadOptions& options) {
  Mesh mesh = stl_is_ascii(data) ? read_ascii(path, data) : read_binary(path, data);
  if (options.weld_stl) mesh = weld_vertices(mesh, options.weld_tolerance);
  return mesh;
}

void write_stl(const Mesh& mesh, AtomicWriter& out, bool binary, const SaveOptions& options) {
  const auto& P = mesh.positions;
  const auto normal = [&](const Mesh::Triangle& t) {
    const vec3 n = glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]);
    const double l = glm::length(n);
    return l > 0.0 ? n / l : vec3(0.0);
  };
  if (binary) {
    if (mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max())
      throw Error(ErrorCode::Unsupported, "save_mesh (stl): binary STL holds at most 2^32-1 triangles (" +
                                              std::to_string(mesh.triangles.size()) + ")");
    // The header must not start with "solid", which readers take for ASCII.
    char header[80] = {};
    const std::string h = "binary STL written by libgeom: " + options.name;
    std::memcpy(header, h.data(), std::min<std::size_t>(h.size(), 80));
    out.write(header, 80);
    out.put_le(static_cast<std::uint32_t>(mesh.triangles.size()));
    for (const auto& t : mesh.triangles) {
      const vec3 n = normal(t);
      float rec[12] = {static_cast<float>(n.x), static_cast<float>(n.y), static_cast<float>(n.z)};
      for (std::size_t c = 0; c < 3; ++c)
        for (int k = 0; k < 3; ++k) rec[3 + 3 * c + static_cast<std::size_t>(k)] = static_cast<float>(P[t[c]][k]);
      out.write(rec, sizeof rec);
      const std::uint16_t attr = 0;
      out.put_le(attr);
    }
    return;
  }
  const int prec = options.precision;
  out.put("solid ");
  out.put(options.name);
  out.put('\n');
  for (const auto& t : mesh.triangles) {
    const vec3 n = normal(t);
    out.put("facet normal ");
    for (int k = 0; k < 3; ++k) {
      if (k) out.put(' ');
      out.put_double(n[k], prec);
    }
    out.put("\n outer loop\n");
    for (std::size_t c = 0; c < 3; ++c) {
      out.put("  vertex ");
      for (int k = 0; k < 3; ++k) {
        if (k) out.put(' ');
        out.put_double(P[t[c]][k], prec);
      }
      out.put('\n');
    }
    out.put(" endloop\nendfacet\n");
  }
  out.put("endsolid ");
  out.put(options.name);
  out.put('\n');
}

}  // namespace geom::detail
