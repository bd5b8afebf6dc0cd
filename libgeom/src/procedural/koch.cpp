// Segment substitution (von Koch curve and snowflake) and similarity dimensions.
#include <geom/procedural/koch.hpp>

#include <cmath>
#include <string>

#include <fmt/format.h>

#include <geom/core/error.hpp>

namespace geom {

namespace {

[[noreturn]] void fail(const std::string& what) { throw Error(ErrorCode::InvalidArgument, what); }

bool finite(const vec2& p) { return std::isfinite(p.x) && std::isfinite(p.y); }

// m · g^level with a readable text for the error message (no overflow).
void check_count(const char* fn, std::size_t m, std::size_t g, int level, std::size_t max_segments) {
  if (level < 0) fail(fmt::format("{}: level must be >= 0 (level = {})", fn, level));
  const double count = static_cast<double>(m) * std::pow(static_cast<double>(g), static_cast<double>(level));
  if (count > static_cast<double>(max_segments)) {
    const std::string n = count < 0x1.0p63 ? fmt::format("{}", static_cast<std::uint64_t>(count))
                                           : fmt::format("{:.3g}", count);
    fail(fmt::format("{}: level {} would give {} segments ({} * {}^{}), more than max_segments = {}", fn, level, n,
                     m, g, level, max_segments));
  }
}

}  // namespace

std::vector<vec2> koch_generator() {
  return {vec2(0.0, 0.0), vec2(1.0 / 3.0, 0.0), vec2(0.5, std::sqrt(3.0) / 6.0), vec2(2.0 / 3.0, 0.0),
          vec2(1.0, 0.0)};
}

std::vector<vec2> substitute(std::span<const vec2> polyline, std::span<const vec2> generator, int level,
                             bool mirror, std::size_t max_segments) {
  if (polyline.size() < 2)
    fail(fmt::format("substitute: the polyline needs at least 2 points (got {})", polyline.size()));
  if (generator.size() < 2)
    fail(fmt::format("substitute: the generator needs at least 2 points (got {})", generator.size()));
  for (std::size_t i = 0; i < polyline.size(); ++i)
    if (!finite(polyline[i])) fail(fmt::format("substitute: polyline point {} is not finite", i));
  for (std::size_t i = 0; i < generator.size(); ++i)
    if (!finite(generator[i])) fail(fmt::format("substitute: generator point {} is not finite", i));
  const vec2 g0 = generator.front(), chord = generator.back() - g0;
  const double c2 = chord.x * chord.x + chord.y * chord.y;
  if (!(c2 > 0.0)) fail("substitute: the generator's first and last points coincide");
  check_count("substitute", polyline.size() - 1, generator.size() - 1, level, max_segments);

  // Generator points in chord coordinates (u along, v to the left), inner
  // points only: the segment's own ends are copied exactly.
  std::vector<vec2> uv;
  uv.reserve(generator.size() - 2);
  for (std::size_t i = 1; i + 1 < generator.size(); ++i) {
    const vec2 d = generator[i] - g0;
    const double v = (chord.x * d.y - chord.y * d.x) / c2;
    uv.emplace_back((chord.x * d.x + chord.y * d.y) / c2, mirror ? -v : v);
  }
  std::vector<vec2> cur(polyline.begin(), polyline.end()), next;
  for (int l = 0; l < level; ++l) {
    next.clear();
    next.reserve((cur.size() - 1) * (uv.size() + 1) + 1);
    for (std::size_t i = 0; i + 1 < cur.size(); ++i) {
      const vec2 p = cur[i], d = cur[i + 1] - p;
      next.push_back(p);
      for (const vec2& w : uv) next.emplace_back(p.x + w.x * d.x - w.y * d.y, p.y + w.x * d.y + w.y * d.x);
    }
    next.push_back(cur.back());
    std::swap(cur, next);
  }
  return cur;
}

std::vector<vec2> koch_curve(int level, const vec2& a, const vec2& b, std::size_t max_segments) {
  if (!finite(a) || !finite(b)) fail("koch_curve: the end points must be finite");
  if (a == b) fail(fmt::format("koch_curve: the end points coincide ({}, {})", a.x, a.y));
  check_count("koch_curve", 1, 4, level, max_segments);
  const vec2 ends[2] = {a, b};
  const auto g = koch_generator();
  return substitute(ends, g, level, false, max_segments);
}

std::vector<vec2> koch_snowflake(int level, double side, std::size_t max_segments) {
  if (!(side > 0.0) || !std::isfinite(side))
    fail(fmt::format("koch_snowflake: side must be finite and > 0 (side = {})", side));
  check_count("koch_snowflake", 3, 4, level, max_segments);
  const double r = side / std::sqrt(3.0), h = 0.5 * side;
  const vec2 tri[4] = {vec2(-h, -0.5 * r), vec2(h, -0.5 * r), vec2(0.0, r), vec2(-h, -0.5 * r)};
  const auto g = koch_generator();
  // Counter-clockwise triangle: outward is to the right, so mirror.
  return substitute(tri, g, level, true, max_segments);
}

double similarity_dimension(double pieces, double scale) {
  if (!(pieces >= 1.0) || !std::isfinite(pieces))
    fail(fmt::format("similarity_dimension: pieces must be finite and >= 1 (pieces = {})", pieces));
  if (!(scale > 0.0 && scale < 1.0))
    fail(fmt::format("similarity_dimension: scale must be in (0, 1) (scale = {})", scale));
  return std::log(pieces) / std::log(1.0 / scale);
}

double similarity_dimension(std::span<const double> scales) {
  if (scales.empty()) fail("similarity_dimension: no scales given");
  for (std::size_t i = 0; i < scales.size(); ++i)
    if (!(scales[i] > 0.0 && scales[i] < 1.0))
      fail(fmt::format("similarity_dimension: scale {} must be in (0, 1) (scale = {})", i, scales[i]));
  // f(D) = Σ sᵢ^D − 1 decreases strictly from n − 1 >= 0 at D = 0.
  auto f = [&](double d) {
    double s = 0.0;
    for (double x : scales) s += std::pow(x, d);
    return s - 1.0;
  };
  double lo = 0.0, hi = 1.0;
  while (f(hi) > 0.0) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * std::max(1.0, hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > 0.0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double generator_dimension(std::span<const vec2> generator) {
  if (generator.size() < 2)
    fail(fmt::format("generator_dimension: the generator needs at least 2 points (got {})", generator.size()));
  for (std::size_t i = 0; i < generator.size(); ++i)
    if (!finite(generator[i])) fail(fmt::format("generator_dimension: generator point {} is not finite", i));
  const double chord = glm::length(generator.back() - generator.front());
  if (!(chord > 0.0)) fail("generator_dimension: the generator's first and last points coincide");
  std::vector<double> scales;
  for (std::size_t i = 0; i + 1 < generator.size(); ++i) {
    const double s = glm::length(generator[i + 1] - generator[i]) / chord;
    if (!(s > 0.0 && s < 1.0))
      fail(fmt::format("generator_dimension: segment {} has relative length {} (each must be in (0, 1) of the "
                       "chord for a self-similar limit)", i, s));
    scales.push_back(s);
  }
  return similarity_dimension(scales);
}

double polyline_length(std::span<const vec2> polyline) noexcept {
  double s = 0.0;
  for (std::size_t i = 0; i + 1 < polyline.size(); ++i) s += glm::length(polyline[i + 1] - polyline[i]);
  return s;
}

}  // namespace geom
