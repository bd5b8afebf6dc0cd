// geom::load_cage: polygon files through the mesh module's readers, plus
// OpenSubdiv's "t" tag lines in OBJ files.
#include <geom/subdiv/cage_io.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <geom/core/error.hpp>
#include <geom/mesh/io.hpp>

#include "mesh/io_impl.hpp"

namespace geom {

namespace {

constexpr std::string_view kReader = "load_cage";

std::string_view next_token(std::string_view& s) {
  std::size_t i = 0;
  while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
  std::size_t j = i;
  while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
  const std::string_view tok = s.substr(i, j - i);
  s.remove_prefix(j);
  return tok;
}

struct Tag {
  std::string name;
  std::vector<long long> ints;
  std::vector<double> floats;
  std::size_t line = 0;
};

// Parses "t name ni/nf/ns ints... floats... strings..." (the text after "t").
Tag parse_tag(std::string_view rest, const std::string& path, std::size_t line) {
  Tag t;
  t.line = line;
  t.name = std::string(next_token(rest));
  const std::string_view counts = next_token(rest);
  long long n[3] = {0, 0, 0};
  {
    std::string_view c = counts;
    for (int k = 0; k < 3; ++k) {
      const std::size_t slash = k < 2 ? c.find('/') : c.size();
      if (slash == std::string_view::npos)
        detail::fail_line(kReader, path, line,
                          "tag '" + t.name + "' needs counts ints/floats/strings, got " + detail::quote(counts));
      const std::string_view part = c.substr(0, slash);
      const auto r = std::from_chars(part.data(), part.data() + part.size(), n[k]);
      if (r.ec != std::errc() || r.ptr != part.data() + part.size() || n[k] < 0)
        detail::fail_line(kReader, path, line,
                          "tag '" + t.name + "' needs counts ints/floats/strings, got " + detail::quote(counts));
      c = k < 2 ? c.substr(slash + 1) : std::string_view();
    }
  }
  for (long long i = 0; i < n[0]; ++i) {
    const std::string_view tok = next_token(rest);
    long long v = 0;
    const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (tok.empty() || r.ec != std::errc() || r.ptr != tok.data() + tok.size())
      detail::fail_line(kReader, path, line,
                        "tag '" + t.name + "': expected " + std::to_string(n[0]) + " integers, got " +
                            (tok.empty() ? std::string("fewer") : detail::quote(tok)));
    t.ints.push_back(v);
  }
  for (long long i = 0; i < n[1]; ++i) {
    const std::string_view tok = next_token(rest);
    double v = 0;
    const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (tok.empty() || r.ec != std::errc() || r.ptr != tok.data() + tok.size())
      detail::fail_line(kReader, path, line,
                        "tag '" + t.name + "': expected " + std::to_string(n[1]) + " numbers, got " +
                            (tok.empty() ? std::string("fewer") : detail::quote(tok)));
    t.floats.push_back(v);
  }
  return t;
}

std::array<std::uint64_t, 3> key_of(const vec3& p) {
  std::array<std::uint64_t, 3> k{};
  for (int i = 0; i < 3; ++i) {
    const double x = p[i] == 0.0 ? 0.0 : p[i];
    std::memcpy(&k[static_cast<std::size_t>(i)], &x, sizeof x);
  }
  return k;
}

}  // namespace

SubdivCage load_cage(const std::string& path) {
  const MeshFormat format = mesh_format_from_path(path);
  if (format != MeshFormat::Obj) return SubdivCage::from_polygons(load_polygons(path));
  std::string data = detail::read_file(path, kReader);
  if (data.empty()) detail::io_fail(kReader, path, "", "the file is empty");
  // Take the tag lines out (as comments, so line numbers stay) and parse them.
  std::vector<Tag> tags;
  std::size_t line = 1;
  for (std::size_t pos = 0; pos < data.size(); ++line) {
    std::size_t end = data.find('\n', pos);
    if (end == std::string::npos) end = data.size();
    std::size_t s = pos;
    while (s < end && (data[s] == ' ' || data[s] == '\t')) ++s;
    if (s + 1 < end && data[s] == 't' && (data[s + 1] == ' ' || data[s + 1] == '\t')) {
      tags.push_back(parse_tag(std::string_view(data).substr(s + 1, end - s - 1), path, line));
      data[s] = '#';
    }
    pos = end + 1;
  }
  const PolygonMesh pm = detail::read_obj(path, data);
  SubdivCage cage = SubdivCage::from_polygons(pm);
  if (tags.empty()) return cage;
  // OBJ vertex i is pm.positions[i]; the cage vertex is the one welded there.
  std::map<std::array<std::uint64_t, 3>, index_t> id;
  for (std::size_t i = 0; i < cage.positions.size(); ++i) id.emplace(key_of(cage.positions[i]), static_cast<index_t>(i));
  auto vertex = [&](const Tag& t, long long v) {
    if (v < 0 || static_cast<std::size_t>(v) >= pm.positions.size())
      detail::fail_line(kReader, path, t.line,
                        "tag '" + t.name + "': vertex " + std::to_string(v) + " is out of range (" +
                            std::to_string(pm.positions.size()) + " vertices, 0-based)");
    return id.at(key_of(pm.positions[static_cast<std::size_t>(v)]));
  };
  for (const Tag& t : tags) {
    if (t.name == "crease") {
      const std::size_t n = t.ints.size();
      if (n < 2 || (t.floats.size() != 1 && t.floats.size() != n - 1))
        detail::fail_line(kReader, path, t.line,
                          "tag 'crease' needs at least 2 vertices and 1 or (vertices - 1) sharpness values (got " +
                              std::to_string(n) + " and " + std::to_string(t.floats.size()) + ")");
      for (std::size_t k = 0; k + 1 < n; ++k)
        cage.creases.push_back({vertex(t, t.ints[k]), vertex(t, t.ints[k + 1]),
                                t.floats.size() == 1 ? t.floats[0] : t.floats[k]});
    } else if (t.name == "corner") {
      const std::size_t n = t.ints.size();
      if (n < 1 || (t.floats.size() != 1 && t.floats.size() != n))
        detail::fail_line(kReader, path, t.line,
                          "tag 'corner' needs at least 1 vertex and 1 or (vertices) sharpness values (got " +
                              std::to_string(n) + " and " + std::to_string(t.floats.size()) + ")");
      for (std::size_t k = 0; k < n; ++k)
        cage.corners.push_back({vertex(t, t.ints[k]), t.floats.size() == 1 ? t.floats[0] : t.floats[k]});
    } else if (t.name == "hole") {
      for (const long long f : t.ints) {
        if (f < 0 || static_cast<std::size_t>(f) >= cage.face_sizes.size())
          detail::fail_line(kReader, path, t.line,
                            "tag 'hole': face " + std::to_string(f) + " is out of range (" +
                                std::to_string(cage.face_sizes.size()) + " faces, 0-based)");
        cage.holes.push_back(static_cast<index_t>(f));
      }
    } else {
      detail::fail_line(kReader, path, t.line,
                        "unknown tag " + detail::quote(t.name) + " (known: crease, corner, hole)");
    }
  }
  return cage;
}

}  // namespace geom
