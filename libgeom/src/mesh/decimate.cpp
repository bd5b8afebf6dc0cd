#include <geom/mesh/decimate.hpp>

#include <cmath>
#include <limits>
#include <string>

#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <OpenMesh/Tools/Decimater/Observer.hh>

#include <geom/core/error.hpp>
#include <geom/mesh/mesh_ops.hpp>
#include <geom/mesh/openmesh.hpp>

#include "topology_impl.hpp"
#include "core/format_impl.hpp"

namespace geom {

namespace {

class ProgressObserver : public OpenMesh::Decimater::Observer {
 public:
  ProgressObserver(ProgressReporter& rep, std::size_t total)
      : Observer(std::max<std::size_t>(1, total / 100)), rep_(rep), total_(total) {}
  void notify(std::size_t step) override {
    try {
      rep_.update(total_ ? std::min(1.0, static_cast<double>(step) / static_cast<double>(total_)) : 1.0);
    } catch (const Error&) {
      aborted_ = true;
    }
  }
  bool abort() const override { return aborted_ || rep_.cancelled(); }
  bool aborted() const { return aborted_ || rep_.cancelled(); }

 private:
  ProgressReporter& rep_;
  std::size_t total_;
  bool aborted_ = false;
};

}  // namespace

Mesh decimate(const Mesh& mesh, const DecimateOptions& options) {
  if (!(options.max_error >= 0.0))
    throw Error(ErrorCode::InvalidArgument, "decimate: max_error must be >= 0 (max_error=" +
                                                detail::num(options.max_error) + ")");
  if (!(options.max_normal_deviation > 0.0 && options.max_normal_deviation <= 180.0))
    throw Error(ErrorCode::InvalidArgument,
                "decimate: max_normal_deviation must be in (0, 180] degrees (max_normal_deviation=" +
                    detail::num(options.max_normal_deviation) + ")");
  ProgressReporter rep(options.progress, options.cancel);
  rep.phase("decimate", 0.0, 1.0);
  TriMesh om = to_openmesh(mesh);
  if (options.preserve_boundary)
    for (const auto vh : om.vertices())
      if (om.is_boundary(vh)) om.status(vh).set_locked(true);
  using Decimater = OpenMesh::Decimater::DecimaterT<TriMesh>;
  Decimater dec(om);
  OpenMesh::Decimater::ModQuadricT<TriMesh>::Handle quadric;
  OpenMesh::Decimater::ModNormalFlippingT<TriMesh>::Handle flipping;
  dec.add(quadric);
  dec.add(flipping);
  // The quadric error is a squared distance.
  if (std::isfinite(options.max_error))
    dec.module(quadric).set_max_err(options.max_error * options.max_error);
  else
    dec.module(quadric).unset_max_err();
  dec.module(flipping).set_max_normal_deviation(options.max_normal_deviation);
  dec.initialize();
  const std::size_t n0 = om.n_faces();
  ProgressObserver obs(rep, n0 > options.target_triangles ? (n0 - options.target_triangles) / 2 : 0);
  dec.set_observer(&obs);
  if (options.target_triangles > 0)
    dec.decimate_to_faces(0, options.target_triangles);
  else
    dec.decimate(0);
  dec.set_observer(nullptr);
  if (obs.aborted()) throw Error(ErrorCode::Cancelled, "decimate: cancelled");
  om.garbage_collection();
  Mesh out = from_openmesh(om, false, false);
  if (mesh.has_normals()) out.normals = vertex_normals(out);
  rep.finish();
  return out;
}

Mesh smooth(const Mesh& mesh, const SmoothOptions& options) {
  mesh.validate();
  if (options.iterations < 0)
    throw Error(ErrorCode::InvalidArgument, "smooth: iterations must be >= 0 (iterations=" +
                                                std::to_string(options.iterations) + ")");
  if (!(options.lambda > 0.0 && options.lambda <= 1.0))
    throw Error(ErrorCode::InvalidArgument, "smooth: lambda must be in (0, 1] (lambda=" +
                                                detail::num(options.lambda) + ")");
  if (options.method == SmoothMethod::Taubin && !(options.mu < -options.lambda))
    throw Error(ErrorCode::InvalidArgument,
                "smooth: Taubin needs mu < -lambda (mu=" + detail::num(options.mu) +
                    ", lambda=" + detail::num(options.lambda) + ")");
  const std::size_t n = mesh.positions.size();
  const detail::EdgeTable et = detail::build_edges(mesh);
  // Neighbour lists (CSR) and boundary flags from the edge table.
  std::vector<std::size_t> start(n + 1, 0);
  for (std::size_t e = 0; e < et.size(); ++e) {
    ++start[et.lo[e] + 1];
    ++start[et.hi[e] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<index_t> nb(start[n]);
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  std::vector<char> fixed(n, 0);
  for (std::size_t e = 0; e < et.size(); ++e) {
    nb[fill[et.lo[e]]++] = et.hi[e];
    nb[fill[et.hi[e]]++] = et.lo[e];
    if (options.preserve_boundary && et.count(e) != 2) fixed[et.lo[e]] = fixed[et.hi[e]] = 1;
  }
  Mesh out = mesh;
  std::vector<vec3> next(n);
  const auto step = [&](double factor) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t b = start[i], e = start[i + 1];
      if (fixed[i] || b == e) {
        next[i] = out.positions[i];
        continue;
      }
      vec3 avg(0.0);
      for (std::size_t k = b; k < e; ++k) avg += out.positions[nb[k]];
      avg /= static_cast<double>(e - b);
      next[i] = out.positions[i] + factor * (avg - out.positions[i]);
    }
    out.positions.swap(next);
  };
  for (int it = 0; it < options.iterations; ++it) {
    step(options.lambda);
    if (options.method == SmoothMethod::Taubin) step(options.mu);
  }
  if (mesh.has_normals()) out.normals = vertex_normals(out);
  return out;
}

}  // namespace geom
