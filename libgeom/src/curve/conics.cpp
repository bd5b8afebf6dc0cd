#include <geom/curve/conics.hpp>

#include <cmath>
#include <numbers>

#include "curve_impl.hpp"

namespace geom {
namespace {

using detail::fail;

// cos/sin with exact zeros at multiples of pi/2, so quarter points of a
// circle are exact.
vec2 cos_sin(double a) {
  double c = std::cos(a), s = std::sin(a);
  if (std::fabs(c) < 1e-15) c = 0.0;
  if (std::fabs(s) < 1e-15) s = 0.0;
  if (c == 0.0) s = s > 0 ? 1.0 : -1.0;
  if (s == 0.0) c = c > 0 ? 1.0 : -1.0;
  return {c, s};
}

vec3 unit_normal(const vec3& normal, const char* who) {
  const double l = glm::length(normal);
  if (!(l > 0.0) || !std::isfinite(l))
    fail(ErrorCode::InvalidArgument, "{}: normal must be non-zero and finite (normal={})", who, detail::vstr(normal));
  return normal / l;
}

vec3 reference_axis(const vec3& n) {
  const vec3 e = std::fabs(n.y) < 0.9 ? vec3(0, 1, 0) : vec3(1, 0, 0);
  return glm::normalize(glm::cross(e, n));
}

// NURBS Book A7.1 generalised to an ellipse O + a cos X + b sin Y.
BSplineCurve make_conic(const char* who, const vec3& O, const vec3& X, const vec3& Y, double a, double b,
                        double ths, double the) {
  if (!std::isfinite(ths) || !std::isfinite(the) || !(the > ths))
    fail(ErrorCode::InvalidArgument, "{}: need end_angle > start_angle (start_angle={}, end_angle={})", who, ths, the);
  const double sweep = the - ths;
  if (sweep > 2 * std::numbers::pi * (1 + 1e-12))
    fail(ErrorCode::InvalidArgument, "{}: the sweep end_angle - start_angle must be at most 2*pi (sweep={})", who, sweep);
  const double q = std::numbers::pi / 2;
  const int narcs = sweep <= q * (1 + 1e-12) ? 1 : sweep <= 2 * q * (1 + 1e-12) ? 2 : sweep <= 3 * q * (1 + 1e-12) ? 3 : 4;
  const double dth = sweep / narcs;
  const double w1 = std::cos(dth / 2);
  const bool full = std::fabs(sweep - 2 * std::numbers::pi) <= 1e-12;
  auto at = [&](double ang, double scale) {
    const vec2 cs = cos_sin(ang);
    return O + (a * scale * cs.x) * X + (b * scale * cs.y) * Y;
  };
  std::vector<vec3> P(static_cast<std::size_t>(2 * narcs + 1));
  std::vector<double> W(P.size(), 1.0);
  P[0] = at(ths, 1.0);
  for (int i = 1; i <= narcs; ++i) {
    const double ang = ths + dth * i;
    const double mid = ang - dth / 2;
    P[static_cast<std::size_t>(2 * i - 1)] = at(mid, 1.0 / w1);
    W[static_cast<std::size_t>(2 * i - 1)] = w1;
    P[static_cast<std::size_t>(2 * i)] = at(ang, 1.0);
  }
  if (full) P.back() = P.front();
  std::vector<double> U = {0, 0, 0};
  for (int i = 1; i < narcs; ++i) {
    U.push_back(static_cast<double>(i) / narcs);
    U.push_back(static_cast<double>(i) / narcs);
  }
  U.insert(U.end(), {1, 1, 1});
  return BSplineCurve(std::move(P), std::move(U), 2, std::move(W));
}

}  // namespace

BSplineCurve arc(const vec3& center, double radius, double start_angle, double end_angle, const vec3& normal) {
  const char* who = "arc";
  if (!(radius > 0.0) || !std::isfinite(radius))
    fail(ErrorCode::InvalidArgument, "{}: radius must be positive and finite (radius={})", who, radius);
  const vec3 n = unit_normal(normal, who);
  const vec3 X = reference_axis(n);
  return make_conic(who, center, X, glm::cross(n, X), radius, radius, start_angle, end_angle);
}

BSplineCurve circle(const vec3& center, double radius, const vec3& normal) {
  if (!(radius > 0.0) || !std::isfinite(radius))
    fail(ErrorCode::InvalidArgument, "circle: radius must be positive and finite (radius={})", radius);
  const vec3 n = unit_normal(normal, "circle");
  const vec3 X = reference_axis(n);
  return make_conic("circle", center, X, glm::cross(n, X), radius, radius, 0.0, 2 * std::numbers::pi);
}

BSplineCurve ellipse(const vec3& center, const vec3& major_axis, double minor_radius, const vec3& normal,
                     double start_angle, double end_angle) {
  const char* who = "ellipse";
  const vec3 n = unit_normal(normal, who);
  const double a = glm::length(major_axis);
  if (!(a > 0.0) || !std::isfinite(a))
    fail(ErrorCode::InvalidArgument, "{}: major_axis must be non-zero and finite (major_axis={})", who,
         detail::vstr(major_axis));
  const vec3 X = major_axis / a;
  if (std::fabs(glm::dot(X, n)) > 1e-9)
    fail(ErrorCode::InvalidArgument, "{}: major_axis must be perpendicular to normal (cos angle={})", who,
         glm::dot(X, n));
  if (!(minor_radius > 0.0) || !std::isfinite(minor_radius))
    fail(ErrorCode::InvalidArgument, "{}: minor_radius must be positive and finite (minor_radius={})", who,
         minor_radius);
  const vec3 Xo = glm::normalize(X - glm::dot(X, n) * n);
  return make_conic(who, center, Xo, glm::cross(n, Xo), a, minor_radius, start_angle, end_angle);
}

}  // namespace geom
