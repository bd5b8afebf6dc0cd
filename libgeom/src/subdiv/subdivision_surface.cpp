// geom::SubdivisionSurface: cage validation, OpenSubdiv topology and uniform
// refinement. Limit evaluation and tessellation are in limit.cpp.
#include <algorithm>
#include <array>
#include <cstring>
#include <climits>
#include <cmath>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include <fmt/format.h>
#include <opensubdiv/far/error.h>
#include <opensubdiv/far/topologyDescriptor.h>

#include <geom/core/error.hpp>

#include "subdiv_impl.hpp"

namespace geom {

namespace sdc = OpenSubdiv::Sdc;

namespace detail {

namespace {
thread_local std::string osd_error_message;
void on_osd_error(osd::ErrorType, const char* message) {
  if (osd_error_message.empty()) osd_error_message = message ? message : "unknown error";
}
void on_osd_warning(const char*) {}
}  // namespace

OsdErrorScope::OsdErrorScope() {
  static std::once_flag once;
  std::call_once(once, [] {
    osd::SetErrorCallback(&on_osd_error);
    osd::SetWarningCallback(&on_osd_warning);
  });
  osd_error_message.clear();
}
OsdErrorScope::~OsdErrorScope() = default;
std::string OsdErrorScope::message() const { return osd_error_message; }

}  // namespace detail

namespace {

constexpr const char* kType = "SubdivisionSurface";

[[noreturn]] void fail(ErrorCode code, const std::string& what) {
  throw Error(code, std::string(kType) + ": " + what);
}

std::string fmt_point(const vec3& p) { return fmt::format("({}, {}, {})", p.x, p.y, p.z); }

bool finite(const vec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

std::uint64_t edge_key(index_t a, index_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | b;
}

std::array<std::uint64_t, 3> position_key(const vec3& p) {
  std::array<std::uint64_t, 3> k{};
  for (int i = 0; i < 3; ++i) {
    const double x = p[i] == 0.0 ? 0.0 : p[i];  // +0 and -0 weld
    std::memcpy(&k[static_cast<std::size_t>(i)], &x, sizeof x);
  }
  return k;
}
struct PositionHash {
  std::size_t operator()(const std::array<std::uint64_t, 3>& k) const noexcept {
    std::uint64_t h = 1469598103934665603ull;
    for (auto x : k) h = (h ^ x) * 1099511628211ull;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

sdc::SchemeType to_osd(SubdivScheme s) {
  switch (s) {
    case SubdivScheme::Loop: return sdc::SCHEME_LOOP;
    case SubdivScheme::Bilinear: return sdc::SCHEME_BILINEAR;
    default: return sdc::SCHEME_CATMARK;
  }
}

sdc::Options to_osd(const SubdivOptions& o) {
  sdc::Options s;
  switch (o.boundary) {
    case BoundaryInterpolation::None: s.SetVtxBoundaryInterpolation(sdc::Options::VTX_BOUNDARY_NONE); break;
    case BoundaryInterpolation::EdgeOnly: s.SetVtxBoundaryInterpolation(sdc::Options::VTX_BOUNDARY_EDGE_ONLY); break;
    case BoundaryInterpolation::EdgeAndCorner:
      s.SetVtxBoundaryInterpolation(sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
      break;
  }
  static constexpr sdc::Options::FVarLinearInterpolation kFvar[] = {
      sdc::Options::FVAR_LINEAR_NONE,          sdc::Options::FVAR_LINEAR_CORNERS_ONLY,
      sdc::Options::FVAR_LINEAR_CORNERS_PLUS1, sdc::Options::FVAR_LINEAR_CORNERS_PLUS2,
      sdc::Options::FVAR_LINEAR_BOUNDARIES,    sdc::Options::FVAR_LINEAR_ALL};
  s.SetFVarLinearInterpolation(kFvar[static_cast<int>(o.uv_interpolation)]);
  s.SetCreasingMethod(o.crease_method == CreaseMethod::Chaikin ? sdc::Options::CREASE_CHAIKIN
                                                               : sdc::Options::CREASE_UNIFORM);
  s.SetTriangleSubdivision(o.triangle_rule == TriangleRule::Smooth ? sdc::Options::TRI_SUB_SMOOTH
                                                                   : sdc::Options::TRI_SUB_CATMARK);
  return s;
}

void validate(const SubdivCage& c, const SubdivOptions& o) {
  const std::size_t nv = c.positions.size();
  if (c.face_sizes.empty()) fail(ErrorCode::InvalidArgument, "the cage must have at least one face (0 faces)");
  if (nv > static_cast<std::size_t>(INT_MAX) || c.face_indices.size() > static_cast<std::size_t>(INT_MAX))
    fail(ErrorCode::InvalidArgument,
         fmt::format("the cage is too large for OpenSubdiv ({} positions, {} face indices; at most {})", nv,
                     c.face_indices.size(), INT_MAX));
  if (o.isolation_level < 1 || o.isolation_level > 10)
    fail(ErrorCode::InvalidArgument,
         fmt::format("options.isolation_level must be in [1, 10] (got {})", o.isolation_level));
  for (std::size_t i = 0; i < nv; ++i)
    if (!finite(c.positions[i]))
      fail(ErrorCode::InvalidArgument,
           fmt::format("positions must be finite (positions[{}] = {})", i, fmt_point(c.positions[i])));
  std::size_t total = 0;
  for (std::size_t f = 0; f < c.face_sizes.size(); ++f) {
    if (c.face_sizes[f] < 3)
      fail(ErrorCode::InvalidArgument,
           fmt::format("every face needs at least 3 vertices (face_sizes[{}] = {})", f, c.face_sizes[f]));
    total += c.face_sizes[f];
  }
  if (total != c.face_indices.size())
    fail(ErrorCode::InvalidArgument,
         fmt::format("the face sizes must add up to face_indices.size() (sum of face_sizes = {}, "
                     "face_indices.size() = {})",
                     total, c.face_indices.size()));
  for (std::size_t i = 0; i < c.face_indices.size(); ++i)
    if (c.face_indices[i] >= nv)
      fail(ErrorCode::InvalidArgument,
           fmt::format("face index out of range (face_indices[{}] = {} >= {} positions)", i, c.face_indices[i],
                       nv));
  // The edge set is needed only to check the creases.
  std::unordered_set<std::uint64_t> edges;
  if (!c.creases.empty()) edges.reserve(c.face_indices.size());
  std::size_t off = 0;
  for (std::size_t f = 0; f < c.face_sizes.size(); ++f) {
    const std::size_t n = c.face_sizes[f];
    if (o.scheme == SubdivScheme::Loop && n != 3)
      fail(ErrorCode::InvalidTopology,
           fmt::format("the Loop scheme needs a triangle cage (face {} has {} vertices)", f, n));
    for (std::size_t k = 0; k < n; ++k) {
      const index_t a = c.face_indices[off + k], b = c.face_indices[off + (k + 1) % n];
      if (a == b)
        fail(ErrorCode::InvalidArgument,
             fmt::format("a face must not have a zero-length edge (face {} repeats vertex {} at corners {} "
                         "and {})",
                         f, a, k, (k + 1) % n));
      if (!c.creases.empty()) edges.insert(edge_key(a, b));
    }
    off += n;
  }
  auto check_sharpness = [](double s, const std::string& what) {
    if (!(s >= 0.0))
      fail(ErrorCode::InvalidArgument, fmt::format("{} must be >= 0 and not NaN (got {})", what, s));
  };
  for (std::size_t i = 0; i < c.creases.size(); ++i) {
    const Crease& e = c.creases[i];
    if (e.v0 >= nv || e.v1 >= nv)
      fail(ErrorCode::InvalidArgument,
           fmt::format("crease vertex out of range (creases[{}] = ({}, {}), {} positions)", i, e.v0, e.v1, nv));
    if (!edges.count(edge_key(e.v0, e.v1)))
      fail(ErrorCode::InvalidArgument,
           fmt::format("a crease must be an edge of the cage (creases[{}] = ({}, {}) is not)", i, e.v0, e.v1));
    check_sharpness(e.sharpness, fmt::format("creases[{}].sharpness", i));
  }
  for (std::size_t i = 0; i < c.corners.size(); ++i) {
    if (c.corners[i].vertex >= nv)
      fail(ErrorCode::InvalidArgument,
           fmt::format("corner vertex out of range (corners[{}].vertex = {} >= {} positions)", i,
                       c.corners[i].vertex, nv));
    check_sharpness(c.corners[i].sharpness, fmt::format("corners[{}].sharpness", i));
  }
  for (std::size_t i = 0; i < c.holes.size(); ++i)
    if (c.holes[i] >= c.face_sizes.size())
      fail(ErrorCode::InvalidArgument, fmt::format("hole face out of range (holes[{}] = {} >= {} faces)", i,
                                                   c.holes[i], c.face_sizes.size()));
  if (c.uvs.empty() != c.uv_indices.empty())
    fail(ErrorCode::InvalidArgument,
         fmt::format("uvs and uv_indices must be given together ({} uvs, {} uv_indices)", c.uvs.size(),
                     c.uv_indices.size()));
  if (!c.uvs.empty()) {
    if (c.uv_indices.size() != c.face_indices.size())
      fail(ErrorCode::InvalidArgument,
           fmt::format("uv_indices needs one entry per face corner (uv_indices.size() = {}, "
                       "face_indices.size() = {})",
                       c.uv_indices.size(), c.face_indices.size()));
    if (c.uvs.size() > static_cast<std::size_t>(INT_MAX))
      fail(ErrorCode::InvalidArgument, fmt::format("too many uvs ({})", c.uvs.size()));
    for (std::size_t i = 0; i < c.uvs.size(); ++i)
      if (!std::isfinite(c.uvs[i].x) || !std::isfinite(c.uvs[i].y))
        fail(ErrorCode::InvalidArgument,
             fmt::format("uvs must be finite (uvs[{}] = ({}, {}))", i, c.uvs[i].x, c.uvs[i].y));
    for (std::size_t i = 0; i < c.uv_indices.size(); ++i)
      if (c.uv_indices[i] >= c.uvs.size())
        fail(ErrorCode::InvalidArgument,
             fmt::format("uv index out of range (uv_indices[{}] = {} >= {} uvs)", i, c.uv_indices[i],
                         c.uvs.size()));
  }
}

void check_level(int level, const char* fn) {
  if (level < 0 || level > 10)
    fail(ErrorCode::DomainError, fmt::format("{}: level must be in [0, 10] (got {})", fn, level));
}

// Uniformly refined topology and primvars of one refine call.
struct Refined {
  std::unique_ptr<osd::TopologyRefiner> refiner;
  std::vector<detail::OsdPoint> points;  // last level
  std::vector<detail::OsdUv> uvs;        // last level (face-varying values)
};

// Faces after `level` uniform refinements (see refined_face_count).
std::uint64_t face_count(const SubdivisionSurface::Impl& impl, int level) {
  const auto& sizes = impl.cage.face_sizes;
  if (level == 0) return sizes.size();
  if (impl.options.scheme == SubdivScheme::Loop) return static_cast<std::uint64_t>(sizes.size()) << (2 * level);
  std::uint64_t corners = 0;
  for (index_t n : sizes) corners += n;
  return corners << (2 * (level - 1));
}

// Refines to `level`; uvs are interpolated up to uv_level only (<= level).
Refined refine_uniform(const SubdivisionSurface::Impl& impl, int level, bool full_topology, int uv_level) {
  if (const std::uint64_t faces = face_count(impl, level); faces > SubdivisionSurface::kMaxRefinedFaces)
    fail(ErrorCode::InvalidArgument,
         fmt::format("refinement to level {} would make {} faces, more than {} (2^28); use fewer levels", level,
                     faces, SubdivisionSurface::kMaxRefinedFaces));
  Refined r;
  {
    detail::OsdErrorScope scope;
    r.refiner.reset(OpenSubdiv::Far::TopologyRefinerFactory<OpenSubdiv::Far::TopologyDescriptor>::Create(
        *impl.base));
    if (!r.refiner)
      fail(ErrorCode::InvalidTopology, "OpenSubdiv could not copy the cage topology: " + scope.message());
    if (level > 0) {
      osd::TopologyRefiner::UniformOptions uo(level);
      uo.fullTopologyInLastLevel = full_topology;
      r.refiner->RefineUniform(uo);
    }
  }
  const auto& cage = impl.cage;
  std::vector<detail::OsdPoint> src(cage.positions.size()), dst;
  for (std::size_t i = 0; i < src.size(); ++i) src[i].p = cage.positions[i];
  const bool has_uv = !cage.uvs.empty();
  std::vector<detail::OsdUv> usrc, udst;
  if (has_uv) {
    usrc.resize(cage.uvs.size());
    for (std::size_t i = 0; i < usrc.size(); ++i) usrc[i].p = cage.uvs[i];
  }
  detail::PrimvarRefiner pr(*r.refiner);
  for (int l = 1; l <= level; ++l) {
    const auto& lv = r.refiner->GetLevel(l);
    dst.resize(static_cast<std::size_t>(lv.GetNumVertices()));
    detail::OsdPoint* d = dst.data();
    pr.Interpolate(l, src.data(), d);
    std::swap(src, dst);
    if (has_uv && l <= uv_level) {
      udst.resize(static_cast<std::size_t>(lv.GetNumFVarValues(0)));
      detail::OsdUv* ud = udst.data();
      pr.InterpolateFaceVarying(l, usrc.data(), ud, 0);
      std::swap(usrc, udst);
    }
  }
  r.points = std::move(src);
  r.uvs = std::move(usrc);
  return r;
}

}  // namespace

// --- SubdivCage ---------------------------------------------------------------

SubdivCage SubdivCage::from_mesh(const Mesh& mesh) {
  mesh.validate();
  SubdivCage c;
  c.positions = mesh.positions;
  c.face_sizes.assign(mesh.triangles.size(), 3);
  c.face_indices.reserve(mesh.triangles.size() * 3);
  for (const auto& t : mesh.triangles) c.face_indices.insert(c.face_indices.end(), t.begin(), t.end());
  if (mesh.has_uvs()) {
    c.uvs = mesh.uvs;
    c.uv_indices = c.face_indices;
  }
  return c;
}

SubdivCage SubdivCage::from_polygons(const PolygonMesh& mesh, bool weld) {
  mesh.validate();
  SubdivCage c;
  c.face_sizes = mesh.face_sizes;
  if (!weld) {
    c.positions = mesh.positions;
    c.face_indices = mesh.face_indices;
  } else {
    // Readers split vertices where per-corner uvs differ; the cage needs them
    // joined (the uvs become face-varying), or seams would be cut open.
    std::unordered_map<std::array<std::uint64_t, 3>, index_t, PositionHash> ids;
    std::vector<index_t> remap(mesh.positions.size());
    for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
      const auto key = position_key(mesh.positions[i]);
      const auto [it, added] = ids.try_emplace(key, static_cast<index_t>(c.positions.size()));
      if (added) c.positions.push_back(mesh.positions[i]);
      remap[i] = it->second;
    }
    c.face_indices.reserve(mesh.face_indices.size());
    for (const index_t v : mesh.face_indices) c.face_indices.push_back(remap[v]);
  }
  if (!mesh.uvs.empty()) {
    c.uvs = mesh.uvs;
    c.uv_indices = mesh.face_indices;
  }
  return c;
}

PolygonMesh SubdivCage::to_polygons() const {
  PolygonMesh m;
  m.positions = positions;
  std::vector<unsigned char> hole(face_sizes.size(), 0);
  for (const index_t h : holes)
    if (h < hole.size()) hole[h] = 1;
  std::size_t off = 0;
  for (std::size_t f = 0; f < face_sizes.size(); off += face_sizes[f], ++f) {
    if (hole[f]) continue;
    m.face_sizes.push_back(face_sizes[f]);
    m.face_indices.insert(m.face_indices.end(), face_indices.begin() + static_cast<std::ptrdiff_t>(off),
                          face_indices.begin() + static_cast<std::ptrdiff_t>(off + face_sizes[f]));
  }
  return m;
}

// --- Impl ---------------------------------------------------------------------

std::unique_ptr<osd::TopologyRefiner> SubdivisionSurface::Impl::create_refiner() const {
  using Descriptor = OpenSubdiv::Far::TopologyDescriptor;
  Descriptor d;
  d.numVertices = static_cast<int>(cage.positions.size());
  d.numFaces = static_cast<int>(cage.face_sizes.size());
  // index_t and int have the same size; OpenSubdiv reads them as int.
  static_assert(sizeof(index_t) == sizeof(int));
  d.numVertsPerFace = reinterpret_cast<const int*>(cage.face_sizes.data());
  d.vertIndicesPerFace = reinterpret_cast<const int*>(cage.face_indices.data());
  d.numCreases = static_cast<int>(crease_weights.size());
  d.creaseVertexIndexPairs = crease_pairs.data();
  d.creaseWeights = crease_weights.data();
  d.numCorners = static_cast<int>(corner_weights.size());
  d.cornerVertexIndices = corner_vertices.data();
  d.cornerWeights = corner_weights.data();
  d.numHoles = static_cast<int>(hole_faces.size());
  d.holeIndices = hole_faces.data();
  Descriptor::FVarChannel channel;
  if (!cage.uvs.empty()) {
    channel.numValues = static_cast<int>(cage.uvs.size());
    channel.valueIndices = reinterpret_cast<const int*>(cage.uv_indices.data());
    d.numFVarChannels = 1;
    d.fvarChannels = &channel;
  }
  OpenSubdiv::Far::TopologyRefinerFactory<Descriptor>::Options fo(to_osd(options.scheme), to_osd(options));
  detail::OsdErrorScope scope;
  std::unique_ptr<osd::TopologyRefiner> r(OpenSubdiv::Far::TopologyRefinerFactory<Descriptor>::Create(d, fo));
  if (!r) fail(ErrorCode::InvalidTopology, "OpenSubdiv rejected the cage: " + scope.message());
  return r;
}

// --- SubdivisionSurface -------------------------------------------------------

SubdivisionSurface::SubdivisionSurface(SubdivCage cage, SubdivOptions options) {
  validate(cage, options);
  auto impl = std::make_shared<Impl>();
  impl->options = options;
  for (const auto& e : cage.creases) {
    impl->crease_pairs.push_back(static_cast<int>(e.v0));
    impl->crease_pairs.push_back(static_cast<int>(e.v1));
    impl->crease_weights.push_back(static_cast<float>(std::min(e.sharpness, kInfinitelySharp)));
  }
  for (const auto& c : cage.corners) {
    impl->corner_vertices.push_back(static_cast<int>(c.vertex));
    impl->corner_weights.push_back(static_cast<float>(std::min(c.sharpness, kInfinitelySharp)));
  }
  for (index_t h : cage.holes) impl->hole_faces.push_back(static_cast<int>(h));
  for (const auto& e : cage.creases)
    if (e.sharpness > 0.0 && e.sharpness < kInfinitelySharp)
      impl->semi_sharp_levels = std::max(impl->semi_sharp_levels, static_cast<int>(std::ceil(e.sharpness)));
  for (const auto& c : cage.corners)
    if (c.sharpness > 0.0 && c.sharpness < kInfinitelySharp)
      impl->semi_sharp_levels = std::max(impl->semi_sharp_levels, static_cast<int>(std::ceil(c.sharpness)));
  impl->cage = std::move(cage);
  impl->base = impl->create_refiner();
  const auto& c = impl->cage;
  impl->ptex_first.resize(c.face_sizes.size());
  impl->native.resize(c.face_sizes.size());
  const index_t native_size = options.scheme == SubdivScheme::Loop ? 3 : 4;
  int ptex = 0;
  for (std::size_t f = 0; f < c.face_sizes.size(); ++f) {
    impl->ptex_first[f] = ptex;
    impl->native[f] = c.face_sizes[f] == native_size;
    ptex += impl->native[f] ? 1 : static_cast<int>(c.face_sizes[f]);
  }
  impl->num_ptex = ptex;
  impl_ = std::move(impl);
}

SubdivisionSurface::SubdivisionSurface(const Mesh& mesh, SubdivOptions options)
    : SubdivisionSurface(SubdivCage::from_mesh(mesh), options) {}

const SubdivCage& SubdivisionSurface::cage() const noexcept { return impl_->cage; }
const SubdivOptions& SubdivisionSurface::options() const noexcept { return impl_->options; }
std::size_t SubdivisionSurface::num_vertices() const noexcept { return impl_->cage.positions.size(); }
std::size_t SubdivisionSurface::num_faces() const noexcept { return impl_->cage.face_sizes.size(); }
std::size_t SubdivisionSurface::num_edges() const noexcept {
  return static_cast<std::size_t>(impl_->base->GetLevel(0).GetNumEdges());
}

bool SubdivisionSurface::is_native_face(index_t face) const {
  if (face >= num_faces())
    fail(ErrorCode::DomainError,
         fmt::format("is_native_face: face {} is out of range ({} faces)", face, num_faces()));
  return impl_->native[face] != 0;
}

std::uint64_t SubdivisionSurface::refined_face_count(int level) const {
  check_level(level, "refined_face_count");
  return face_count(*impl_, level);
}

SubdivCage SubdivisionSurface::refine_cage(int level) const {
  check_level(level, "refine_cage");
  if (level == 0) return impl_->cage;
  Refined r = refine_uniform(*impl_, level, true, level);
  const auto& lv = r.refiner->GetLevel(level);
  SubdivCage out;
  out.positions.resize(r.points.size());
  for (std::size_t i = 0; i < r.points.size(); ++i) out.positions[i] = r.points[i].p;
  const int nf = lv.GetNumFaces();
  const bool has_uv = !r.uvs.empty();
  out.face_sizes.reserve(static_cast<std::size_t>(nf));
  out.face_indices.reserve(static_cast<std::size_t>(nf) * 4);
  for (int f = 0; f < nf; ++f) {
    const auto fv = lv.GetFaceVertices(f);
    out.face_sizes.push_back(static_cast<index_t>(fv.size()));
    for (int k = 0; k < fv.size(); ++k) out.face_indices.push_back(static_cast<index_t>(fv[k]));
    if (has_uv) {
      const auto fu = lv.GetFaceFVarValues(f, 0);
      for (int k = 0; k < fu.size(); ++k) out.uv_indices.push_back(static_cast<index_t>(fu[k]));
    }
    if (lv.IsFaceHole(f)) out.holes.push_back(static_cast<index_t>(f));
  }
  for (int e = 0; e < lv.GetNumEdges(); ++e) {
    const float s = lv.GetEdgeSharpness(e);
    if (s > 0.0f) {
      const auto ev = lv.GetEdgeVertices(e);
      out.creases.push_back({static_cast<index_t>(ev[0]), static_cast<index_t>(ev[1]), static_cast<double>(s)});
    }
  }
  for (int v = 0; v < lv.GetNumVertices(); ++v) {
    const float s = lv.GetVertexSharpness(v);
    if (s > 0.0f) out.corners.push_back({static_cast<index_t>(v), static_cast<double>(s)});
  }
  if (has_uv) {
    out.uvs.resize(r.uvs.size());
    for (std::size_t i = 0; i < r.uvs.size(); ++i) out.uvs[i] = r.uvs[i].p;
  }
  return out;
}

PolygonMesh SubdivisionSurface::refine_polygons(int level, RefineOptions options) const {
  check_level(level, "refine_polygons");
  // Limit masks are exact only once semi-sharp features have decayed, so the
  // limit is taken at a finer level when needed. Child vertices of vertices
  // come first in every level (OpenSubdiv's default ordering), so vertex i of
  // `level` is vertex i of the finer level too.
  const int eval_level = options.limit ? std::max(level, impl_->semi_sharp_levels) : level;
  Refined r = refine_uniform(*impl_, eval_level, options.limit, level);
  const auto& lv = r.refiner->GetLevel(level);
  const auto nv = static_cast<std::size_t>(lv.GetNumVertices());
  std::vector<vec3> positions(nv), normals;
  if (options.limit) {
    const std::size_t ne = r.points.size();
    std::vector<detail::OsdPoint> lim(ne), t1(ne), t2(ne);
    detail::PrimvarRefiner pr(*r.refiner);
    // Limit() needs the full topology of the last level (requested above).
    detail::OsdPoint *lp = lim.data(), *tp1 = t1.data(), *tp2 = t2.data();
    pr.Limit(r.points.data(), lp, tp1, tp2);
    normals.resize(nv);
    for (std::size_t i = 0; i < nv; ++i) {
      positions[i] = lim[i].p;
      const vec3 n = glm::cross(t1[i].p, t2[i].p);
      const double len = glm::length(n);
      normals[i] = len > 0.0 ? n / len : vec3(0.0);
    }
    if (!r.uvs.empty() && eval_level == level) {
      std::vector<detail::OsdUv> ulim(r.uvs.size());
      detail::OsdUv* ul = ulim.data();
      pr.LimitFaceVarying(r.uvs.data(), ul, 0);
      r.uvs = std::move(ulim);
    }
  } else {
    for (std::size_t i = 0; i < nv; ++i) positions[i] = r.points[i].p;
  }
  const bool with_uv = options.uvs && !r.uvs.empty();
  const int nf = lv.GetNumFaces();
  PolygonMesh m;
  m.face_sizes.reserve(static_cast<std::size_t>(nf));
  m.face_indices.reserve(static_cast<std::size_t>(nf) * 4);
  if (!with_uv) {
    m.positions = std::move(positions);
    m.normals = std::move(normals);
    for (int f = 0; f < nf; ++f) {
      if (lv.IsFaceHole(f)) continue;
      const auto fv = lv.GetFaceVertices(f);
      m.face_sizes.push_back(static_cast<index_t>(fv.size()));
      for (int k = 0; k < fv.size(); ++k) m.face_indices.push_back(static_cast<index_t>(fv[k]));
    }
    return m;
  }
  // One output vertex per distinct (vertex, uv value) pair, in order of first use.
  constexpr index_t kUnset = ~index_t{0};
  std::vector<index_t> first_id(nv, kUnset), first_uv(nv, kUnset);
  std::unordered_map<std::uint64_t, index_t> extra;
  auto vertex_for = [&](int v, int t) -> index_t {
    const auto vi = static_cast<std::size_t>(v);
    const auto ti = static_cast<index_t>(t);
    auto add = [&] {
      m.positions.push_back(positions[vi]);
      if (!normals.empty()) m.normals.push_back(normals[vi]);
      m.uvs.push_back(r.uvs[ti].p);
      return static_cast<index_t>(m.positions.size() - 1);
    };
    if (first_id[vi] == kUnset) {
      first_uv[vi] = ti;
      return first_id[vi] = add();
    }
    if (first_uv[vi] == ti) return first_id[vi];
    const std::uint64_t key = (static_cast<std::uint64_t>(vi) << 32) | ti;
    auto it = extra.find(key);
    if (it != extra.end()) return it->second;
    const index_t id = add();
    extra.emplace(key, id);
    return id;
  };
  m.positions.reserve(nv);
  m.uvs.reserve(nv);
  for (int f = 0; f < nf; ++f) {
    if (lv.IsFaceHole(f)) continue;
    const auto fv = lv.GetFaceVertices(f);
    const auto fu = lv.GetFaceFVarValues(f, 0);
    m.face_sizes.push_back(static_cast<index_t>(fv.size()));
    for (int k = 0; k < fv.size(); ++k) m.face_indices.push_back(vertex_for(fv[k], fu[k]));
  }
  return m;
}

Mesh SubdivisionSurface::refine(int level, RefineOptions options) const {
  check_level(level, "refine");
  PolygonMesh p = refine_polygons(level, options);
  Mesh m;
  m.triangles.reserve(p.face_indices.size() / 2);
  std::size_t off = 0;
  for (const index_t n : p.face_sizes) {
    for (index_t k = 1; k + 1 < n; ++k)
      m.triangles.push_back({p.face_indices[off], p.face_indices[off + k], p.face_indices[off + k + 1]});
    off += n;
  }
  m.positions = std::move(p.positions);
  m.normals = std::move(p.normals);
  m.uvs = std::move(p.uvs);
  return m;
}

}  // namespace geom
