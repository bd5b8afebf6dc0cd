// SubdivisionSurface::regular_patches: the regular part of a Catmull-Clark
// surface as bicubic B-spline patches (built only with the surface module).
#include <geom/subdiv/subdivision_surface.hpp>

#ifdef LIBGEOM_HAS_surface

#include <algorithm>

#include <opensubdiv/far/patchDescriptor.h>

#include <geom/core/error.hpp>

#include "subdiv_impl.hpp"

namespace geom {

std::vector<RegularPatch> SubdivisionSurface::regular_patches() const {
  std::vector<RegularPatch> out;
  const Impl& impl = *impl_;
  if (impl.options.scheme != SubdivScheme::CatmullClark) return out;
  // ptex face -> cage face, for the native (quad) faces.
  std::vector<int> face_of(static_cast<std::size_t>(impl.num_ptex), -1);
  for (std::size_t f = 0; f < impl.native.size(); ++f)
    if (impl.native[f]) face_of[static_cast<std::size_t>(impl.ptex_first[f])] = static_cast<int>(f);
  const auto& lp = impl.patches();
  const auto& table = *lp.table;
  // Uniform knots: the domain [knots[3], knots[4]] = [0, 1] is the face.
  BSplineSurface::Spec spec;
  spec.knots_u = {-3, -2, -1, 0, 1, 2, 3, 4};
  spec.knots_v = spec.knots_u;
  for (int a = 0; a < table.GetNumPatchArrays(); ++a) {
    if (table.GetPatchArrayDescriptor(a).GetType() != OpenSubdiv::Far::PatchDescriptor::REGULAR) continue;
    for (int k = 0; k < table.GetNumPatches(a); ++k) {
      const auto param = table.GetPatchParam(a, k);
      // A whole face (depth 0), regular, without a boundary or sharp edge.
      if (param.GetDepth() != 0 || !param.IsRegular() || param.GetBoundary() != 0) continue;
      const int face = face_of[static_cast<std::size_t>(param.GetFaceId())];
      if (face < 0) continue;
      const auto cvs = table.GetPatchVertices(a, k);
      LIBGEOM_ASSERT(cvs.size() == 16, "a regular patch has 16 control points");
      // OpenSubdiv orders them in rows of constant v: cv[4 j + i], i along u.
      std::vector<vec3> grid(16);
      for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
          grid[static_cast<std::size_t>(i * 4 + j)] = lp.points[static_cast<std::size_t>(cvs[4 * j + i])].p;
      out.push_back({static_cast<index_t>(face), BSplineSurface(std::move(grid), 4, 4, spec)});
    }
  }
  std::sort(out.begin(), out.end(), [](const RegularPatch& x, const RegularPatch& y) { return x.face < y.face; });
  return out;
}

}  // namespace geom

#endif
