// The scene loader: JSON document -> Scene objects, with every value checked
// and every error located (file:line:column: /json/pointer: what was expected).
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <tuple>
#include <unordered_set>
#include <sstream>

#include <fmt/format.h>

#include <geom/core/error.hpp>
#include <geom/implicit/noise.hpp>
#include <geom/procedural/lsystem.hpp>
#include <geom/procedural/particles.hpp>
#include <geom/procedural/terrain.hpp>
#include <geom/scene/scene.hpp>
#include <geom/subdiv/cage_io.hpp>

#include "scene_impl.hpp"

namespace geom {
namespace detail {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kDegree = 3.141592653589793 / 180.0;
constexpr int kMaxSceneArrayCount = 10000;
// Distinct expression nodes a scene may build (about 100 bytes each): a
// guard against documents that multiply copies (arrays of transformed
// definitions of arrays ...) until memory runs out.
constexpr std::size_t kMaxSmoothOperands = 1000;
constexpr std::size_t kMaxSkeletons = 10000;
constexpr std::size_t kMaxExpressionText = 100000;
constexpr std::size_t kMaxLSystemModules = 2'000'000;  // longest L-system word a scene may derive
constexpr double kMaxParticleBirths = 1e7;             // births over a scene's particle simulation

const std::vector<std::string>& primitive_kinds() {
  static const std::vector<std::string> k = {
      "sphere", "box",      "rounded_box", "cylinder", "cone",  "capsule",   "torus", "ellipsoid",
      "half_space", "quadric", "superellipsoid", "superquadric", "gyroid", "tpms", "blobby",
      "soft_sphere", "lsystem", "particles", "expression", "dag"};
  return k;
}
const std::vector<std::string>& operator_kinds() {
  static const std::vector<std::string> k = {"union",        "intersection",        "difference",
                                             "complement",   "smooth_union",        "smooth_intersection",
                                             "smooth_difference"};
  return k;
}
const std::vector<std::string>& transform_kinds() {
  static const std::vector<std::string> k = {"translate", "rotate", "scale",        "mirror",     "transform",
                                             "offset",    "shell",  "linear_array", "polar_array", "displace"};
  return k;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string describe(const json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  if (j.is_object()) return "an object " + s;
  if (j.is_array()) return "an array " + s;
  if (j.is_string()) return "a string " + s;
  return s;
}

// The loader's own (already located) errors, told apart from the library's.
struct SceneError : Error {
  using Error::Error;
};

class Loader {
 public:
  Loader(std::string_view text, const json& root, std::string source, fs::path base)
      : text_(text), root_(root), source_(std::move(source)), base_(std::move(base)), index_(text, source_) {}

  void load(Scene::Impl& out) {
    const json& r = root_;
    if (!r.is_object()) fail("", "expected a scene object {\"libgeom\": 1, \"objects\": [...]}, got " + describe(r));
    keys(r, "", "the scene", {"libgeom", "units", "description", "definitions", "objects"});
    const json& version = member(r, "", "libgeom");
    if (!version.is_number() || version.get<double>() != 1.0)
      fail("/libgeom", "expected the format version 1, got " + describe(version));
    if (const json* u = optional(r, "units")) {
      static const std::vector<std::string> kUnits = {"mm", "cm", "m", "um", "in", "ft", "unitless"};
      const std::string units = string(*u, "/units");
      if (!contains(kUnits, units)) fail("/units", "expected one of " + join(kUnits) + ", got " + describe(*u));
      out.units = units;
    }
    if (const json* d = optional(r, "description")) (void)string(*d, "/description");
    if (const json* defs = optional(r, "definitions")) {
      if (!defs->is_object()) fail("/definitions", "expected an object of named solid nodes, got " + describe(*defs));
      definitions_ = defs;
    }
    const json& objects = member(r, "", "objects");
    if (!objects.is_array() || objects.empty())
      fail("/objects", "expected a non-empty array of objects, got " + describe(objects));
    std::set<std::string> names;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const std::string p = "/objects/" + std::to_string(i);
      SceneObject o = object(objects[i], p);
      if (!names.insert(o.name).second) fail(p + "/name", fmt::format("duplicate object name \"{}\"", o.name));
      out.objects.push_back(std::move(o));
    }
    // Solids defined but not used are still checked (a typo in one must not hide).
    if (definitions_)
      for (auto it = definitions_->begin(); it != definitions_->end(); ++it) (void)reference(it.key(), "/definitions");
    out.cage_pointers = cage_pointers_;
    out.cage_paths = cage_paths_;
  }

 private:
  // --- errors -----------------------------------------------------------------
  [[nodiscard]] std::string where(std::size_t offset, const std::string& pointer) const {
    const TextPosition pos = position_of(text_, offset);
    return fmt::format("{}:{}:{}: {}", source_, pos.line, pos.column, pointer.empty() ? "/" : pointer);
  }
  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw SceneError(ErrorCode::InvalidArgument, where(index_.value_offset(pointer), pointer) + ": " + message);
  }
  [[noreturn]] void fail_key(const std::string& pointer, const std::string& message) const {
    throw SceneError(ErrorCode::InvalidArgument, where(index_.key_offset(pointer), pointer) + ": " + message);
  }
  // Re-throw a library error (e.g. a primitive's own check) at a node.
  template <class F>
  auto located(const std::string& pointer, F&& f) const -> decltype(f()) {
    try {
      return f();
    } catch (const SceneError&) {
      throw;
    } catch (const Error& e) {
      if (e.code() == ErrorCode::Internal) throw;
      throw Error(e.code(), where(index_.value_offset(pointer), pointer) + ": " + e.what());
    }
  }

  // --- values -------------------------------------------------------------------
  void keys(const json& j, const std::string& p, const std::string& what,
            const std::vector<std::string>& allowed) const {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (!contains(allowed, it.key()))
        fail_key(p + "/" + pointer_token(it.key()),
                 fmt::format("unknown key \"{}\" in {} (expected {})", it.key(), what, join(allowed)));
  }
  const json& member(const json& j, const std::string& p, const std::string& key) const {
    const auto it = j.find(key);
    if (it == j.end()) fail(p, fmt::format("missing key \"{}\"", key));
    return *it;
  }
  static const json* optional(const json& j, const std::string& key) {
    const auto it = j.find(key);
    return it == j.end() ? nullptr : &*it;
  }
  const json& object_at(const json& j, const std::string& p, const std::string& what) const {
    if (!j.is_object()) fail(p, fmt::format("expected {} (an object), got {}", what, describe(j)));
    return j;
  }
  double number(const json& j, const std::string& p) const {
    if (!j.is_number() || !std::isfinite(j.get<double>())) fail(p, "expected a number, got " + describe(j));
    return j.get<double>();
  }
  double positive(const json& j, const std::string& p) const {
    if (!j.is_number() || !(j.get<double>() > 0.0) || !std::isfinite(j.get<double>()))
      fail(p, "expected a positive number, got " + describe(j));
    return j.get<double>();
  }
  double non_negative(const json& j, const std::string& p) const {
    if (!j.is_number() || !(j.get<double>() >= 0.0) || !std::isfinite(j.get<double>()))
      fail(p, "expected a number >= 0, got " + describe(j));
    return j.get<double>();
  }
  int integer(const json& j, const std::string& p, int lo, int hi) const {
    if (!j.is_number() || !std::isfinite(j.get<double>()) || j.get<double>() != std::floor(j.get<double>()) ||
        j.get<double>() < lo || j.get<double>() > hi)
      fail(p, fmt::format("expected an integer in [{}, {}], got {}", lo, hi, describe(j)));
    return static_cast<int>(j.get<double>());
  }
  bool boolean(const json& j, const std::string& p) const {
    if (!j.is_boolean()) fail(p, "expected true or false, got " + describe(j));
    return j.get<bool>();
  }
  std::string string(const json& j, const std::string& p) const {
    if (!j.is_string()) fail(p, "expected a string, got " + describe(j));
    return j.get<std::string>();
  }
  std::string choice(const json& j, const std::string& p, const std::vector<std::string>& options) const {
    if (!j.is_string() || !contains(options, j.get<std::string>()))
      fail(p, fmt::format("expected one of {}, got {}", join(options), describe(j)));
    return j.get<std::string>();
  }
  vec3 vector3(const json& j, const std::string& p, bool positive_entries = false) const {
    if (!j.is_array() || j.size() != 3)
      fail(p, fmt::format("expected an array of 3 {}numbers, got {}", positive_entries ? "positive " : "",
                          describe(j)));
    vec3 v;
    for (int k = 0; k < 3; ++k) {
      const std::string pk = p + "/" + std::to_string(k);
      v[k] = positive_entries ? positive(j[static_cast<std::size_t>(k)], pk)
                              : number(j[static_cast<std::size_t>(k)], pk);
    }
    return v;
  }
  vec3 direction(const json& j, const std::string& p) const {
    const vec3 v = vector3(j, p);
    if (glm::length(v) == 0.0) fail(p, "expected a non-zero vector, got [0, 0, 0]");
    return v;
  }
  Box3 box6(const json& j, const std::string& p) const {
    if (!j.is_array() || j.size() != 6)
      fail(p, "expected [x0, y0, z0, x1, y1, z1] (6 numbers), got " + describe(j));
    double v[6];
    for (std::size_t k = 0; k < 6; ++k) v[k] = number(j[k], p + "/" + std::to_string(k));
    for (int k = 0; k < 3; ++k)
      if (!(v[k] < v[k + 3]))
        fail(p, fmt::format("expected min < max on every axis, got {} >= {} on axis {}", v[k], v[k + 3],
                            "xyz"[k]));
    return {vec3(v[0], v[1], v[2]), vec3(v[3], v[4], v[5])};
  }
  const json& array_at(const json& j, const std::string& p, std::size_t min_size, const std::string& what) const {
    if (!j.is_array() || j.size() < min_size)
      fail(p, fmt::format("expected an array of at least {} {}, got {}", min_size, what, describe(j)));
    if (j.size() > static_cast<std::size_t>(1) << 24) fail(p, "array too long");
    return j;
  }

  // --- solids -------------------------------------------------------------------
  Solid reference(const std::string& name, const std::string& p) {
    if (const auto it = done_.find(name); it != done_.end()) return it->second;
    if (!definitions_ || !definitions_->contains(name)) {
      std::vector<std::string> known;
      if (definitions_)
        for (auto it = definitions_->begin(); it != definitions_->end(); ++it) known.push_back(it.key());
      fail(p, fmt::format("unknown definition \"{}\" ({})", name,
                          known.empty() ? "the scene has no definitions" : "known: " + join(known)));
    }
    if (const auto it = std::find(stack_.begin(), stack_.end(), name); it != stack_.end()) {
      std::string cycle;
      for (auto k = it; k != stack_.end(); ++k) cycle += *k + " -> ";
      fail(p, fmt::format("cyclic reference: {}{}", cycle, name));
    }
    stack_.push_back(name);
    Solid s = solid((*definitions_)[name], "/definitions/" + pointer_token(name));
    stack_.pop_back();
    done_.emplace(name, s);
    return s;
  }

  Solid solid(const json& j, const std::string& p) {
    Solid s = solid_node(j, p);
    count_nodes(s.field(), p);
    return s;
  }

  // Adds the nodes of `e` not seen before to the scene's total (linear
  // overall: every node is visited once).
  void count_nodes(const Expr& e, const std::string& p) {
    std::vector<Expr> stack{e};
    while (!stack.empty()) {
      const Expr n = stack.back();
      stack.pop_back();
      if (!seen_.insert(n.id()).second) continue;
      keep_.push_back(n);  // keeps the ids unique while loading
      if (seen_.size() > kMaxExprNodes)
        fail(p, fmt::format("the scene's solids need more than {} expression nodes (too large: arrays of arrays "
                            "or many transformed copies?)",
                            kMaxExprNodes));
      for (int k = 0; k < arity(n.op()); ++k) stack.push_back(n.operand(k));
    }
  }

  // Refuse an array whose copies would exceed the node budget before building it.
  void check_copies(const Solid& s, int count, const std::string& p) const {
    const double nodes = static_cast<double>(s.field().node_count()) * count;
    if (nodes + static_cast<double>(seen_.size()) > static_cast<double>(kMaxExprNodes))
      fail(p, fmt::format("{} copies of a solid of {} expression nodes exceed the scene's limit of {} nodes", count,
                          s.field().node_count(), kMaxExprNodes));
  }

  Solid solid_node(const json& j, const std::string& p) {
    if (++depth_ > JsonIndex::kMaxJsonDepth) fail(p, "solid nodes nested too deeply");
    struct Guard {
      int& d;
      ~Guard() { --d; }
    } guard{depth_};
    if (!j.is_object())
      fail(p, "expected a solid node (an object such as {\"sphere\": {\"radius\": 1}}), got " + describe(j));
    std::string kind;
    for (auto it = j.begin(); it != j.end(); ++it) {
      const std::string& k = it.key();
      if (contains(primitive_kinds(), k) || contains(operator_kinds(), k) || contains(transform_kinds(), k) ||
          k == "ref") {
        if (!kind.empty())
          fail_key(p + "/" + pointer_token(k),
                   fmt::format("a solid node has exactly one kind, got both \"{}\" and \"{}\"", kind, k));
        kind = k;
      }
    }
    if (kind.empty()) {
      std::vector<std::string> got;
      for (auto it = j.begin(); it != j.end(); ++it) got.push_back("\"" + it.key() + "\"");
      const std::string first = j.empty() ? p : p + "/" + pointer_token(j.begin().key());
      fail_key(first, fmt::format("unknown node {}: expected one of {}, {}, {}, ref",
                                  got.empty() ? "{}" : join(got), join(primitive_kinds()), join(operator_kinds()),
                                  join(transform_kinds())));
    }
    const std::string pk = p + "/" + pointer_token(kind);
    const json& v = j[kind];
    if (contains(transform_kinds(), kind)) {
      keys(j, p, "a " + kind + " node", {kind, "solid"});
      const Solid s = solid(member(j, p, "solid"), p + "/solid");
      return located(pk, [&] { return transform(kind, v, pk, s); });
    }
    if (kind == "smooth_union" || kind == "smooth_intersection" || kind == "smooth_difference")
      keys(j, p, "a " + kind + " node", {kind, "radius"});
    else
      keys(j, p, "a " + kind + " node", {kind});
    if (kind == "ref") return reference(string(v, pk), pk);
    if (contains(operator_kinds(), kind)) return boolean_op(kind, j, v, p, pk);
    if (kind == "expression") return expression(v, pk);  // locates its own errors
    return located(pk, [&] { return primitive(kind, v, pk); });
  }

  std::vector<Solid> operands(const json& v, const std::string& pk, std::size_t min_count) {
    array_at(v, pk, min_count, "solid nodes");
    std::vector<Solid> out;
    for (std::size_t i = 0; i < v.size(); ++i) out.push_back(solid(v[i], pk + "/" + std::to_string(i)));
    return out;
  }

  Solid boolean_op(const std::string& kind, const json& j, const json& v, const std::string& p,
                   const std::string& pk) {
    if (kind == "complement") return complement(solid(v, pk));
    if (kind == "union") return unite(std::span<const Solid>(operands(v, pk, 1)));
    if (kind == "intersection") return intersect(std::span<const Solid>(operands(v, pk, 1)));
    if (kind == "difference") {
      const std::vector<Solid> s = operands(v, pk, 2);
      const Solid rest = unite(std::span<const Solid>(s.data() + 1, s.size() - 1));
      return difference(s[0], rest);
    }
    const double r = positive(member(j, p, "radius"), p + "/radius");
    if (v.is_array() && v.size() > kMaxSmoothOperands)
      fail(pk, fmt::format("at most {} operands in a blend, got {}", kMaxSmoothOperands, v.size()));
    const std::vector<Solid> s = operands(v, pk, 2);
    Solid acc = s[0];
    for (std::size_t i = 1; i < s.size(); ++i) {
      if (kind == "smooth_union")
        acc = smooth_union(acc, s[i], r);
      else if (kind == "smooth_intersection")
        acc = smooth_intersection(acc, s[i], r);
      else
        acc = smooth_difference(acc, s[i], r);
    }
    return acc;
  }

  Solid transform(const std::string& kind, const json& v, const std::string& pk, const Solid& s) {
    if (kind == "translate") return s.translate(vector3(v, pk));
    if (kind == "scale") {
      if (v.is_array()) return s.scale(vector3(v, pk, true));
      return s.scale(positive(v, pk));
    }
    if (kind == "offset") return s.offset(number(v, pk));
    if (kind == "displace") return displacement(v, pk, s);
    if (kind == "shell") return s.shell(positive(v, pk));
    object_at(v, pk, "the " + kind + " parameters");
    if (kind == "rotate") {
      if (v.contains("euler")) {
        keys(v, pk, "rotate", {"euler"});
        return s.rotate_euler(vector3(v["euler"], pk + "/euler") * kDegree);
      }
      if (v.contains("quaternion")) {
        keys(v, pk, "rotate", {"quaternion"});
        const json& q = v["quaternion"];
        if (!q.is_array() || q.size() != 4)
          fail(pk + "/quaternion", "expected [w, x, y, z] (4 numbers), got " + describe(q));
        vec4 w;
        for (int k = 0; k < 4; ++k)
          w[k] = number(q[static_cast<std::size_t>(k)], pk + "/quaternion/" + std::to_string(k));
        if (w == vec4(0.0)) fail(pk + "/quaternion", "expected a non-zero quaternion, got [0, 0, 0, 0]");
        return s.rotate(w);
      }
      keys(v, pk, "rotate (axis and angle in degrees, or euler, or quaternion)", {"axis", "angle"});
      return s.rotate(direction(member(v, pk, "axis"), pk + "/axis"),
                      number(member(v, pk, "angle"), pk + "/angle") * kDegree);
    }
    if (kind == "mirror") {
      keys(v, pk, "mirror", {"normal", "d"});
      const json* d = optional(v, "d");
      return s.mirror(direction(member(v, pk, "normal"), pk + "/normal"), d ? number(*d, pk + "/d") : 0.0);
    }
    if (kind == "transform") {
      keys(v, pk, "transform", {"matrix"});
      const json& m = member(v, pk, "matrix");
      const std::string pm = pk + "/matrix";
      if (!m.is_array() || (m.size() != 3 && m.size() != 4))
        fail(pm, "expected 3 or 4 rows of 4 numbers (row-major affine matrix), got " + describe(m));
      mat4 a(1.0);
      for (std::size_t r = 0; r < m.size(); ++r) {
        const std::string pr = pm + "/" + std::to_string(r);
        if (!m[r].is_array() || m[r].size() != 4) fail(pr, "expected a row of 4 numbers, got " + describe(m[r]));
        for (std::size_t c = 0; c < 4; ++c)
          a[static_cast<int>(c)][static_cast<int>(r)] = number(m[r][c], pr + "/" + std::to_string(c));
      }
      return s.transform(a);
    }
    if (kind == "linear_array") {
      keys(v, pk, "linear_array", {"count", "step"});
      const int count = integer(member(v, pk, "count"), pk + "/count", 1, kMaxSceneArrayCount);
      check_copies(s, count, pk + "/count");
      return linear_array(s, count, vector3(member(v, pk, "step"), pk + "/step"));
    }
    // polar_array
    keys(v, pk, "polar_array", {"count", "axis", "angle"});
    const json* axis = optional(v, "axis");
    const json* angle = optional(v, "angle");
    const int count = integer(member(v, pk, "count"), pk + "/count", 1, kMaxSceneArrayCount);
    check_copies(s, count, pk + "/count");
    return polar_array(s, count,
                       axis ? direction(*axis, pk + "/axis") : vec3(0, 0, 1),
                       angle ? number(*angle, pk + "/angle") * kDegree : 2.0 * 3.141592653589793);
  }

  // Hypertexture: {"displace": "expression"} or {"displace": {"expression": ...}}
  // or {"displace": {"amplitude": a, "frequency": f, "octaves": n, "noise":
  // "turbulence" | "fbm" | "noise", "kind": "gradient" | "value", "seed": s,
  // "lacunarity": l, "gain": g}}: the field plus a · N(f p).
  Solid displacement(const json& v, const std::string& pk, const Solid& s) {
    if (v.is_string()) return displace(s, expression(v, pk).field());
    object_at(v, pk, "the displace parameters (an expression string or {\"amplitude\": ..., ...})");
    if (v.contains("expression")) {
      keys(v, pk, "displace (by an expression)", {"expression"});
      return displace(s, expression(v["expression"], pk + "/expression").field());
    }
    keys(v, pk, "displace", {"amplitude", "frequency", "octaves", "noise", "kind", "seed", "lacunarity", "gain"});
    const double a = number(member(v, pk, "amplitude"), pk + "/amplitude");
    const json* f = optional(v, "frequency");
    const double freq = f ? positive(*f, pk + "/frequency") : 1.0;
    const json* o = optional(v, "octaves");
    const int octaves = o ? integer(*o, pk + "/octaves", 1, 30) : 4;
    const json* n = optional(v, "noise");
    const std::string which = n ? choice(*n, pk + "/noise", {"turbulence", "fbm", "noise"}) : "turbulence";
    const json* k = optional(v, "kind");
    const NoiseKind nk =
        k && choice(*k, pk + "/kind", {"gradient", "value"}) == "value" ? NoiseKind::Value : NoiseKind::Gradient;
    const json* sd = optional(v, "seed");
    const auto seed = static_cast<std::uint32_t>(sd ? integer(*sd, pk + "/seed", 0, 2147483647) : 0);
    const json* l = optional(v, "lacunarity");
    const json* g = optional(v, "gain");
    if ((l || g) && which != "fbm")
      fail(pk + (l ? "/lacunarity" : "/gain"), "lacunarity and gain apply to \"noise\": \"fbm\" only");
    const double lac = l ? number(*l, pk + "/lacunarity") : 2.0;
    const double gain = g ? number(*g, pk + "/gain") : 0.5;
    if (!(lac >= 1.0)) fail(pk + "/lacunarity", fmt::format("expected a number >= 1, got {}", lac));
    if (!(gain > 0.0 && gain < 1.0)) fail(pk + "/gain", fmt::format("expected a number in (0, 1), got {}", gain));
    const Expr px = geom::x() * freq, py = geom::y() * freq, pz = geom::z() * freq;
    const Expr d = which == "turbulence" ? turbulence(px, py, pz, octaves, nk, seed)
                   : which == "fbm"      ? fbm(px, py, pz, octaves, lac, gain, nk, seed)
                                         : noise(px, py, pz, nk, seed);
    return displace(s, Expr(a) * d);
  }

  // --- procedural nodes ---------------------------------------------------------
  double opt_number(const json& v, const std::string& pk, const char* key, double fallback) const {
    const json* e = optional(v, key);
    return e ? number(*e, pk + "/" + key) : fallback;
  }
  double opt_non_negative(const json& v, const std::string& pk, const char* key, double fallback) const {
    const json* e = optional(v, key);
    return e ? non_negative(*e, pk + "/" + key) : fallback;
  }
  vec3 opt_vector(const json& v, const std::string& pk, const char* key, const vec3& fallback) const {
    const json* e = optional(v, key);
    return e ? vector3(*e, pk + "/" + key) : fallback;
  }
  std::uint32_t seed_of(const json& v, const std::string& pk) const {
    const json* s = optional(v, "seed");
    return s ? static_cast<std::uint32_t>(integer(*s, pk + "/seed", 0, 2147483647)) : 0u;
  }

  // {"lsystem": {"axiom": ..., "rules": [...], "steps": n, "seed", "ignore",
  // "constants": {...}, "turtle": {...}, "min_radius": r}}: the blobby solid
  // of the turtle's segments (branch_solid).
  Solid lsystem(const json& v, const std::string& pk) {
    object_at(v, pk, "the lsystem parameters");
    keys(v, pk, "lsystem", {"axiom", "rules", "steps", "seed", "ignore", "constants", "turtle", "min_radius"});
    const std::string axiom = string(member(v, pk, "axiom"), pk + "/axiom");
    const std::string pr = pk + "/rules";
    const json& rs = array_at(member(v, pk, "rules"), pr, 0, "rules");
    std::vector<LRule> rules;
    for (std::size_t i = 0; i < rs.size(); ++i) {
      const std::string pi = pr + "/" + std::to_string(i);
      if (rs[i].is_string()) {
        rules.emplace_back(rs[i].get<std::string>());
      } else {
        object_at(rs[i], pi, "a rule (a string, or {\"rule\": ..., \"probability\": p})");
        keys(rs[i], pi, "a rule", {"rule", "probability"});
        const std::string text = string(member(rs[i], pi, "rule"), pi + "/rule");
        const json* pp = optional(rs[i], "probability");
        if (pp) rules.emplace_back(text, non_negative(*pp, pi + "/probability"));
        else rules.emplace_back(text);
      }
    }
    LSystemOptions lo;
    lo.seed = seed_of(v, pk);
    lo.max_length = kMaxLSystemModules;  // loading a scene stays quick
    if (const json* ig = optional(v, "ignore")) lo.ignore = string(*ig, pk + "/ignore");
    if (const json* c = optional(v, "constants")) {
      object_at(*c, pk + "/constants", "named constants");
      for (auto it = c->begin(); it != c->end(); ++it)
        lo.constants[it.key()] = number(it.value(), pk + "/constants/" + pointer_token(it.key()));
    }
    const int steps = integer(member(v, pk, "steps"), pk + "/steps", 0, 64);
    TurtleSettings ts;
    if (const json* t = optional(v, "turtle")) {
      const std::string pt = pk + "/turtle";
      object_at(*t, pt, "turtle settings");
      keys(*t, pt, "turtle", {"angle", "step", "width", "width_factor", "taper", "position", "heading", "up",
                              "tropism", "elasticity"});
      ts.angle = opt_number(*t, pt, "angle", ts.angle);
      ts.step = opt_number(*t, pt, "step", ts.step);
      ts.width = opt_non_negative(*t, pt, "width", ts.width);
      ts.width_factor = opt_number(*t, pt, "width_factor", ts.width_factor);
      if (const json* tp = optional(*t, "taper")) ts.taper = boolean(*tp, pt + "/taper");
      ts.position = opt_vector(*t, pt, "position", ts.position);
      ts.heading = opt_vector(*t, pt, "heading", ts.heading);
      ts.up = opt_vector(*t, pt, "up", ts.up);
      ts.tropism = opt_vector(*t, pt, "tropism", ts.tropism);
      ts.elasticity = opt_number(*t, pt, "elasticity", ts.elasticity);
    }
    BranchSolidSettings bs;
    bs.min_radius = opt_non_negative(v, pk, "min_radius", 0.0);
    const LSystem sys = LSystem(axiom, rules, lo).derive(steps);
    const auto segments = interpret(sys.word(), ts);
    return branch_solid(segments, bs);
  }

  // {"mean": m, "variance": v} or a plain number (variance 0).
  std::pair<double, double> mean_variance(const json& v, const std::string& pk, const char* key, double mean) const {
    const json* e = optional(v, key);
    if (!e) return {mean, 0.0};
    const std::string p = pk + "/" + key;
    if (e->is_number()) return {number(*e, p), 0.0};
    object_at(*e, p, "a number or {\"mean\": ..., \"variance\": ...}");
    keys(*e, p, key, {"mean", "variance"});
    return {number(member(*e, p, "mean"), p + "/mean"), opt_non_negative(*e, p, "variance", 0.0)};
  }

  // {"particles": {"emitter": {...}, "births": ..., ..., "steps": n, "dt": t,
  // "influence": k, "iso": i}}: the metaballs of the live particles after
  // `steps` steps of `dt`.
  Solid particles(const json& v, const std::string& pk) {
    object_at(v, pk, "the particles parameters");
    keys(v, pk, "particles",
         {"emitter", "births", "direction", "direction_variance", "speed", "size", "size_growth", "lifetime",
          "gravity", "accelerations", "drag", "max_distance", "max_particles", "seed", "steps", "dt", "influence",
          "iso"});
    ParticleSettings s;
    if (const json* e = optional(v, "emitter")) {
      const std::string pe = pk + "/emitter";
      object_at(*e, pe, "the emitter");
      keys(*e, pe, "emitter", {"shape", "position", "radius", "half_extents", "normal"});
      const json* sh = optional(*e, "shape");
      const std::string shape = sh ? choice(*sh, pe + "/shape", {"point", "sphere", "box", "disc"}) : "point";
      s.emitter.shape = shape == "point"    ? EmitterShape::Point
                        : shape == "sphere" ? EmitterShape::Sphere
                        : shape == "box"    ? EmitterShape::Box
                                            : EmitterShape::Disc;
      s.emitter.position = opt_vector(*e, pe, "position", vec3(0.0));
      s.emitter.radius = opt_non_negative(*e, pe, "radius", 0.0);
      s.emitter.half_extents = opt_vector(*e, pe, "half_extents", vec3(0.0));
      s.emitter.normal = opt_vector(*e, pe, "normal", vec3(0, 0, 1));
    }
    std::tie(s.births_mean, s.births_variance) = mean_variance(v, pk, "births", s.births_mean);
    s.direction = opt_vector(v, pk, "direction", s.direction);
    s.direction_variance = opt_non_negative(v, pk, "direction_variance", 0.0);
    std::tie(s.speed_mean, s.speed_variance) = mean_variance(v, pk, "speed", s.speed_mean);
    std::tie(s.size_mean, s.size_variance) = mean_variance(v, pk, "size", s.size_mean);
    s.size_growth = opt_number(v, pk, "size_growth", 0.0);
    std::tie(s.lifetime_mean, s.lifetime_variance) = mean_variance(v, pk, "lifetime", s.lifetime_mean);
    s.gravity = opt_vector(v, pk, "gravity", vec3(0.0));
    if (const json* a = optional(v, "accelerations")) {
      const std::string pa = pk + "/accelerations";
      array_at(*a, pa, 0, "accelerations");
      for (std::size_t i = 0; i < a->size(); ++i) s.accelerations.push_back(vector3((*a)[i], pa + "/" + std::to_string(i)));
    }
    s.drag = opt_non_negative(v, pk, "drag", 0.0);
    if (const json* d = optional(v, "max_distance")) s.max_distance = positive(*d, pk + "/max_distance");
    if (const json* m = optional(v, "max_particles"))
      s.max_particles = static_cast<std::size_t>(integer(*m, pk + "/max_particles", 1, 1 << 20));
    s.seed = seed_of(v, pk);
    const int steps = integer(member(v, pk, "steps"), pk + "/steps", 1, 100000);
    const double dt = positive(member(v, pk, "dt"), pk + "/dt");
    if ((s.births_mean + s.births_variance) * steps > kMaxParticleBirths)
      fail(pk + "/births", fmt::format("at most {} births over the whole simulation (steps * (mean + variance)), got {}",
                                       kMaxParticleBirths, (s.births_mean + s.births_variance) * steps));
    const double influence = optional(v, "influence") ? positive(v["influence"], pk + "/influence") : 2.0;
    const double iso = opt_number(v, pk, "iso", 0.5);
    ParticleSystem sys(s);
    sys.step(dt, steps);
    if (sys.size() == 0)
      fail(pk, fmt::format("no particle is alive after {} steps of {} (births, lifetime or max_distance too small)",
                           steps, dt));
    return sys.solid(influence, iso);
  }

  // {"terrain": {"method": "midpoint" | "fbm", ..., "slab": {"base": z} |
  // {"thickness": t}}}: a terrain mesh object.
  SceneTerrain terrain(const json& v, const std::string& pk) {
    object_at(v, pk, "the terrain parameters");
    SceneTerrain t;
    const json* m = optional(v, "method");
    const std::string method = m ? choice(*m, pk + "/method", {"midpoint", "fbm"}) : "midpoint";
    if (method == "midpoint") {
      keys(v, pk, "terrain (midpoint)",
           {"method", "shape", "size", "levels", "roughness", "amplitude", "displacement", "seed", "slab"});
      t.method = SceneTerrain::Method::Midpoint;
      auto& o = t.midpoint;
      if (const json* s = optional(v, "shape"))
        o.shape = choice(*s, pk + "/shape", {"square", "triangle"}) == "square" ? TerrainShape::Square
                                                                                : TerrainShape::Triangle;
      if (const json* s = optional(v, "size")) o.size = positive(*s, pk + "/size");
      if (const json* l = optional(v, "levels")) o.levels = integer(*l, pk + "/levels", 0, 11);  // 2·4^11 triangles
      if (const json* r = optional(v, "roughness")) {
        o.roughness = number(*r, pk + "/roughness");
        if (!(o.roughness > 0.0 && o.roughness <= 1.0))
          fail(pk + "/roughness", fmt::format("expected a number in (0, 1], got {}", o.roughness));
      }
      o.amplitude = opt_non_negative(v, pk, "amplitude", o.amplitude);
      if (const json* d = optional(v, "displacement"))
        o.displacement = choice(*d, pk + "/displacement", {"gaussian", "uniform"}) == "gaussian"
                             ? Displacement::Gaussian
                             : Displacement::Uniform;
      o.seed = seed_of(v, pk);
    } else {
      keys(v, pk, "terrain (fbm)",
           {"method", "size", "resolution", "amplitude", "frequency", "octaves", "lacunarity", "gain", "kind", "seed",
            "offset", "slab"});
      t.method = SceneTerrain::Method::Fbm;
      auto& o = t.fbm;
      if (const json* s = optional(v, "size")) o.size = positive(*s, pk + "/size");
      if (const json* r = optional(v, "resolution")) o.resolution = integer(*r, pk + "/resolution", 1, 2896);  // 2r² <= 2^24
      o.amplitude = opt_non_negative(v, pk, "amplitude", o.amplitude);
      if (const json* f = optional(v, "frequency")) o.frequency = positive(*f, pk + "/frequency");
      if (const json* oc = optional(v, "octaves")) o.octaves = integer(*oc, pk + "/octaves", 1, 30);
      o.lacunarity = opt_number(v, pk, "lacunarity", o.lacunarity);
      if (!(o.lacunarity >= 1.0)) fail(pk + "/lacunarity", fmt::format("expected a number >= 1, got {}", o.lacunarity));
      o.gain = opt_number(v, pk, "gain", o.gain);
      if (!(o.gain > 0.0 && o.gain < 1.0)) fail(pk + "/gain", fmt::format("expected a number in (0, 1), got {}", o.gain));
      if (const json* k = optional(v, "kind"))
        o.kind = choice(*k, pk + "/kind", {"gradient", "value"}) == "value" ? NoiseKind::Value : NoiseKind::Gradient;
      o.seed = seed_of(v, pk);
      o.offset = opt_vector(v, pk, "offset", vec3(0.0));
    }
    if (const json* s = optional(v, "slab")) {
      const std::string ps = pk + "/slab";
      object_at(*s, ps, "slab settings {\"base\": z} or {\"thickness\": t}");
      keys(*s, ps, "slab", {"base", "thickness"});
      if (s->contains("base") == s->contains("thickness")) fail(ps, "give either base or thickness");
      if (const json* b = optional(*s, "base")) t.slab_base = number(*b, ps + "/base");
      if (const json* th = optional(*s, "thickness")) t.slab_thickness = positive(*th, ps + "/thickness");
    }
    return t;
  }

  Solid primitive(const std::string& kind, const json& v, const std::string& pk) {
    if (kind == "expression") return expression(v, pk);
    if (kind == "dag") return dag(v, pk);
    object_at(v, pk, "the " + kind + " parameters");
    auto opt_vec = [&](const char* key, vec3 fallback) {
      const json* e = optional(v, key);
      return e ? vector3(*e, pk + "/" + key) : fallback;
    };
    auto opt_num = [&](const char* key, double fallback) {
      const json* e = optional(v, key);
      return e ? number(*e, pk + "/" + key) : fallback;
    };
    auto req_pos = [&](const char* key) { return positive(member(v, pk, key), pk + "/" + key); };
    auto req_vec = [&](const char* key, bool pos) { return vector3(member(v, pk, key), pk + "/" + key, pos); };
    if (kind == "lsystem") return lsystem(v, pk);
    if (kind == "particles") return particles(v, pk);
    if (kind == "soft_sphere") {
      keys(v, pk, "soft_sphere", {"center", "inner", "outer", "level"});
      const vec3 c = opt_vec("center", vec3(0.0));
      const double inner = opt_num("inner", 0.0);
      if (!(inner >= 0.0)) fail(pk + "/inner", fmt::format("expected a number >= 0, got {}", inner));
      const double outer = req_pos("outer");
      if (!(outer > inner))
        fail(pk + "/outer", fmt::format("expected an outer radius larger than inner ({}), got {}", inner, outer));
      const double level = opt_num("level", 0.5);
      if (!(level > 0.0 && level < 1.0)) fail(pk + "/level", fmt::format("expected a level in (0, 1), got {}", level));
      return threshold(soft_sphere_density(c, inner, outer), level, Box3(c - vec3(outer), c + vec3(outer)));
    }
    if (kind == "sphere") {
      keys(v, pk, "sphere", {"radius", "center"});
      return sphere(req_pos("radius"), opt_vec("center", vec3(0.0)));
    }
    if (kind == "box") {
      keys(v, pk, "box", {"size", "center"});
      return box(req_vec("size", true), opt_vec("center", vec3(0.0)));
    }
    if (kind == "rounded_box") {
      keys(v, pk, "rounded_box", {"size", "radius", "center"});
      const vec3 size = req_vec("size", true);
      const double r = req_pos("radius");
      const double half = 0.5 * std::min({size.x, size.y, size.z});
      if (r > half)
        fail(pk + "/radius", fmt::format("expected a radius <= half the smallest size ({}), got {}", half, r));
      return rounded_box(size, r).translate(opt_vec("center", vec3(0.0)));
    }
    if (kind == "cylinder") {
      keys(v, pk, "cylinder", {"radius", "height", "center"});
      const double r = req_pos("radius");
      const vec3 c = opt_vec("center", vec3(0.0));
      const json* h = optional(v, "height");
      return (h ? cylinder(r, positive(*h, pk + "/height")) : cylinder(r)).translate(c);
    }
    if (kind == "cone") {
      keys(v, pk, "cone", {"radius", "height", "half_angle", "center"});
      const vec3 c = opt_vec("center", vec3(0.0));
      if (v.contains("half_angle")) {
        if (v.contains("radius") || v.contains("height"))
          fail(pk, "give either half_angle (an infinite double cone) or radius and height, not both");
        const double a = number(v["half_angle"], pk + "/half_angle");
        if (!(a > 0.0 && a < 90.0))
          fail(pk + "/half_angle", fmt::format("expected an angle in (0, 90) degrees, got {}", describe(v["half_angle"])));
        return cone(a * kDegree).translate(c);
      }
      return cone(req_pos("radius"), req_pos("height")).translate(c);
    }
    if (kind == "capsule") {
      keys(v, pk, "capsule", {"a", "b", "radius"});
      return capsule(req_vec("a", false), req_vec("b", false), req_pos("radius"));
    }
    if (kind == "torus") {
      keys(v, pk, "torus", {"major_radius", "minor_radius", "center"});
      const double big = req_pos("major_radius"), small = req_pos("minor_radius");
      if (!(small < big))
        fail(pk + "/minor_radius",
             fmt::format("expected minor_radius < major_radius ({}), got {}", big, describe(v["minor_radius"])));
      return torus(big, small).translate(opt_vec("center", vec3(0.0)));
    }
    if (kind == "ellipsoid") {
      keys(v, pk, "ellipsoid", {"radii", "center", "distance"});
      const vec3 r = req_vec("radii", true);
      const json* d = optional(v, "distance");
      const bool dist = d ? boolean(*d, pk + "/distance") : false;
      return (dist ? ellipsoid_distance(r) : ellipsoid(r)).translate(opt_vec("center", vec3(0.0)));
    }
    if (kind == "half_space") {
      keys(v, pk, "half_space", {"normal", "d"});
      return half_space(direction(member(v, pk, "normal"), pk + "/normal"), opt_num("d", 0.0));
    }
    if (kind == "quadric") {
      keys(v, pk, "quadric", {"matrix", "b", "d"});
      const json& m = member(v, pk, "matrix");
      const std::string pm = pk + "/matrix";
      if (!m.is_array() || m.size() != 3) fail(pm, "expected 3 rows of 3 numbers, got " + describe(m));
      mat3 a(0.0);
      for (std::size_t r = 0; r < 3; ++r) {
        const vec3 row = vector3(m[r], pm + "/" + std::to_string(r));
        for (int c = 0; c < 3; ++c) a[c][static_cast<int>(r)] = row[c];
      }
      return quadric(a, opt_vec("b", vec3(0.0)), opt_num("d", 0.0));
    }
    if (kind == "superellipsoid") {
      keys(v, pk, "superellipsoid", {"radii", "exponent", "r", "center"});
      const json* r = optional(v, "r");
      return superellipsoid(req_vec("radii", true), req_pos("exponent"), r ? positive(*r, pk + "/r") : 1.0)
          .translate(opt_vec("center", vec3(0.0)));
    }
    if (kind == "superquadric") {
      keys(v, pk, "superquadric", {"radii", "e1", "e2", "center"});
      return superquadric(req_vec("radii", true), req_pos("e1"), req_pos("e2"))
          .translate(opt_vec("center", vec3(0.0)));
    }
    if (kind == "gyroid" || kind == "tpms") {
      if (kind == "gyroid")
        keys(v, pk, "gyroid", {"period", "thickness"});
      else
        keys(v, pk, "tpms", {"kind", "period", "thickness"});
      Tpms t = Tpms::Gyroid;
      if (kind == "tpms") {
        const std::string k = choice(member(v, pk, "kind"), pk + "/kind", {"gyroid", "schwarz_p", "diamond"});
        t = k == "gyroid" ? Tpms::Gyroid : k == "schwarz_p" ? Tpms::SchwarzP : Tpms::Diamond;
      }
      const json* th = optional(v, "thickness");
      return tpms(t, req_pos("period"), th ? non_negative(*th, pk + "/thickness") : 0.0);
    }
    // blobby
    keys(v, pk, "blobby", {"skeletons", "falloff", "iso", "blobbiness"});
    const std::string ps = pk + "/skeletons";
    const json& sk = array_at(member(v, pk, "skeletons"), ps, 1, "skeletons");
    if (sk.size() > kMaxSkeletons) fail(ps, fmt::format("at most {} skeletons, got {}", kMaxSkeletons, sk.size()));
    std::vector<Skeleton> skeletons;
    for (std::size_t i = 0; i < sk.size(); ++i) {
      const std::string pi = ps + "/" + std::to_string(i);
      const json& e = object_at(sk[i], pi, "a skeleton {\"point\": [x, y, z], \"radius\": r}");
      Skeleton s;
      std::string shape;
      for (const char* k : {"point", "segment", "triangle"})
        if (e.contains(k)) {
          if (!shape.empty()) fail(pi, fmt::format("a skeleton is one of point, segment or triangle, got both {} and {}", shape, k));
          shape = k;
        }
      if (shape.empty()) fail(pi, "expected a key \"point\", \"segment\" or \"triangle\"");
      keys(e, pi, "a skeleton", {shape, "radius", "weight"});
      const std::string pp = pi + "/" + shape;
      if (shape == "point") {
        s.kind = Skeleton::Kind::Point;
        s.a = vector3(e[shape], pp);
      } else {
        const std::size_t n = shape == "segment" ? 2 : 3;
        const json& pts = e[shape];
        if (!pts.is_array() || pts.size() != n)
          fail(pp, fmt::format("expected {} points, got {}", n, describe(pts)));
        s.kind = n == 2 ? Skeleton::Kind::Segment : Skeleton::Kind::Triangle;
        s.a = vector3(pts[0], pp + "/0");
        s.b = vector3(pts[1], pp + "/1");
        if (n == 3) s.c = vector3(pts[2], pp + "/2");
      }
      s.radius = positive(member(e, pi, "radius"), pi + "/radius");
      const json* w = optional(e, "weight");
      s.weight = w ? number(*w, pi + "/weight") : 1.0;
      skeletons.push_back(s);
    }
    Falloff f = Falloff::Wyvill;
    if (const json* fo = optional(v, "falloff")) {
      const std::string name = choice(*fo, pk + "/falloff", {"wyvill", "blinn", "metaball"});
      f = name == "wyvill" ? Falloff::Wyvill : name == "blinn" ? Falloff::Blinn : Falloff::Metaball;
    }
    const json* iso = optional(v, "iso");
    const json* bl = optional(v, "blobbiness");
    return blobby(skeletons, f, iso ? positive(*iso, pk + "/iso") : 0.5, bl ? positive(*bl, pk + "/blobbiness") : 1.0);
  }

  Solid expression(const json& v, const std::string& pk) {
    std::string text;
    std::string pt = pk;
    Box3 hint = Box3::everything();
    if (v.is_string()) {
      text = v.get<std::string>();
    } else if (v.is_object()) {
      keys(v, pk, "expression", {"text", "bounds"});
      pt = pk + "/text";
      text = string(member(v, pk, "text"), pt);
      if (const json* b = optional(v, "bounds")) hint = box6(*b, pk + "/bounds");
    } else {
      fail(pk, "expected an expression string such as \"x^2 + y^2 + z^2 - 1\" or {\"text\": ..., \"bounds\": [...]}, got " +
                   describe(v));
    }
    if (text.size() > kMaxExpressionText)
      fail(pt, fmt::format("an expression of at most {} characters, got {}", kMaxExpressionText, text.size()));
    try {
      return Solid(parse_expression_at(text), hint);
    } catch (const ExpressionError& e) {
      // Point at the offending character when the JSON string has no escapes.
      const std::size_t at = index_.value_offset(pt);
      const bool plain = at + 1 + text.size() < text_.size() && text_.substr(at + 1, text.size()) == text &&
                         text.find('\n') == std::string::npos;
      const std::size_t offset = plain ? at + e.column : at;
      throw SceneError(ErrorCode::InvalidArgument,
                  fmt::format("{}: expression syntax error at column {} of \"{}\": {}", where(offset, pt), e.column,
                              text.size() > 80 ? text.substr(0, 77) + "..." : text, e.message));
    }
  }

  Solid dag(const json& v, const std::string& pk) {
    object_at(v, pk, "a dag {\"nodes\": [...]}");
    keys(v, pk, "dag", {"nodes", "bounds"});
    const std::string pn = pk + "/nodes";
    const json& nodes = array_at(member(v, pk, "nodes"), pn, 1, "nodes");
    static const std::map<std::string, Op> kOps = [] {
      std::map<std::string, Op> m;
      for (int k = 0; k <= static_cast<int>(Op::Noise); ++k) m.emplace(op_name(static_cast<Op>(k)), static_cast<Op>(k));
      return m;
    }();
    if (nodes.size() > kMaxExprNodes) fail(pn, fmt::format("at most {} nodes, got {}", kMaxExprNodes, nodes.size()));
    std::vector<Expr> built;
    std::vector<std::size_t> depth;
    built.reserve(nodes.size());
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const std::string pi = pn + "/" + std::to_string(i);
      const json& n = nodes[i];
      if (!n.is_array() || n.empty() || !n[0].is_string())
        fail(pi, "expected [operator, operand indices..., constant?], got " + describe(n));
      const auto op = kOps.find(n[0].get<std::string>());
      if (op == kOps.end()) {
        std::vector<std::string> names;
        for (const auto& [k, unused] : kOps) names.push_back(k);
        fail(pi + "/0", fmt::format("unknown operator {} (expected one of {})", describe(n[0]), join(names)));
      }
      const int ar = arity(op->second);
      const bool has_constant = op->second == Op::Const || op->second == Op::Pow || op->second == Op::Noise;
      const std::size_t want = 1 + static_cast<std::size_t>(ar) + (has_constant ? 1 : 0);
      if (n.size() != want)
        fail(pi, fmt::format("operator \"{}\" takes {} entries, got {}", op->first, want, n.size()));
      std::vector<Expr> args;
      std::size_t d = 1;
      for (int k = 0; k < ar; ++k) {
        if (i == 0) fail(pi, "the first node has no earlier node to refer to: expected x, y, z or const");
        const std::size_t idx = static_cast<std::size_t>(
            integer(n[1 + static_cast<std::size_t>(k)], pi + "/" + std::to_string(1 + k), 0,
                    static_cast<int>(std::min<std::size_t>(i, 1u << 30)) - 1));
        args.push_back(built[idx]);
        d = std::max(d, depth[idx] + 1);
      }
      if (d > kMaxDagDepth) fail(pi, fmt::format("the DAG is deeper than {} levels", kMaxDagDepth));
      depth.push_back(d);
      const double c = has_constant ? number(n[want - 1], pi + "/" + std::to_string(want - 1)) : 0.0;
      if (op->second == Op::Noise && !(c >= 0.0 && c < 8589934592.0 && c == std::floor(c)))
        fail(pi + "/" + std::to_string(want - 1),
             fmt::format("expected a noise parameter kind * 2^32 + seed (an integer in [0, 2^33)), got {}", c));
      switch (op->second) {
        case Op::X: built.push_back(geom::x()); break;
        case Op::Y: built.push_back(geom::y()); break;
        case Op::Z: built.push_back(geom::z()); break;
        case Op::Const: built.push_back(Expr(c)); break;
        default: built.push_back(Expr::make(op->second, args, c));
      }
    }
    Box3 hint = Box3::everything();
    if (const json* b = optional(v, "bounds")) hint = box6(*b, pk + "/bounds");
    return Solid(built.back(), hint);
  }

  // --- objects ------------------------------------------------------------------
  SceneObject object(const json& j, const std::string& p) {
    object_at(j, p, "an object {\"name\": ..., \"solid\": {...}}");
    SceneObject o;
    o.location = where(index_.value_offset(p), p);
    o.name = string(member(j, p, "name"), p + "/name");
    if (o.name.empty() || o.name.size() > 128 ||
        o.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.") !=
            std::string::npos ||
        o.name[0] == '.')
      fail(p + "/name", "expected a name of letters, digits, '_', '-' and '.' (not starting with '.'), got " +
                            describe(j["name"]));
    std::string kind;
    for (const char* k : {"solid", "surface", "subdiv", "terrain"})
      if (j.contains(k)) {
        if (!kind.empty())
          fail_key(p + "/" + k,
                   fmt::format("an object has one of solid, surface, subdiv or terrain, got both {} and {}", kind, k));
        kind = k;
      }
    if (kind.empty()) fail(p, "missing key \"solid\", \"surface\", \"subdiv\" or \"terrain\"");
    keys(j, p, "an object", {"name", "description", kind, "mesh"});
    if (const json* d = optional(j, "description")) (void)string(*d, p + "/description");
    const std::string pk = p + "/" + kind;
    std::vector<std::string> mesh_keys;
    if (kind == "solid") {
      o.kind = SceneObjectKind::Solid;
      o.solid = solid(j[kind], pk);
      mesh_keys = {"cell", "resolution", "bounds"};
    } else if (kind == "surface") {
      o.kind = SceneObjectKind::Surface;
      o.surface = surface(j[kind], pk);
      mesh_keys = {"tolerance", "angle"};
    } else if (kind == "terrain") {
      o.kind = SceneObjectKind::Terrain;
      o.terrain = terrain(j[kind], pk);
      mesh_keys = {};
    } else {
      o.kind = SceneObjectKind::Subdivision;
      subdiv(j[kind], pk, o);
      mesh_keys = {};
    }
    if (const json* m = optional(j, "mesh")) {
      const std::string pm = p + "/mesh";
      object_at(*m, pm, "mesh settings");
      keys(*m, pm, "the mesh settings of a " + kind, mesh_keys);
      if (m->contains("cell") && m->contains("resolution"))
        fail(pm, "give either cell or resolution, not both");
      if (const json* c = optional(*m, "cell")) o.mesh.cell = positive(*c, pm + "/cell");
      if (const json* r = optional(*m, "resolution")) o.mesh.resolution = integer(*r, pm + "/resolution", 1, 1000000);
      if (const json* b = optional(*m, "bounds")) o.mesh.bounds = box6(*b, pm + "/bounds");
      if (const json* t = optional(*m, "tolerance")) o.mesh.tolerance = positive(*t, pm + "/tolerance");
      if (const json* a = optional(*m, "angle")) {
        o.mesh.angle = positive(*a, pm + "/angle");
        if (o.mesh.angle >= 180.0) fail(pm + "/angle", fmt::format("expected an angle below 180 degrees, got {}", o.mesh.angle));
      }
    }
    return o;
  }

  std::vector<vec3> grid(const json& j, const std::string& p, int& rows, int& cols) const {
    array_at(j, p, 2, "rows of control points");
    rows = static_cast<int>(j.size());
    cols = -1;
    std::vector<vec3> out;
    for (std::size_t r = 0; r < j.size(); ++r) {
      const std::string pr = p + "/" + std::to_string(r);
      array_at(j[r], pr, 2, "control points");
      if (cols >= 0 && static_cast<int>(j[r].size()) != cols)
        fail(pr, fmt::format("expected {} control points like row 0, got {}", cols, j[r].size()));
      cols = static_cast<int>(j[r].size());
      for (std::size_t c = 0; c < j[r].size(); ++c) out.push_back(vector3(j[r][c], pr + "/" + std::to_string(c)));
    }
    if (out.size() > 1000000) fail(p, "more than 10^6 control points");
    return out;
  }

  std::vector<double> weights(const json& j, const std::string& p, int rows, int cols) const {
    if (!j.is_array() || static_cast<int>(j.size()) != rows)
      fail(p, fmt::format("expected {} rows of {} weights, got {}", rows, cols, describe(j)));
    std::vector<double> w;
    for (std::size_t r = 0; r < j.size(); ++r) {
      const std::string pr = p + "/" + std::to_string(r);
      if (!j[r].is_array() || static_cast<int>(j[r].size()) != cols)
        fail(pr, fmt::format("expected {} weights, got {}", cols, describe(j[r])));
      for (std::size_t c = 0; c < j[r].size(); ++c) w.push_back(positive(j[r][c], pr + "/" + std::to_string(c)));
    }
    return w;
  }

  std::vector<double> numbers(const json& j, const std::string& p) const {
    array_at(j, p, 1, "numbers");
    std::vector<double> out;
    for (std::size_t k = 0; k < j.size(); ++k) out.push_back(number(j[k], p + "/" + std::to_string(k)));
    return out;
  }

  BSplineSurface surface(const json& j, const std::string& p) {
    object_at(j, p, "a surface {\"bspline\": {...}} or {\"bezier\": {...}}");
    if (j.size() != 1 || (!j.contains("bspline") && !j.contains("bezier")))
      fail(p, "expected exactly one key, \"bspline\" or \"bezier\", got " + describe(j));
    if (j.contains("bezier")) {
      const std::string pb = p + "/bezier";
      const json& b = object_at(j["bezier"], pb, "Bezier patch parameters");
      keys(b, pb, "bezier", {"points", "weights"});
      int rows = 0, cols = 0;
      std::vector<vec3> g = grid(member(b, pb, "points"), pb + "/points", rows, cols);
      std::vector<double> w;
      if (const json* wj = optional(b, "weights")) w = weights(*wj, pb + "/weights", rows, cols);
      return located(pb, [&] { return BezierPatch(std::move(g), rows, cols, std::move(w)).to_bspline(); });
    }
    const std::string pb = p + "/bspline";
    const json& b = object_at(j["bspline"], pb, "B-spline surface parameters");
    keys(b, pb, "bspline", {"degree", "points", "knots_u", "knots_v", "weights", "periodic_u", "periodic_v"});
    BSplineSurface::Spec spec;
    const json& d = member(b, pb, "degree");
    if (d.is_array()) {
      if (d.size() != 2) fail(pb + "/degree", "expected a degree or [degree_u, degree_v], got " + describe(d));
      spec.degree_u = integer(d[0], pb + "/degree/0", 1, 15);
      spec.degree_v = integer(d[1], pb + "/degree/1", 1, 15);
    } else {
      spec.degree_u = spec.degree_v = integer(d, pb + "/degree", 1, 15);
    }
    int rows = 0, cols = 0;
    std::vector<vec3> g = grid(member(b, pb, "points"), pb + "/points", rows, cols);
    if (const json* k = optional(b, "knots_u")) spec.knots_u = numbers(*k, pb + "/knots_u");
    if (const json* k = optional(b, "knots_v")) spec.knots_v = numbers(*k, pb + "/knots_v");
    if (const json* w = optional(b, "weights")) spec.weights = weights(*w, pb + "/weights", rows, cols);
    if (const json* q = optional(b, "periodic_u")) spec.periodic_u = boolean(*q, pb + "/periodic_u");
    if (const json* q = optional(b, "periodic_v")) spec.periodic_v = boolean(*q, pb + "/periodic_v");
    return located(pb, [&] { return BSplineSurface(std::move(g), rows, cols, spec); });
  }

  void subdiv(const json& j, const std::string& p, SceneObject& o) {
    object_at(j, p, "subdivision parameters {\"cage\": ..., \"levels\": 3}");
    keys(j, p, "subdiv", {"cage", "scheme", "boundary", "levels", "limit"});
    SubdivOptions options;
    if (const json* s = optional(j, "scheme")) {
      const std::string name = choice(*s, p + "/scheme", {"catmark", "loop", "bilinear"});
      options.scheme = name == "catmark" ? SubdivScheme::CatmullClark
                       : name == "loop"  ? SubdivScheme::Loop
                                         : SubdivScheme::Bilinear;
    }
    if (const json* s = optional(j, "boundary")) {
      const std::string name = choice(*s, p + "/boundary", {"none", "edge_only", "edge_and_corner"});
      options.boundary = name == "none"        ? BoundaryInterpolation::None
                         : name == "edge_only" ? BoundaryInterpolation::EdgeOnly
                                               : BoundaryInterpolation::EdgeAndCorner;
    }
    if (const json* l = optional(j, "levels")) o.subdivision_levels = integer(*l, p + "/levels", 0, 8);
    if (const json* l = optional(j, "limit")) o.subdivision_limit = boolean(*l, p + "/limit");
    const std::string pc = p + "/cage";
    const json& c = member(j, p, "cage");
    SubdivCage cage;
    if (c.is_string()) {
      const std::string rel = c.get<std::string>();
      if (rel.empty()) fail(pc, "expected a path to a cage file (OBJ, OFF, PLY), got an empty string");
      fs::path path = fs::path(rel);
      if (path.is_relative()) path = base_ / path;
      path = path.lexically_normal();
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) {
        const bool exists = fs::exists(path, ec);
        throw SceneError(ErrorCode::Io,
                         fmt::format("{}: {}: {}", where(index_.value_offset(pc), pc),
                                     !exists ? "cage file not found"
                                     : fs::is_directory(path, ec) ? "the cage path is a folder, not a file"
                                                                  : "the cage path is not a regular file",
                                     path.string()));
      }
      cage = located(pc, [&] { return load_cage(path.string()); });
      cage_pointers_.push_back(pc);
      cage_paths_.push_back(path.string());
    } else {
      object_at(c, pc, "a cage: a path, or {\"positions\": [...], \"faces\": [...]}");
      keys(c, pc, "an inline cage", {"positions", "faces", "creases", "corners", "holes"});
      const std::string pp = pc + "/positions";
      const json& pos = array_at(member(c, pc, "positions"), pp, 3, "points");
      for (std::size_t i = 0; i < pos.size(); ++i) cage.positions.push_back(vector3(pos[i], pp + "/" + std::to_string(i)));
      const int nv = static_cast<int>(std::min<std::size_t>(cage.positions.size(), 1u << 30));
      auto vertex = [&](const json& e, const std::string& pe) {
        return static_cast<index_t>(integer(e, pe, 0, nv - 1));
      };
      const std::string pf = pc + "/faces";
      const json& faces = array_at(member(c, pc, "faces"), pf, 1, "faces");
      for (std::size_t f = 0; f < faces.size(); ++f) {
        const std::string pfi = pf + "/" + std::to_string(f);
        const json& face = array_at(faces[f], pfi, 3, "vertex indices");
        cage.face_sizes.push_back(static_cast<index_t>(face.size()));
        for (std::size_t k = 0; k < face.size(); ++k) cage.face_indices.push_back(vertex(face[k], pfi + "/" + std::to_string(k)));
      }
      if (const json* cr = optional(c, "creases")) {
        const std::string pcr = pc + "/creases";
        array_at(*cr, pcr, 0, "creases");
        for (std::size_t i = 0; i < cr->size(); ++i) {
          const std::string pi = pcr + "/" + std::to_string(i);
          const json& e = object_at((*cr)[i], pi, "a crease {\"edge\": [a, b], \"sharpness\": s}");
          keys(e, pi, "a crease", {"edge", "sharpness"});
          const json& edge = member(e, pi, "edge");
          if (!edge.is_array() || edge.size() != 2) fail(pi + "/edge", "expected [a, b] vertex indices, got " + describe(edge));
          Crease k;
          k.v0 = vertex(edge[0], pi + "/edge/0");
          k.v1 = vertex(edge[1], pi + "/edge/1");
          if (const json* s = optional(e, "sharpness")) k.sharpness = non_negative(*s, pi + "/sharpness");
          cage.creases.push_back(k);
        }
      }
      if (const json* co = optional(c, "corners")) {
        const std::string pco = pc + "/corners";
        array_at(*co, pco, 0, "corners");
        for (std::size_t i = 0; i < co->size(); ++i) {
          const std::string pi = pco + "/" + std::to_string(i);
          const json& e = object_at((*co)[i], pi, "a corner {\"vertex\": i, \"sharpness\": s}");
          keys(e, pi, "a corner", {"vertex", "sharpness"});
          Corner k;
          k.vertex = vertex(member(e, pi, "vertex"), pi + "/vertex");
          if (const json* s = optional(e, "sharpness")) k.sharpness = non_negative(*s, pi + "/sharpness");
          cage.corners.push_back(k);
        }
      }
      if (const json* h = optional(c, "holes")) {
        const std::string ph = pc + "/holes";
        array_at(*h, ph, 0, "face indices");
        for (std::size_t i = 0; i < h->size(); ++i)
          cage.holes.push_back(static_cast<index_t>(
              integer((*h)[i], ph + "/" + std::to_string(i), 0, static_cast<int>(cage.face_sizes.size()) - 1)));
      }
    }
    o.subdivision = located(p, [&] { return SubdivisionSurface(std::move(cage), options); });
  }

  std::string_view text_;
  const json& root_;
  std::string source_;
  fs::path base_;
  JsonIndex index_;
  const json* definitions_ = nullptr;
  std::map<std::string, Solid> done_;
  std::vector<std::string> stack_;
  std::vector<std::string> cage_pointers_, cage_paths_;
  int depth_ = 0;
  std::unordered_set<const void*> seen_;
  std::vector<Expr> keep_;
};

}  // namespace

void load_scene(std::string_view text, const std::string& source, const std::string& base_dir, Scene::Impl& out) {
  json root;
  try {
    root = json::parse(text.begin(), text.end(), nullptr, true, false);
  } catch (const json::parse_error& e) {
    const std::size_t offset = e.byte > 0 ? e.byte - 1 : 0;
    const TextPosition pos = position_of(text, offset);
    std::string what = e.what();
    // nlohmann: "[json.exception.parse_error.101] parse error at line 1, column 2: <reason>"
    const auto colon = what.find(": ", what.find("column"));
    if (colon != std::string::npos) what = what.substr(colon + 2);
    throw Error(ErrorCode::Io, fmt::format("{}:{}:{}: malformed JSON: {}", source, pos.line, pos.column, what));
  } catch (const json::out_of_range& e) {
    // nlohmann: "[json.exception.out_of_range.406] number overflow parsing '1e400'" has no position: find the
    // number in the text (the first occurrence that is a whole token).
    std::string what = e.what();
    if (const auto q = what.find("parsing '"); q != std::string::npos) {
      const auto q2 = what.find('\'', q + 9);
      const std::string number = what.substr(q + 9, q2 == std::string::npos ? std::string::npos : q2 - q - 9);
      const auto token_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+'; };
      for (std::size_t at = number.empty() ? std::string_view::npos : text.find(number); at != std::string_view::npos;
           at = text.find(number, at + 1)) {
        const std::size_t end = at + number.size();
        if ((at > 0 && token_char(text[at - 1])) || (end < text.size() && token_char(text[end]))) continue;
        const TextPosition pos = position_of(text, at);
        throw Error(ErrorCode::Io, fmt::format("{}:{}:{}: malformed JSON: number {} is out of range (a double holds "
                                               "magnitudes up to 1.8e308)",
                                               source, pos.line, pos.column, number));
      }
    }
    throw Error(ErrorCode::Io, fmt::format("{}: malformed JSON: {}", source, what));
  } catch (const json::exception& e) {
    throw Error(ErrorCode::Io, fmt::format("{}: malformed JSON: {}", source, e.what()));
  }
  std::error_code ec;
  fs::path base = fs::absolute(fs::path(base_dir.empty() ? "." : base_dir), ec);
  if (ec) base = fs::path(base_dir);
  Loader loader(text, root, source, base);
  try {
    loader.load(out);
  } catch (const Error&) {
    throw;
  } catch (const json::exception& e) {
    throw Error(ErrorCode::InvalidArgument, fmt::format("{}: invalid scene: {}", source, e.what()));
  } catch (const std::bad_alloc&) {
    throw Error(ErrorCode::InvalidArgument, fmt::format("{}: the scene needs more memory than available", source));
  }
  // Cage paths are stored absolute in the document, made relative on save.
  for (std::size_t k = 0; k < out.cage_pointers.size(); ++k)
    root[json::json_pointer(out.cage_pointers[k])] = out.cage_paths[k];
  out.document = std::move(root);
}

}  // namespace detail
}  // namespace geom
