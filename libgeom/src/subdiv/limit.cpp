// Limit surface of geom::SubdivisionSurface: OpenSubdiv patch table built on
// first use, batch evaluation through the PatchMap, and crack-free uniform
// tessellation of the limit surface.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <string>
#include <type_traits>

#include <fmt/format.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <geom/core/error.hpp>

#include "subdiv_impl.hpp"

namespace geom {

namespace {

constexpr const char* kType = "SubdivisionSurface";
constexpr int kMaxPatchPoints = 32;  // Gregory basis: 20, Loop Gregory: 18, B-spline: 16

[[noreturn]] void fail(ErrorCode code, const std::string& what) {
  throw Error(code, std::string(kType) + ": " + what);
}

// Evaluates one point on a ptex face (position, and the derivatives when
// kDerivs); returns false when the face has no patch there (a hole, or a
// boundary face under BoundaryInterpolation::None). Inlined into the batch
// loops so that the hot path has no per-point branches on the outputs.
template <bool kDerivs>
inline bool eval_core(const detail::LimitPatches& lp, int ptex, double u, double v, vec3& p, vec3& pu, vec3& pv) {
  const auto* h = lp.map->FindPatch(ptex, u, v);
  if (!h) return false;
  double w[kMaxPatchPoints], wu[kMaxPatchPoints], wv[kMaxPatchPoints];
  lp.table->EvaluateBasis(*h, u, v, w, kDerivs ? wu : nullptr, kDerivs ? wv : nullptr);
  const auto cvs = lp.table->GetPatchVertices(*h);
  const auto* pts = lp.points.data();
  vec3 a(0.0), b(0.0), c(0.0);
  for (int k = 0; k < cvs.size(); ++k) {
    const vec3& q = pts[cvs[k]].p;
    a += w[k] * q;
    if constexpr (kDerivs) {
      b += wu[k] * q;
      c += wv[k] * q;
    }
  }
  p = a;
  if constexpr (kDerivs) {
    pu = b;
    pv = c;
  }
  return true;
}

// Unit normal du × dv. Where the tangent plane degenerates (derivatives can
// vanish at corners of end-cap patches) the normal is taken a hair inside
// the face.
vec3 normal_of(const detail::LimitPatches& lp, int ptex, double u, double v, const vec3& pu, const vec3& pv) {
  vec3 n = glm::cross(pu, pv);
  double len = glm::length(n);
  if (!(len > 1e-14 * std::max(1.0, glm::dot(pu, pu) + glm::dot(pv, pv)))) {
    const double s = 1e-7;
    const double uu = u + s * (0.4 - u), vv = v + s * (0.3 - v);
    vec3 p, qu, qv;
    if (eval_core<true>(lp, ptex, uu, vv, p, qu, qv)) {
      n = glm::cross(qu, qv);
      len = glm::length(n);
    }
  }
  return len > 0.0 ? n / len : vec3(0.0);
}

bool eval_point(const detail::LimitPatches& lp, int ptex, double u, double v, vec3* pos, vec3* du, vec3* dv,
                vec3* normal) {
  vec3 p, pu, pv;
  if (!eval_core<true>(lp, ptex, u, v, p, pu, pv)) return false;
  if (pos) *pos = p;
  if (du) *du = pu;
  if (dv) *dv = pv;
  if (normal) *normal = normal_of(lp, ptex, u, v, pu, pv);
  return true;
}

}  // namespace

const detail::LimitPatches& SubdivisionSurface::Impl::patches() const {
  std::call_once(limit_once, [this] {
    auto lp = std::make_unique<detail::LimitPatches>();
    {
      detail::OsdErrorScope scope;
      // A new refiner sharing the base level (no second topology build).
      lp->refiner.reset(
          OpenSubdiv::Far::TopologyRefinerFactory<OpenSubdiv::Far::TopologyDescriptor>::Create(*base));
      if (!lp->refiner) fail(ErrorCode::Internal, "OpenSubdiv could not copy the cage topology: " + scope.message());
      osd::PatchTableFactory::Options po(static_cast<unsigned>(options.isolation_level));
      po.SetPatchPrecision<double>();
      po.useInfSharpPatch = true;
      po.generateVaryingTables = false;
      po.generateVaryingLocalPoints = false;
      po.SetEndCapType(osd::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
      lp->refiner->RefineAdaptive(po.GetRefineAdaptiveOptions());
      lp->table.reset(osd::PatchTableFactory::Create(*lp->refiner, po));
      if (!lp->table) fail(ErrorCode::Internal, "OpenSubdiv could not build the limit patches: " + scope.message());
    }
    const auto& r = *lp->refiner;
    const int nref = r.GetNumVerticesTotal();
    lp->points.resize(static_cast<std::size_t>(nref + lp->table->GetNumLocalPoints()));
    for (std::size_t i = 0; i < cage.positions.size(); ++i) lp->points[i].p = cage.positions[i];
    detail::PrimvarRefiner pr(r);
    detail::OsdPoint* src = lp->points.data();
    for (int l = 1; l <= r.GetMaxLevel(); ++l) {
      detail::OsdPoint* dst = src + r.GetLevel(l - 1).GetNumVertices();
      pr.Interpolate(l, src, dst);
      src = dst;
    }
    // (PatchTable::ComputeLocalPointValues assumes float stencils.)
    if (const auto* st = lp->table->GetLocalPointStencilTable<double>(); st && lp->table->GetNumLocalPoints() > 0)
      st->UpdateValues(lp->points.data(), lp->points.data() + nref);
    lp->map = std::make_unique<osd::PatchMap>(*lp->table);
    limit = std::move(lp);
  });
  return *limit;
}

namespace {

// Checks one query; returns its ptex face, or -1 if it is invalid.
int try_ptex(const SubdivisionSurface::Impl& impl, index_t face, double u, double v, index_t corner) noexcept {
  if (face >= impl.native.size() || !(u >= 0.0 && u <= 1.0 && v >= 0.0 && v <= 1.0)) return -1;
  if (impl.native[face]) {
    if (corner != 0 || (impl.options.scheme == SubdivScheme::Loop && u + v > 1.0 + 1e-12)) return -1;
  } else if (corner >= impl.cage.face_sizes[face]) {
    return -1;
  }
  return impl.ptex_first[face] + static_cast<int>(corner);
}

// Checks one query and returns its ptex face, or throws naming the problem.
int ptex_of(const SubdivisionSurface::Impl& impl, std::size_t i, index_t face, double u, double v,
            index_t corner) {
  const std::size_t nf = impl.cage.face_sizes.size();
  if (face >= nf)
    fail(ErrorCode::DomainError,
         fmt::format("evaluate_limit: face out of range (faces[{}] = {} >= {} faces)", i, face, nf));
  if (!(u >= 0.0 && u <= 1.0 && v >= 0.0 && v <= 1.0))
    fail(ErrorCode::DomainError,
         fmt::format("evaluate_limit: (u, v) must lie in [0, 1]^2 (point {}: u = {}, v = {})", i, u, v));
  const bool native = impl.native[face] != 0;
  if (native && impl.options.scheme == SubdivScheme::Loop && u + v > 1.0 + 1e-12)
    fail(ErrorCode::DomainError,
         fmt::format("evaluate_limit: on a Loop triangle u + v must be <= 1 (point {}: u = {}, v = {})", i, u, v));
  const index_t ncorner = native ? 1 : impl.cage.face_sizes[face];
  if (corner >= ncorner)
    fail(ErrorCode::DomainError,
         fmt::format("evaluate_limit: sub-face corner out of range (point {}: face {} has {} sub-face{}, "
                     "corner = {})",
                     i, face, ncorner, ncorner == 1 ? "" : "s", corner));
  return impl.ptex_first[face] + static_cast<int>(corner);
}

[[noreturn]] void no_patch(std::size_t i, index_t face) {
  fail(ErrorCode::DomainError,
       fmt::format("evaluate_limit: face {} (point {}) has no limit surface (a hole, or a boundary face "
                   "under BoundaryInterpolation::None)",
                   face, i));
}

}  // namespace

LimitSample SubdivisionSurface::evaluate_limit(index_t face, double u, double v, index_t corner) const {
  const int ptex = ptex_of(*impl_, 0, face, u, v, corner);
  LimitSample s;
  if (!eval_point(impl_->patches(), ptex, u, v, &s.position, &s.du, &s.dv, &s.normal)) no_patch(0, face);
  return s;
}

void SubdivisionSurface::evaluate_limit(std::span<const index_t> faces, std::span<const double> u,
                                        std::span<const double> v, const LimitOutput& out,
                                        std::span<const index_t> corners) const {
  const std::size_t n = faces.size();
  auto check_size = [n](std::size_t got, const char* what) {
    if (got != n)
      fail(ErrorCode::InvalidArgument,
           fmt::format("evaluate_limit: {} must have one entry per point ({} entries, {} faces)", what, got, n));
  };
  check_size(u.size(), "u");
  check_size(v.size(), "v");
  if (!corners.empty()) check_size(corners.size(), "corners");
  if (!out.positions.empty()) check_size(out.positions.size(), "out.positions");
  if (!out.du.empty()) check_size(out.du.size(), "out.du");
  if (!out.dv.empty()) check_size(out.dv.size(), "out.dv");
  if (!out.normals.empty()) check_size(out.normals.size(), "out.normals");
  if (n == 0) return;
  const Impl& impl = *impl_;
  const auto& lp = impl.patches();
  // One pass: check and evaluate each point; the first bad point (lowest
  // index, whatever the thread schedule) is reported after the loop.
  constexpr std::size_t kNone = ~std::size_t{0};
  std::atomic<std::size_t> first_bad{kNone};
  auto mark_bad = [&first_bad](std::size_t i) {
    std::size_t cur = first_bad.load(std::memory_order_relaxed);
    while (i < cur && !first_bad.compare_exchange_weak(cur, i, std::memory_order_relaxed)) {
    }
  };
  auto run = [&](auto derivs) {
    constexpr bool kDerivs = decltype(derivs)::value;
    const bool want_p = !out.positions.empty(), want_du = !out.du.empty(), want_dv = !out.dv.empty(),
               want_n = !out.normals.empty();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        const int ptex = try_ptex(impl, faces[i], u[i], v[i], corners.empty() ? 0 : corners[i]);
        vec3 p, pu, pv;
        if (ptex < 0 || !eval_core<kDerivs>(lp, ptex, u[i], v[i], p, pu, pv)) {
          mark_bad(i);
          continue;
        }
        if (want_p) out.positions[i] = p;
        if constexpr (kDerivs) {
          if (want_du) out.du[i] = pu;
          if (want_dv) out.dv[i] = pv;
          if (want_n) out.normals[i] = normal_of(lp, ptex, u[i], v[i], pu, pv);
        }
      }
    });
  };
  if (out.du.empty() && out.dv.empty() && out.normals.empty())
    run(std::false_type{});
  else
    run(std::true_type{});
  if (const std::size_t i = first_bad.load(); i != kNone) {
    (void)ptex_of(impl, i, faces[i], u[i], v[i], corners.empty() ? 0 : corners[i]);  // throws if invalid
    no_patch(i, faces[i]);
  }
}

// --- tessellation ---------------------------------------------------------------

namespace {

struct Sample {
  int ptex;
  double u, v;
};

// Parameter of a point on the boundary of a face, seen from that face: corner
// k of the face, or the point at t/n along its edge k (from corner k to k+1).
class FaceParam {
 public:
  FaceParam(const SubdivisionSurface::Impl& impl, std::size_t face, int n)
      : ptex_(impl.ptex_first[face]),
        size_(static_cast<int>(impl.cage.face_sizes[face])),
        native_(impl.native[face] != 0),
        n_(n) {}

  [[nodiscard]] Sample corner(int k) const {
    if (!native_) return {ptex_ + k, 0.0, 0.0};
    if (size_ == 3) {
      static constexpr double kTri[3][2] = {{0, 0}, {1, 0}, {0, 1}};
      return {ptex_, kTri[k][0], kTri[k][1]};
    }
    static constexpr double kQuad[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    return {ptex_, kQuad[k][0], kQuad[k][1]};
  }

  [[nodiscard]] Sample on_edge(int k, int t) const {
    const double s = static_cast<double>(t) / n_;
    if (native_) {
      if (size_ == 3) {
        switch (k) {
          case 0: return {ptex_, s, 0.0};
          case 1: return {ptex_, 1.0 - s, s};
          default: return {ptex_, 0.0, 1.0 - s};
        }
      }
      switch (k) {
        case 0: return {ptex_, s, 0.0};
        case 1: return {ptex_, 1.0, s};
        case 2: return {ptex_, 1.0 - s, 1.0};
        default: return {ptex_, 0.0, 1.0 - s};
      }
    }
    const int m = n_ / 2;
    if (t <= m) return {ptex_ + k, static_cast<double>(t) / m, 0.0};
    return {ptex_ + (k + 1) % size_, 0.0, static_cast<double>(n_ - t) / m};
  }

 private:
  int ptex_, size_;
  bool native_;
  int n_;
};

}  // namespace

Mesh SubdivisionSurface::tessellate(int per_face) const {
  const Impl& impl = *impl_;
  const auto& cage = impl.cage;
  const std::size_t nf = cage.face_sizes.size();
  if (per_face < 1)
    fail(ErrorCode::InvalidArgument, fmt::format("tessellate: per_face must be >= 1 (got {})", per_face));
  if (per_face > 1024)
    fail(ErrorCode::InvalidArgument, fmt::format("tessellate: per_face must be <= 1024 (got {})", per_face));
  const auto& lp = impl.patches();
  const auto& base = impl.base->GetLevel(0);

  // Faces with a limit surface (not holes, not dropped boundary faces).
  std::vector<unsigned char> active(nf, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const int count = impl.native[f] ? 1 : static_cast<int>(cage.face_sizes[f]);
    bool ok = true;
    for (int k = 0; k < count && ok; ++k) {
      const double c = (impl.native[f] && cage.face_sizes[f] == 3) ? 1.0 / 3.0 : 0.5;
      ok = lp.map->FindPatch(impl.ptex_first[f] + k, c, c) != nullptr;
    }
    active[f] = ok;
    if (ok && !impl.native[f] && per_face % 2 != 0)
      fail(ErrorCode::InvalidArgument,
           fmt::format("tessellate: per_face must be even when the cage has non-native faces (per_face = {}, "
                       "face {} has {} vertices)",
                       per_face, f, cage.face_sizes[f]));
  }

  const int n = per_face;
  constexpr index_t kUnset = ~index_t{0};
  std::vector<Sample> samples;
  std::vector<index_t> vertex_id(cage.positions.size(), kUnset);
  std::vector<index_t> edge_first(static_cast<std::size_t>(base.GetNumEdges()), kUnset);
  Mesh mesh;
  auto add = [&](const Sample& s) {
    samples.push_back(s);
    return static_cast<index_t>(samples.size() - 1);
  };

  std::size_t off = 0;
  std::vector<index_t> grid;
  for (std::size_t f = 0; f < nf; off += cage.face_sizes[f], ++f) {
    if (!active[f]) continue;
    const int size = static_cast<int>(cage.face_sizes[f]);
    const FaceParam fp(impl, f, n);
    const auto fedges = base.GetFaceEdges(static_cast<int>(f));
    auto corner_id = [&](int k) {
      const index_t v = cage.face_indices[off + static_cast<std::size_t>(k)];
      if (vertex_id[v] == kUnset) vertex_id[v] = add(fp.corner(k));
      return vertex_id[v];
    };
    // Point t (0..n) along face edge k, from corner k toward corner k+1.
    auto edge_id = [&](int k, int t) -> index_t {
      if (t == 0) return corner_id(k);
      if (t == n) return corner_id((k + 1) % size);
      const int e = fedges[k];
      const auto ev = base.GetEdgeVertices(e);
      const bool forward = ev[0] == static_cast<int>(cage.face_indices[off + static_cast<std::size_t>(k)]);
      auto& first = edge_first[static_cast<std::size_t>(e)];
      if (first == kUnset) {
        first = static_cast<index_t>(samples.size());
        for (int s = 1; s < n; ++s) samples.push_back(fp.on_edge(k, forward ? s : n - s));
      }
      return first + static_cast<index_t>((forward ? t : n - t) - 1);
    };
    auto quad = [&](index_t a, index_t b, index_t c, index_t d) {
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
    };
    const int ptex = impl.ptex_first[f];
    if (impl.native[f] && size == 4) {
      const int w = n + 1;
      grid.assign(static_cast<std::size_t>(w * w), kUnset);
      auto g = [&](int i, int j) -> index_t& { return grid[static_cast<std::size_t>(j * w + i)]; };
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          index_t id;
          if (j == 0) id = edge_id(0, i);
          else if (i == n) id = edge_id(1, j);
          else if (j == n) id = edge_id(2, n - i);
          else if (i == 0) id = edge_id(3, n - j);
          else id = add({ptex, static_cast<double>(i) / n, static_cast<double>(j) / n});
          g(i, j) = id;
        }
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) quad(g(i, j), g(i + 1, j), g(i + 1, j + 1), g(i, j + 1));
    } else if (impl.native[f]) {  // Loop triangle
      const int w = n + 1;
      grid.assign(static_cast<std::size_t>(w * w), kUnset);
      auto g = [&](int i, int j) -> index_t& { return grid[static_cast<std::size_t>(j * w + i)]; };
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i + j <= n; ++i) {
          index_t id;
          if (j == 0) id = edge_id(0, i);
          else if (i + j == n) id = edge_id(1, j);
          else if (i == 0) id = edge_id(2, n - j);
          else id = add({ptex, static_cast<double>(i) / n, static_cast<double>(j) / n});
          g(i, j) = id;
        }
      for (int j = 0; j < n; ++j)
        for (int i = 0; i + j < n; ++i) {
          mesh.triangles.push_back({g(i, j), g(i + 1, j), g(i, j + 1)});
          if (i + j + 1 < n) mesh.triangles.push_back({g(i + 1, j), g(i + 1, j + 1), g(i, j + 1)});
        }
    } else {
      // n-gon: one quad sub-face per corner with m = n / 2 segments a side;
      // the spokes (edge midpoint -> centre) are shared by adjacent sub-faces.
      const int m = n / 2;
      const index_t centre = add({ptex, 1.0, 1.0});
      std::vector<index_t> spoke_first(static_cast<std::size_t>(size));
      for (int k = 0; k < size; ++k) {
        spoke_first[static_cast<std::size_t>(k)] = static_cast<index_t>(samples.size());
        for (int s = 1; s < m; ++s) samples.push_back({ptex + k, 1.0, static_cast<double>(s) / m});
      }
      // Point s (0..m) of spoke k, from the midpoint of edge k to the centre.
      auto spoke_id = [&](int k, int s) -> index_t {
        if (s == 0) return edge_id(k, m);
        if (s == m) return centre;
        return spoke_first[static_cast<std::size_t>(k)] + static_cast<index_t>(s - 1);
      };
      const int w = m + 1;
      for (int k = 0; k < size; ++k) {
        const int prev = (k + size - 1) % size;
        grid.assign(static_cast<std::size_t>(w * w), kUnset);
        auto g = [&](int i, int j) -> index_t& { return grid[static_cast<std::size_t>(j * w + i)]; };
        for (int j = 0; j <= m; ++j)
          for (int i = 0; i <= m; ++i) {
            index_t id;
            if (j == 0) id = edge_id(k, i);
            else if (i == 0) id = edge_id(prev, n - j);
            else if (i == m) id = spoke_id(k, j);
            else if (j == m) id = spoke_id(prev, i);
            else id = add({ptex + k, static_cast<double>(i) / m, static_cast<double>(j) / m});
            g(i, j) = id;
          }
        for (int j = 0; j < m; ++j)
          for (int i = 0; i < m; ++i) quad(g(i, j), g(i + 1, j), g(i + 1, j + 1), g(i, j + 1));
      }
    }
  }

  const std::size_t ns = samples.size();
  mesh.positions.resize(ns);
  mesh.normals.resize(ns);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ns, 512), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const Sample& s = samples[i];
      const bool ok = eval_point(lp, s.ptex, s.u, s.v, &mesh.positions[i], nullptr, nullptr, &mesh.normals[i]);
      LIBGEOM_ASSERT(ok, "tessellation sample outside the limit patches");
    }
  });
  return mesh;
}

}  // namespace geom
