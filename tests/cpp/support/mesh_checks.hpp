#pragma once
// The mesh checks most tessellation and generator tests start with.
#include <geom/mesh/check.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "support/test_support.hpp"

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

/// check_mesh, then CHECK closed, edge- and vertex-manifold, oriented and
/// outward (the summary is printed on failure); returns the report for
/// further checks.
inline geom::MeshReport check_closed_outward(const geom::Mesh& m, bool self_intersections) {
  geom::CheckOptions o;
  o.self_intersections = self_intersections;
  const geom::MeshReport r = geom::check_mesh(m, o);
  INFO(r.summary());
  CHECK(r.closed);
  CHECK(r.edge_manifold);
  CHECK(r.vertex_manifold);
  CHECK(r.oriented);
  CHECK(r.outward);
  return r;
}

}  // namespace test
