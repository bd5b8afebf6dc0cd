#include <geom/render/render_solid.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <geom/core/error.hpp>
#include <geom/implicit/query.hpp>
#include <geom/implicit/tape.hpp>

namespace geom {

namespace {

// One thread's evaluators over one (possibly shortened) tape.
class SolidRay {
 public:
  SolidRay(const Tape& tape, double tolerance, double coarse)
      : interval_(tape), point_(tape), gradient_(tape), tol_(tolerance), coarse_(coarse) {}

  bool cast(const Ray& ray, double t0, double t1, SurfaceHit& hit) {
    if (!(t0 <= t1)) return false;
    const auto at = [&](double t) { return ray.origin + t * ray.direction; };
    stack_.clear();
    stack_.push_back({t0, t1});
    double found = std::numeric_limits<double>::quiet_NaN();
    // Each step either drops a segment or halves it; the number of steps is
    // bounded by the depth log2((t1 - t0) / tol) times the few segments per
    // level that can hold zeros, but a hard cap keeps grazing rays cheap.
    for (int steps = 0; !stack_.empty() && steps < 20000; ++steps) {
      const Seg g = stack_.back();
      stack_.pop_back();
      const vec3 pa = at(g.a), pb = at(g.b);
      const Interval v = interval_.eval(Interval(std::min(pa.x, pb.x), std::max(pa.x, pb.x)),
                                        Interval(std::min(pa.y, pb.y), std::max(pa.y, pb.y)),
                                        Interval(std::min(pa.z, pb.z), std::max(pa.z, pb.z)));
      if (v.lo > 0.0) continue;  // no surface, outside
      if (v.hi < 0.0) {          // inside all along: the surface is at its start
        found = g.a;
        break;
      }
      const double len = g.b - g.a;
      if (len > coarse_) {
        const double m = 0.5 * (g.a + g.b);
        stack_.push_back({m, g.b});
        stack_.push_back({g.a, m});
        continue;
      }
      const double fa = point_.eval(pa), fb = point_.eval(pb);
      if (fa <= 0.0) {
        found = g.a;
        break;
      }
      if (fb <= 0.0) {
        found = refine(ray, g.a, g.b, fa);
        break;
      }
      // Both ends outside, the enclosure touches zero: a thin feature or a
      // near miss. Keep halving down to the tolerance; at that size accept a
      // tangent touch when the field is within tolerance of zero.
      if (len > tol_) {
        const double m = 0.5 * (g.a + g.b);
        stack_.push_back({m, g.b});
        stack_.push_back({g.a, m});
        continue;
      }
      double fm = 0.0;
      const vec3 gr = gradient_.gradient(at(0.5 * (g.a + g.b)), &fm);
      const double gl = glm::length(gr);
      if (std::fabs(fm) <= 2.0 * tol_ * (gl > 0.0 ? gl : 1.0)) {
        found = 0.5 * (g.a + g.b);
        break;
      }
    }
    if (!std::isfinite(found)) return false;
    hit.t = found;
    const vec3 grad = gradient_.gradient(at(found));
    const double gl = glm::length(grad);
    hit.normal = gl > 0.0 && std::isfinite(gl) ? grad / gl : -ray.direction;
    return true;
  }

 private:
  struct Seg {
    double a, b;
  };

  // Bisection on [a, b] with f(a) > 0 >= f(b), down to the tolerance.
  double refine(const Ray& ray, double a, double b, double fa) {
    (void)fa;
    for (int i = 0; i < 80 && b - a > tol_; ++i) {
      const double m = 0.5 * (a + b);
      if (point_.eval(ray.origin + m * ray.direction) > 0.0)
        a = m;
      else
        b = m;
    }
    return 0.5 * (a + b);
  }

  IntervalEvaluator interval_;
  PointEvaluator point_;
  GradientEvaluator gradient_;
  double tol_, coarse_;
  std::vector<Seg> stack_;
};

}  // namespace

HitFunctionFactory solid_hits(const Solid& solid, const Box3& bounds, double tolerance) {
  if (bounds.is_empty() || !bounds.is_finite())
    throw Error(ErrorCode::InvalidArgument, "solid_hits: bounds must be finite and not empty");
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    throw Error(ErrorCode::InvalidArgument,
                "solid_hits: tolerance must be positive (got " + std::to_string(tolerance) + ")");
  const Tape tape = compile(solid.field());
  const double diag = std::max(bounds.diagonal(), 1e-300);
  // Below this length a segment is resolved by point evaluations: about a
  // thousandth of the object, i.e. below a pixel of a typical preview.
  const double coarse = std::max(1e-3 * diag, tolerance);
  return [tape, tolerance, coarse](const Box3& region) -> HitFunction {
    const Tape t = region.is_empty() || !region.is_finite() ? tape : simplify(tape, region);
    auto ray = std::make_shared<SolidRay>(t, tolerance, coarse);
    return [ray](const Ray& r, double t0, double t1, SurfaceHit& h) { return ray->cast(r, t0, t1, h); };
  };
}

Box3 render_bounds(const Solid& solid) {
  const SolidBounds b = solid_bounds(solid);
  if (!b.bounded)
    throw Error(ErrorCode::InvalidArgument,
                "render: the solid must be bounded (its field is negative out to the search limit)");
  return b.box;
}

Image render(const Solid& solid, const Camera& camera, const RenderSettings& settings) {
  settings.validate();
  const Box3 b = render_bounds(solid);
  if (b.is_empty()) {
    // Nothing to hit: the background alone (render_hits needs a box).
    return render(Mesh{}, camera, settings);
  }
  return render_hits(solid_hits(solid, b, settings.hit_tolerance * std::max(b.diagonal(), 1e-300)), b,
                     camera, settings);
}

Image render(const Solid& solid, const RenderSettings& settings, View view, Projection projection) {
  settings.validate();
  Box3 b = render_bounds(solid);
  const Box3 frame = b.is_empty() ? Box3(vec3(-1.0), vec3(1.0)) : b;
  const Camera cam = Camera::framing(frame, view, projection,
                                     static_cast<double>(settings.width) / settings.height);
  return render(solid, cam, settings);
}

}  // namespace geom
