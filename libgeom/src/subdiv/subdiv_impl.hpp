#pragma once
// Private: the OpenSubdiv objects behind geom::SubdivisionSurface.

#include <memory>
#include <mutex>
#include <vector>

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTable.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyRefiner.h>

#include <geom/subdiv/subdivision_surface.hpp>

namespace geom {

namespace osd = OpenSubdiv::Far;

namespace detail {

/// A point as OpenSubdiv's primvar templates want it (Clear, AddWithWeight).
struct OsdPoint {
  vec3 p{0.0};
  void Clear(void* = nullptr) noexcept { p = vec3(0.0); }
  void AddWithWeight(const OsdPoint& src, double w) noexcept { p += w * src.p; }
};
struct OsdUv {
  vec2 p{0.0};
  void Clear(void* = nullptr) noexcept { p = vec2(0.0); }
  void AddWithWeight(const OsdUv& src, double w) noexcept { p += w * src.p; }
};

using PrimvarRefiner = osd::PrimvarRefinerReal<double>;

/// Patches of the limit surface: an adaptively refined topology, its patch
/// table and the positions of every patch control point (refined vertices of
/// all levels, then the local points of end caps).
struct LimitPatches {
  std::unique_ptr<osd::TopologyRefiner> refiner;
  std::unique_ptr<osd::PatchTable> table;
  std::unique_ptr<osd::PatchMap> map;
  std::vector<OsdPoint> points;
};

/// Runs an OpenSubdiv call with its error and warning callbacks captured
/// (the library must not print); returns the last error message, if any.
class OsdErrorScope {
 public:
  OsdErrorScope();
  ~OsdErrorScope();
  OsdErrorScope(const OsdErrorScope&) = delete;
  OsdErrorScope& operator=(const OsdErrorScope&) = delete;
  [[nodiscard]] std::string message() const;
};

}  // namespace detail

struct SubdivisionSurface::Impl {
  SubdivCage cage;
  SubdivOptions options;
  // Arrays handed to OpenSubdiv's TopologyDescriptor.
  std::vector<int> crease_pairs, corner_vertices, hole_faces;
  std::vector<float> crease_weights, corner_weights;
  std::unique_ptr<osd::TopologyRefiner> base;  // unrefined, for topology queries
  std::vector<int> ptex_first;                 // first ptex face of each face
  std::vector<unsigned char> native;           // face is a single patch
  int num_ptex = 0;
  int semi_sharp_levels = 0;  // levels until every semi-sharp tag has decayed

  mutable std::once_flag limit_once;
  mutable std::unique_ptr<detail::LimitPatches> limit;

  /// A new, unrefined TopologyRefiner over the cage.
  /// @throws Error(InvalidTopology) if OpenSubdiv rejects the cage.
  [[nodiscard]] std::unique_ptr<osd::TopologyRefiner> create_refiner() const;
  /// Limit patches, built on first use.
  [[nodiscard]] const detail::LimitPatches& patches() const;
};

}  // namespace geom
