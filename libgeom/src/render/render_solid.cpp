#include <geom/render/render_solid.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <geom/core/error.hpp>
#include <geom/implicit/query.hpp>
#include <geom/implicit/tape.hpp>
#include "core/format_impl.hpp"

namespace geom {

namespace {

// One thread's evaluators over one (possibly shortened) tape.
class SolidRay {
 public:
  SolidRay(const Tape& tape, double tolerance, double coarse)
      : interval_(tape), point_(tape), gradient_(tape), tol_(tolerance), coarse_(coarse) {
    pts_.resize(kSamples);
    vals_.resize(kSamples);
  }

  bool cast(const Ray& ray, double t0, double t1, SurfaceHit& hit) {
    if (!(t0 <= t1)) return false;
    const auto at = [&](double t) { return ray.origin + t * ray.direction; };
    stack_.clear();
    const double f0 = point_.eval(at(t0));
    if (f0 <= 0.0) return finish(ray, t0, hit);
    if (f0 < coarse_) {
      // The ray starts next to the surface (a shadow ray): intervals cannot
      // separate it from the surface there, so start with short segments
      // that double in length, front ones on top of the stack.
      std::vector<Seg>& segs = scratch_;
      segs.clear();
      double a = t0, len = coarse_;
      while (a < t1) {
        const double b = std::min(t1, a + len);
        segs.push_back({a, b});
        a = b;
        len *= 2.0;
      }
      stack_.assign(segs.rbegin(), segs.rend());
    } else {
      stack_.push_back({t0, t1});
    }
    for (int steps = 0; !stack_.empty() && steps < 4096; ++steps) {
      const Seg g = stack_.back();
      stack_.pop_back();
      const vec3 pa = at(g.a), pb = at(g.b);
      const Interval v = interval_.eval(Interval(std::min(pa.x, pb.x), std::max(pa.x, pb.x)),
                                        Interval(std::min(pa.y, pb.y), std::max(pa.y, pb.y)),
                                        Interval(std::min(pa.z, pb.z), std::max(pa.z, pb.z)));
      if (v.lo > 0.0) continue;                       // no surface, outside
      if (v.hi < 0.0) return finish(ray, g.a, hit);   // inside all along
      if (g.b - g.a > coarse_) {
        const double m = 0.5 * (g.a + g.b);
        stack_.push_back({m, g.b});
        stack_.push_back({g.a, m});
        continue;
      }
      // Short segment: the sign at kSamples evenly spaced points decides it
      // (a crossing pair narrower than the spacing, a sub-pixel sliver or a
      // tangent touch, is missed: chasing it with intervals costs
      // exponentially many evaluations next to grazing surfaces).
      double a = g.a, b = g.b;
      if (!first_crossing(ray, a, b)) continue;
      // Narrow the bracket with more batches, then interpolate linearly.
      while (b - a > tol_) {
        if (!first_crossing(ray, a, b)) break;  // cannot happen for a true bracket
      }
      const double fa = point_.eval(at(a)), fb = point_.eval(at(b));
      double t = b;
      if (fa > 0.0 && fb <= 0.0 && fa - fb > 0.0) t = a + (b - a) * fa / (fa - fb);
      return finish(ray, t, hit);
    }
    return false;
  }

 private:
  static constexpr std::size_t kSamples = 17;
  struct Seg {
    double a, b;
  };

  // Samples [a, b] at kSamples points; on the first point with f <= 0 sets
  // [a, b] to the bracket ending there (a = b when it is the first point).
  bool first_crossing(const Ray& ray, double& a, double& b) {
    const double h = (b - a) / (kSamples - 1);
    for (std::size_t i = 0; i < kSamples; ++i)
      pts_[i] = ray.origin + (a + h * static_cast<double>(i)) * ray.direction;
    point_.eval(pts_, vals_);
    for (std::size_t i = 0; i < kSamples; ++i)
      if (vals_[i] <= 0.0) {
        const double ti = a + h * static_cast<double>(i);
        b = ti;
        a = i == 0 ? ti : ti - h;
        return true;
      }
    return false;
  }

  bool finish(const Ray& ray, double t, SurfaceHit& hit) {
    hit.t = t;
    const vec3 grad = gradient_.gradient(ray.origin + t * ray.direction);
    const double gl = glm::length(grad);
    hit.normal = gl > 0.0 && std::isfinite(gl) ? grad / gl : -ray.direction;
    return true;
  }

  IntervalEvaluator interval_;
  PointEvaluator point_;
  GradientEvaluator gradient_;
  double tol_, coarse_;
  std::vector<Seg> stack_, scratch_;
  std::vector<vec3> pts_;
  std::vector<double> vals_;
};

}  // namespace

HitFunctionFactory solid_hits(const Solid& solid, const Box3& bounds, double tolerance) {
  if (bounds.is_empty() || !bounds.is_finite())
    throw Error(ErrorCode::InvalidArgument, "solid_hits: bounds must be finite and not empty");
  if (!(tolerance > 0.0) || !std::isfinite(tolerance))
    throw Error(ErrorCode::InvalidArgument,
                "solid_hits: tolerance must be positive (got " + detail::num(tolerance) + ")");
  const Tape tape = compile(solid.field());
  const double diag = std::max(bounds.diagonal(), 1e-300);
  // Below this length a segment is resolved by 17 point evaluations, whose
  // spacing (a quarter of a thousandth of the object) is below a pixel of a
  // typical preview.
  const double coarse = std::max(4e-3 * diag, tolerance);
  return [tape, tolerance, coarse](const Box3& region) -> HitFunction {
    Tape t = tape;
    if (!region.is_empty() && region.is_finite()) {
      IntervalEvaluator iv(tape);
      const Interval v = iv.eval(region);
      if (v.lo > 0.0) return {};  // proved empty: no surface in the region
      t = iv.simplify();
    }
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
