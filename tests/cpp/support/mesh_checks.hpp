#pragma once
// The mesh checks most tessellation and generator tests start with.
#include <geom/mesh/check.hpp>

#include "support/test_support.hpp"

namespace test {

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
