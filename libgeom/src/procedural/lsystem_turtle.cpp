// The 3-D turtle of ABOP ch. 1: interprets a word into branch segments.
#include <geom/procedural/lsystem.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <geom/core/error.hpp>
#include "core/format_impl.hpp"

namespace geom {

namespace {

using detail::num;

void require_finite(const char* what, double v) {
  if (!std::isfinite(v))
    throw Error(ErrorCode::InvalidArgument, std::string("interpret: ") + what + " must be finite, got " + num(v));
}

struct State {
  vec3 pos, h, l, u;
  double width;
  std::int64_t last;  // segment whose end is the turtle's position, or -1
};

/// Rotate the pair (a, b) by `angle` in their plane: a turns towards b.
void rotate_pair(vec3& a, vec3& b, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const vec3 na = a * c + b * s;
  const vec3 nb = b * c - a * s;
  a = na;
  b = nb;
}

/// Keep the frame orthonormal and right-handed (H × L = U) against drift.
void orthonormalize(State& st) {
  st.h = glm::normalize(st.h);
  st.l = glm::normalize(st.l - glm::dot(st.l, st.h) * st.h);
  st.u = glm::cross(st.h, st.l);
}

}  // namespace

std::vector<TurtleSegment> interpret(const LWord& word, const TurtleSettings& t) {
  return interpret_all(word, t).segments;
}

TurtleResult interpret_all(const LWord& word, const TurtleSettings& t) {
  require_finite("angle", t.angle);
  require_finite("step", t.step);
  if (!(t.width >= 0.0) || !std::isfinite(t.width))
    throw Error(ErrorCode::InvalidArgument, "interpret: width must be finite and >= 0, got " + num(t.width));
  if (!(t.width_factor > 0.0) || !std::isfinite(t.width_factor))
    throw Error(ErrorCode::InvalidArgument,
                "interpret: width_factor must be finite and > 0, got " + num(t.width_factor));
  for (int k = 0; k < 3; ++k) {
    require_finite("position", t.position[k]);
    require_finite("heading", t.heading[k]);
    require_finite("up", t.up[k]);
  }
  const double hl = glm::length(t.heading);
  if (!(hl > 0.0)) throw Error(ErrorCode::InvalidArgument, "interpret: heading must be a non-zero vector");
  State st;
  st.pos = t.position;
  st.h = t.heading / hl;
  const vec3 u = t.up - glm::dot(t.up, st.h) * st.h;
  if (!(glm::length(u) > 1e-9 * std::max(1.0, glm::length(t.up))))
    throw Error(ErrorCode::InvalidArgument, "interpret: up must not be zero or parallel to heading");
  st.u = glm::normalize(u);
  st.l = glm::cross(st.u, st.h);
  st.width = t.width;
  st.last = -1;
  bool draw[256] = {}, move[256] = {};
  for (char c : t.draw) draw[static_cast<unsigned char>(c)] = true;
  for (char c : t.move) move[static_cast<unsigned char>(c)] = true;
  const double deg = std::numbers::pi / 180.0;
  require_finite("elasticity", t.elasticity);
  for (int k = 0; k < 3; ++k) require_finite("tropism", t.tropism[k]);
  const bool bend = t.elasticity != 0.0 && glm::length(t.tropism) > 0.0;

  TurtleResult result;
  std::vector<TurtleSegment>& out = result.segments;
  std::vector<State> stack;
  std::vector<std::vector<vec3>> open;  // polygons being recorded (innermost last)
  // Positions equal up to rounding of the turns (cos 90° is 6e-17, not 0).
  const auto same = [](const vec3& p, const vec3& q) {
    return glm::length(p - q) <= 1e-12 * std::max({1.0, glm::length(p), glm::length(q)});
  };
  const auto record = [&open, &same](const vec3& p) {
    if (!open.empty() && (open.back().empty() || !same(open.back().back(), p))) open.back().push_back(p);
  };
  for (std::size_t i = 0; i < word.size(); ++i) {
    const char c = word.symbol(i);
    const auto p = word.params(i);
    for (double v : p)
      if (!std::isfinite(v))
        throw Error(ErrorCode::InvalidArgument, "interpret: module " + std::to_string(i) + " ('" + c +
                                                    "') has a non-finite parameter (" + num(v) + ")");
    const double angle = (p.empty() ? t.angle : p[0]) * deg;
    if (!open.empty() && (draw[static_cast<unsigned char>(c)] || move[static_cast<unsigned char>(c)])) {
      st.pos += st.h * (p.empty() ? t.step : p[0]);  // a polygon edge, no segment
      st.last = -1;
      record(st.pos);
      continue;
    }
    if (draw[static_cast<unsigned char>(c)]) {
      const double len = p.empty() ? t.step : p[0];
      TurtleSegment s;
      s.a = st.pos;
      st.pos += st.h * len;
      s.b = st.pos;
      s.radius_a = s.radius_b = 0.5 * st.width;
      s.depth = static_cast<int>(stack.size());
      s.parent = st.last;
      if (t.taper && s.parent >= 0 && out[static_cast<std::size_t>(s.parent)].depth == s.depth)
        out[static_cast<std::size_t>(s.parent)].radius_b = s.radius_a;
      st.last = static_cast<std::int64_t>(out.size());
      out.push_back(s);
      if (bend) {
        const vec3 axis = glm::cross(st.h, t.tropism);
        const double len = glm::length(axis);
        if (len > 1e-15) {
          const vec3 k = axis / len;
          const double a = t.elasticity * len, ca = std::cos(a), sa = std::sin(a);
          const auto rot = [&](const vec3& v) { return v * ca + glm::cross(k, v) * sa + k * (glm::dot(k, v) * (1 - ca)); };
          st.h = rot(st.h);
          st.l = rot(st.l);
          orthonormalize(st);
        }
      }
      continue;
    }
    if (move[static_cast<unsigned char>(c)]) {
      st.pos += st.h * (p.empty() ? t.step : p[0]);
      st.last = -1;
      continue;
    }
    switch (c) {
      case '+': rotate_pair(st.h, st.l, angle); break;
      case '-': rotate_pair(st.h, st.l, -angle); break;
      case '&': rotate_pair(st.h, st.u, -angle); break;
      case '^': rotate_pair(st.h, st.u, angle); break;
      case '\\': rotate_pair(st.l, st.u, angle); break;
      case '/': rotate_pair(st.l, st.u, -angle); break;
      case '|':
        st.h = -st.h;
        st.l = -st.l;
        break;
      case '$': {
        const vec3 v = glm::cross(vec3(0.0, 0.0, 1.0), st.h);
        if (glm::length(v) > 1e-12) {
          st.l = glm::normalize(v);
          st.u = glm::cross(st.h, st.l);
        }
        break;
      }
      case '[': stack.push_back(st); break;
      case ']':
        if (stack.empty())
          throw Error(ErrorCode::InvalidArgument,
                      "interpret: ']' at module " + std::to_string(i) + " has no matching '['");
        st = stack.back();
        stack.pop_back();
        break;
      case '!':
        if (p.empty()) {
          st.width *= t.width_factor;
        } else {
          if (p[0] < 0.0)
            throw Error(ErrorCode::InvalidArgument, "interpret: module " + std::to_string(i) +
                                                        " sets a negative width (" + num(p[0]) + ")");
          st.width = p[0];
        }
        break;
      case '{':
        open.emplace_back();
        record(st.pos);
        break;
      case '.': record(st.pos); break;
      case '}': {
        if (open.empty())
          throw Error(ErrorCode::InvalidArgument,
                      "interpret: '}' at module " + std::to_string(i) + " has no matching '{'");
        std::vector<vec3> poly = std::move(open.back());
        open.pop_back();
        if (poly.size() > 1 && same(poly.front(), poly.back())) poly.pop_back();  // closed by returning to the start
        if (poly.size() >= 3) result.polygons.push_back(std::move(poly));
        break;
      }
      default: break;
    }
    orthonormalize(st);
  }
  return result;
}

}  // namespace geom
