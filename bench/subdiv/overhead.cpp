// Overhead of libgeom's SubdivisionSurface over calling OpenSubdiv directly,
// on the same cage, in the same process:
//  1. uniform refinement of a ~10k-face cage to level 3 (topology + double
//     positions + the face list of the last level), from the cage arrays;
//  2. limit evaluation (position + both derivatives) of 1M points through
//     the patch table (the table is built once, outside the timing), with
//     one thread and with all threads (TBB in both).
// Prints a table; the best of several runs (alternating order) is reported.
//
// Usage: bench_subdiv_overhead [--faces-per-side N] [--points N] [--runs N]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <opensubdiv/far/patchMap.h>
#include <opensubdiv/far/patchTable.h>
#include <opensubdiv/far/patchTableFactory.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/ptexIndices.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <geom/subdiv/subdivision_surface.hpp>

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;
using geom::index_t;
using geom::vec3;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The fastest run: on a shared machine the other runs measure the
// neighbours' load rather than the code.
double best(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

// A cube with every face split into n×n quads, pushed toward a sphere with
// some noise: 6 n^2 quads, 8 extraordinary (valence 3) vertices.
geom::SubdivCage sphere_cage(int n) {
  geom::SubdivCage c;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> noise(-0.02, 0.02);
  auto key = [n](int x, int y, int z) { return (static_cast<long>(x) * (n + 1) + y) * (n + 1) + z; };
  std::vector<long> ids(static_cast<std::size_t>((n + 1) * (n + 1) * (n + 1)), -1);
  auto vertex = [&](int x, int y, int z) {
    long& id = ids[static_cast<std::size_t>(key(x, y, z))];
    if (id < 0) {
      vec3 p(2.0 * x / n - 1, 2.0 * y / n - 1, 2.0 * z / n - 1);
      p = glm::normalize(p) * (1.0 + noise(rng));
      id = static_cast<long>(c.positions.size());
      c.positions.push_back(p);
    }
    return static_cast<index_t>(id);
  };
  // Each face of the cube: origin, two axes, outward orientation.
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          int q[4][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j + 1}};
          if (side == 0) std::swap(q[1], q[3]);
          c.face_sizes.push_back(4);
          for (auto& ij : q) {
            int xyz[3];
            xyz[axis] = side * n;
            xyz[u] = ij[0];
            xyz[v] = ij[1];
            c.face_indices.push_back(vertex(xyz[0], xyz[1], xyz[2]));
          }
        }
    }
  return c;
}

struct P3 {
  vec3 p{0.0};
  void Clear(void* = nullptr) { p = vec3(0.0); }
  void AddWithWeight(const P3& s, double w) { p += w * s.p; }
};

Far::TopologyRefiner* direct_refiner(const geom::SubdivCage& c) {
  Far::TopologyDescriptor d;
  d.numVertices = static_cast<int>(c.positions.size());
  d.numFaces = static_cast<int>(c.face_sizes.size());
  d.numVertsPerFace = reinterpret_cast<const int*>(c.face_sizes.data());
  d.vertIndicesPerFace = reinterpret_cast<const int*>(c.face_indices.data());
  Sdc::Options o;
  o.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
  o.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_CORNERS_PLUS1);
  return Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(
      d, Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Options(Sdc::SCHEME_CATMARK, o));
}

// The direct OpenSubdiv version of refine_polygons(level).
std::size_t direct_refine(const geom::SubdivCage& c, int level, std::vector<vec3>& out_pos,
                          std::vector<index_t>& out_sizes, std::vector<index_t>& out_idx) {
  std::unique_ptr<Far::TopologyRefiner> r(direct_refiner(c));
  r->RefineUniform(Far::TopologyRefiner::UniformOptions(level));
  std::vector<P3> src(c.positions.size()), dst;
  for (std::size_t i = 0; i < src.size(); ++i) src[i].p = c.positions[i];
  Far::PrimvarRefinerReal<double> pr(*r);
  for (int l = 1; l <= level; ++l) {
    dst.resize(static_cast<std::size_t>(r->GetLevel(l).GetNumVertices()));
    P3* d = dst.data();
    pr.Interpolate(l, src.data(), d);
    std::swap(src, dst);
  }
  out_pos.resize(src.size());
  for (std::size_t i = 0; i < src.size(); ++i) out_pos[i] = src[i].p;
  const auto& lv = r->GetLevel(level);
  out_sizes.clear();
  out_idx.clear();
  out_sizes.reserve(static_cast<std::size_t>(lv.GetNumFaces()));
  out_idx.reserve(static_cast<std::size_t>(lv.GetNumFaces()) * 4);
  for (int f = 0; f < lv.GetNumFaces(); ++f) {
    const auto fv = lv.GetFaceVertices(f);
    out_sizes.push_back(static_cast<index_t>(fv.size()));
    for (int k = 0; k < fv.size(); ++k) out_idx.push_back(static_cast<index_t>(fv[k]));
  }
  return out_sizes.size();
}

// The direct OpenSubdiv limit evaluator with the options libgeom uses.
struct DirectLimit {
  std::unique_ptr<Far::TopologyRefiner> refiner;
  std::unique_ptr<Far::PatchTable> table;
  std::unique_ptr<Far::PatchMap> map;
  std::vector<P3> points;

  explicit DirectLimit(const geom::SubdivCage& c) : refiner(direct_refiner(c)) {
    Far::PatchTableFactory::Options po(6);
    po.SetPatchPrecision<double>();
    po.useInfSharpPatch = true;
    po.generateVaryingTables = false;
    po.generateVaryingLocalPoints = false;
    po.SetEndCapType(Far::PatchTableFactory::Options::ENDCAP_GREGORY_BASIS);
    refiner->RefineAdaptive(po.GetRefineAdaptiveOptions());
    table.reset(Far::PatchTableFactory::Create(*refiner, po));
    const int nref = refiner->GetNumVerticesTotal();
    points.resize(static_cast<std::size_t>(nref + table->GetNumLocalPoints()));
    for (std::size_t i = 0; i < c.positions.size(); ++i) points[i].p = c.positions[i];
    Far::PrimvarRefinerReal<double> pr(*refiner);
    P3* src = points.data();
    for (int l = 1; l <= refiner->GetMaxLevel(); ++l) {
      P3* dst = src + refiner->GetLevel(l - 1).GetNumVertices();
      pr.Interpolate(l, src, dst);
      src = dst;
    }
    if (table->GetNumLocalPoints() > 0)
      table->GetLocalPointStencilTable<double>()->UpdateValues(points.data(), points.data() + nref);
    map = std::make_unique<Far::PatchMap>(*table);
  }

  void evaluate(const std::vector<int>& ptex, const std::vector<double>& u, const std::vector<double>& v,
                std::vector<vec3>& p, std::vector<vec3>& du, std::vector<vec3>& dv) const {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, ptex.size(), 1024),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        double w[32], wu[32], wv[32];
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const auto* h = map->FindPatch(ptex[i], u[i], v[i]);
                          table->EvaluateBasis(*h, u[i], v[i], w, wu, wv);
                          const auto cvs = table->GetPatchVertices(*h);
                          vec3 a(0.0), b(0.0), c(0.0);
                          for (int k = 0; k < cvs.size(); ++k) {
                            const vec3& q = points[static_cast<std::size_t>(cvs[k])].p;
                            a += w[k] * q;
                            b += wu[k] * q;
                            c += wv[k] * q;
                          }
                          p[i] = a;
                          du[i] = b;
                          dv[i] = c;
                        }
                      });
  }
};

struct Row {
  std::string task;
  double libgeom, direct;
};

}  // namespace

int main(int argc, char** argv) {
  int n = 41, runs = 7;
  std::size_t npoints = 1000000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--faces-per-side")) n = std::atoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--points")) npoints = static_cast<std::size_t>(std::atol(argv[i + 1]));
    else if (!std::strcmp(argv[i], "--runs")) runs = std::atoi(argv[i + 1]);
  }
  const geom::SubdivCage cage = sphere_cage(n);
  std::printf("cage: %zu vertices, %zu quads (8 extraordinary vertices); %zu limit points; best of %d runs (ABBA order)\n",
              cage.num_vertices(), cage.num_faces(), npoints, 2 * runs);
  std::vector<Row> rows;

  // 1. Uniform refinement to level 3 from the cage arrays.
  {
    std::vector<double> tl, td;
    std::size_t faces_l = 0, faces_d = 0;
    // Alternate the order (ABBA) so that neither side always runs on a warm
    // or a cold allocator.
    for (int r = 0; r < 2 * runs; ++r) {
      auto run_libgeom = [&] {
        const double t0 = now();
        const geom::SubdivisionSurface s(cage);
        const geom::PolygonMesh pm = s.refine_polygons(3);
        tl.push_back(now() - t0);
        faces_l = pm.num_faces();
      };
      auto run_direct = [&] {
        std::vector<vec3> pos;
        std::vector<index_t> sizes, idx;
        const double t0 = now();
        faces_d = direct_refine(cage, 3, pos, sizes, idx);
        td.push_back(now() - t0);
      };
      if (r % 4 == 0 || r % 4 == 3) {
        run_libgeom();
        run_direct();
      } else {
        run_direct();
        run_libgeom();
      }
    }
    if (faces_l != faces_d) {
      std::fprintf(stderr, "face counts differ: %zu vs %zu\n", faces_l, faces_d);
      return 1;
    }
    rows.push_back({"refine to level 3 (" + std::to_string(faces_l) + " quads)", best(tl), best(td)});
    std::vector<double> tt;
    for (int r = 0; r < runs; ++r) {
      const double t0 = now();
      const geom::Mesh m = geom::SubdivisionSurface(cage).refine(3);
      tt.push_back(now() - t0);
    }
    rows.push_back({"  (refine to a triangle Mesh, for reference)", best(tt), 0.0});
  }

  // 2. Limit evaluation of random points.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<index_t> faces(npoints);
  std::vector<int> ptex(npoints);
  std::vector<double> u(npoints), v(npoints);
  for (std::size_t i = 0; i < npoints; ++i) {
    faces[i] = static_cast<index_t>(rng() % cage.num_faces());
    ptex[i] = static_cast<int>(faces[i]);  // all quads: ptex face == face
    u[i] = uni(rng);
    v[i] = uni(rng);
  }
  {
    double t0 = now();
    const geom::SubdivisionSurface s(cage);
    (void)s.evaluate_limit(0, 0.5, 0.5);  // builds the patch table
    const double build_l = now() - t0;
    t0 = now();
    const DirectLimit d(cage);
    const double build_d = now() - t0;
    (void)s.evaluate_limit(0, 0.5, 0.5);
    rows.push_back({"limit patch table build", build_l, build_d});
    std::vector<vec3> pl(npoints), dul(npoints), dvl(npoints), pd(npoints), dud(npoints), dvd(npoints);
    for (int threads : {1, static_cast<int>(tbb::this_task_arena::max_concurrency())}) {
      tbb::task_arena arena(threads);
      std::vector<double> tl, td;
      arena.execute([&] {
        for (int r = 0; r < 2 * runs; ++r) {
          auto run_libgeom = [&] {
            const double t1 = now();
            s.evaluate_limit(faces, u, v, {pl, dul, dvl});
            tl.push_back(now() - t1);
          };
          auto run_direct = [&] {
            const double t1 = now();
            d.evaluate(ptex, u, v, pd, dud, dvd);
            td.push_back(now() - t1);
          };
          if (r % 4 == 0 || r % 4 == 3) {
            run_libgeom();
            run_direct();
          } else {
            run_direct();
            run_libgeom();
          }
        }
      });
      double diff = 0.0;
      for (std::size_t i = 0; i < npoints; ++i) diff = std::max(diff, glm::length(pl[i] - pd[i]));
      if (diff > 1e-12) {
        std::fprintf(stderr, "limit points differ by %g\n", diff);
        return 1;
      }
      rows.push_back({"limit eval, " + std::to_string(npoints) + " points, " + std::to_string(threads) + " thread" +
                          (threads == 1 ? "" : "s"),
                      best(tl), best(td)});
    }
  }

  std::printf("%-48s %12s %12s %10s\n", "task", "libgeom [s]", "OpenSubdiv [s]", "overhead");
  for (const Row& r : rows) {
    if (r.direct > 0)
      std::printf("%-48s %12.4f %12.4f %9.1f%%\n", r.task.c_str(), r.libgeom, r.direct,
                  100.0 * (r.libgeom - r.direct) / r.direct);
    else
      std::printf("%-48s %12.4f %12s %10s\n", r.task.c_str(), r.libgeom, "-", "-");
  }
  return 0;
}
