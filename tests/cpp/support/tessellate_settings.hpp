#pragma once
// Settings shared by the feature and adaptive tessellation tests.
#include <geom/tessellate/tessellate.hpp>

namespace test {

/// Tessellation settings of the feature and adaptive tests: a cell, bounds,
/// the feature mode and max_error (0: no coarsening).
inline geom::TessellateSettings tessellate_settings(double cell, const geom::Box3& bounds, bool features,
                                                    double max_error = 0.0) {
  geom::TessellateSettings s;
  s.cell = cell;
  s.bounds = bounds;
  s.features = features;
  s.max_error = max_error;
  return s;
}

}  // namespace test
