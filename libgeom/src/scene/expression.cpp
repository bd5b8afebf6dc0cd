// The scene expression language: a hand-written recursive-descent parser over
// x, y, z producing an Expr DAG. Errors carry the 1-based column.
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include <geom/core/error.hpp>
#include <geom/implicit/noise.hpp>
#include <geom/scene/scene.hpp>

#include "scene_impl.hpp"

namespace geom {
namespace detail {
namespace {

constexpr int kMaxDepth = 200;
// Operators in one chain (a + b + c ...): chains are built as balanced trees
// where exact (sums), but a long chain of divisions is a deep DAG.
constexpr int kMaxChain = 1000;
constexpr double kPi = 3.141592653589793;

class Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) {}

  Expr parse() {
    skip();
    if (i_ >= s_.size()) fail("expected an expression, got an empty text");
    Expr e = sum();
    skip();
    if (i_ < s_.size()) fail(fmt::format("unexpected '{}' after the expression", s_[i_]));
    return e;
  }

 private:
  [[noreturn]] void fail(const std::string& message) const { fail_at(i_, message); }
  [[noreturn]] void fail_at(std::size_t at, const std::string& message) const {
    throw ExpressionError(at + 1, message);
  }

  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool accept(char c) {
    skip();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void expect(char c, const char* context) {
    if (!accept(c)) {
      if (i_ >= s_.size()) fail(fmt::format("expected '{}' {}, got the end of the text", c, context));
      fail(fmt::format("expected '{}' {}, got '{}'", c, context, s_[i_]));
    }
  }

  struct Depth {
    explicit Depth(Parser& p) : p_(p) {
      if (++p_.depth_ > kMaxDepth) p_.fail(fmt::format("expression nested deeper than {} levels", kMaxDepth));
    }
    ~Depth() { --p_.depth_; }
    Parser& p_;
  };

  // a - b is a + (-b), bit for bit, so a chain of sums is balanced.
  Expr sum() {
    Depth guard(*this);
    std::vector<Expr> terms{product()};
    for (;;) {
      if (accept('+'))
        terms.push_back(product());
      else if (accept('-'))
        terms.push_back(-product());
      else
        break;
      if (terms.size() > kMaxChain) fail(fmt::format("more than {} terms in one sum", kMaxChain));
    }
    return terms.size() == 1 ? terms[0] : geom::sum(std::span<const Expr>(terms));
  }

  Expr product() {
    Expr e = unary();
    for (int n = 0;; ++n) {
      if (n > kMaxChain) fail(fmt::format("more than {} factors in one product", kMaxChain));
      if (accept('*'))
        e = e * unary();
      else if (accept('/'))
        e = e / unary();
      else
        return e;
    }
  }

  Expr unary() {
    Depth guard(*this);
    if (accept('-')) return -unary();
    if (accept('+')) return unary();
    return power();
  }

  // a ^ b with b a constant expression (right associative: 2^3^2 = 2^9).
  Expr power() {
    Expr base = primary();
    skip();
    if (i_ < s_.size() && s_[i_] == '^') {
      ++i_;
      skip();
      const std::size_t at = i_;
      const Expr exponent = unary();
      if (!exponent.is_constant()) fail_at(at, "the exponent of '^' must be a constant");
      return pow_checked(base, exponent.value(), at);
    }
    return base;
  }

  Expr pow_checked(const Expr& base, double c, std::size_t at) const {
    if (!std::isfinite(c)) fail_at(at, fmt::format("the exponent must be finite, got {}", c));
    return geom::pow(base, c);
  }

  Expr primary() {
    Depth guard(*this);
    skip();
    if (i_ >= s_.size()) fail("expected a number, a variable, a function or '(', got the end of the text");
    const char c = s_[i_];
    if (c == '(') {
      ++i_;
      Expr e = sum();
      expect(')', "to close '('");
      return e;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') return number();
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') return name();
    fail(fmt::format("expected a number, a variable, a function or '(', got '{}'", c));
  }

  Expr number() {
    const std::size_t start = i_;
    while (i_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[i_])) || s_[i_] == '.')) ++i_;
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      std::size_t j = i_ + 1;
      if (j < s_.size() && (s_[j] == '+' || s_[j] == '-')) ++j;
      if (j < s_.size() && std::isdigit(static_cast<unsigned char>(s_[j]))) {
        i_ = j;
        while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
      }
    }
    const std::string token(s_.substr(start, i_ - start));
    double v = 0.0;
    const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
    if (ec != std::errc() || end != token.data() + token.size() || !std::isfinite(v))
      fail_at(start, fmt::format("malformed number '{}'", token));
    return Expr(v);
  }

  std::vector<Expr> arguments(const std::string& fn, std::vector<std::size_t>& args_at) {
    skip();
    if (!accept('(')) fail(fmt::format("expected '(' after the function name '{}'", fn));
    std::vector<Expr> args;
    if (accept(')')) return args;
    for (;;) {
      skip();
      args_at.push_back(i_);
      args.push_back(sum());
      if (accept(',')) continue;
      expect(')', fmt::format("or ',' in the arguments of '{}'", fn).c_str());
      break;
    }
    return args;
  }

  void arity(const std::string& fn, const std::vector<Expr>& args, std::size_t lo, std::size_t hi,
             std::size_t at) const {
    if (args.size() < lo || args.size() > hi) {
      const std::string want = lo == hi ? fmt::format("{}", lo)
                               : hi > 1000 ? fmt::format("at least {}", lo)
                                           : fmt::format("{} to {}", lo, hi);
      fail_at(at, fmt::format("function '{}' takes {} argument{}, got {}", fn, want, (lo == 1 && hi == 1) ? "" : "s",
                              args.size()));
    }
  }

  double constant_arg(const std::string& fn, const std::vector<Expr>& args,
                      const std::vector<std::size_t>& args_at, std::size_t k) const {
    if (!args[k].is_constant())
      fail_at(args_at[k], fmt::format("argument {} of '{}' must be a constant", k + 1, fn));
    return args[k].value();
  }

  Expr name() {
    const std::size_t start = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_')) ++i_;
    const std::string id(s_.substr(start, i_ - start));
    if (id == "x") return geom::x();
    if (id == "y") return geom::y();
    if (id == "z") return geom::z();
    if (id == "pi") return Expr(kPi);
    static const char* const kFunctions[] = {"min", "max", "abs", "sqrt", "sin", "cos", "exp", "log",
                                             "atan2", "pow", "clamp", "square", "length", "noise",
                                             "value_noise", "turbulence", "fbm"};
    bool known = false;
    for (const char* f : kFunctions) known = known || id == f;
    if (!known)
      fail_at(start, fmt::format("unknown name '{}' (variables: x, y, z, pi; functions: min, max, abs, sqrt, "
                                 "sin, cos, exp, log, atan2, pow, clamp, square, length, noise, value_noise, "
                                 "turbulence, fbm)",
                                 id));
    std::vector<std::size_t> at;
    std::vector<Expr> a = arguments(id, at);
    constexpr std::size_t kMany = 1000000;
    if (id == "min" || id == "max") {
      arity(id, a, 2, kMany, start);
      return id == "min" ? geom::min(std::span<const Expr>(a)) : geom::max(std::span<const Expr>(a));
    }
    if (id == "atan2") {
      arity(id, a, 2, 2, start);
      return geom::atan2(a[0], a[1]);
    }
    if (id == "pow") {
      arity(id, a, 2, 2, start);
      return pow_checked(a[0], constant_arg(id, a, at, 1), at[1]);
    }
    if (id == "clamp") {
      arity(id, a, 3, 3, start);
      const double lo = constant_arg(id, a, at, 1), hi = constant_arg(id, a, at, 2);
      if (!(lo <= hi)) fail_at(at[1], fmt::format("clamp needs lo <= hi, got lo={} > hi={}", lo, hi));
      return geom::clamp(a[0], lo, hi);
    }
    if (id == "noise" || id == "value_noise" || id == "turbulence" || id == "fbm") {
      // noise(px, py, pz[, seed]), turbulence(px, py, pz, octaves[, seed]),
      // fbm(px, py, pz, octaves[, lacunarity, gain[, seed]]).
      const bool octaves = id == "turbulence" || id == "fbm";
      const std::size_t lo = octaves ? 4 : 3, hi = id == "fbm" ? 7 : lo + 1;
      arity(id, a, lo, hi, start);
      if (id == "fbm" && a.size() == 5) fail_at(at[4], "fbm takes both lacunarity and gain, or neither");
      const auto integer_arg = [&](std::size_t k, double min, double max, const char* what) {
        const double v = constant_arg(id, a, at, k);
        if (!(v >= min && v <= max && v == std::floor(v)))
          fail_at(at[k], fmt::format("{} of '{}' must be an integer in [{}, {}], got {}", what, id, min, max, v));
        return v;
      };
      const NoiseKind kind = id == "value_noise" ? NoiseKind::Value : NoiseKind::Gradient;
      const std::size_t seed_at = id == "fbm" ? (a.size() == 7 ? 6 : a.size() == 5 ? 4 : 99) : lo;
      const auto seed = seed_at < a.size()
                            ? static_cast<std::uint32_t>(integer_arg(seed_at, 0, 4294967295.0, "the seed"))
                            : 0u;
      if (!octaves) return geom::noise(a[0], a[1], a[2], kind, seed);
      const int n = static_cast<int>(integer_arg(3, 1, 30, "the number of octaves"));
      if (id == "turbulence") return geom::turbulence(a[0], a[1], a[2], n, kind, seed);
      double lacunarity = 2.0, gain = 0.5;
      if (a.size() >= 6) {
        lacunarity = constant_arg(id, a, at, 4);
        gain = constant_arg(id, a, at, 5);
        if (!(lacunarity >= 1.0 && std::isfinite(lacunarity)))
          fail_at(at[4], fmt::format("the lacunarity of 'fbm' must be a finite number >= 1, got {}", lacunarity));
        if (!(gain > 0.0 && gain < 1.0)) fail_at(at[5], fmt::format("the gain of 'fbm' must be in (0, 1), got {}", gain));
      }
      return geom::fbm(a[0], a[1], a[2], n, lacunarity, gain, kind, seed);
    }
    if (id == "length") {
      arity(id, a, 2, 3, start);
      return a.size() == 2 ? geom::length(a[0], a[1]) : geom::length(a[0], a[1], a[2]);
    }
    arity(id, a, 1, 1, start);
    if (id == "abs") return geom::abs(a[0]);
    if (id == "sqrt") return geom::sqrt(a[0]);
    if (id == "sin") return geom::sin(a[0]);
    if (id == "cos") return geom::cos(a[0]);
    if (id == "exp") return geom::exp(a[0]);
    if (id == "log") return geom::log(a[0]);
    return geom::square(a[0]);
  }

  std::string_view s_;
  std::size_t i_ = 0;
  int depth_ = 0;
};

}  // namespace

Expr parse_expression_at(std::string_view text) { return Parser(text).parse(); }

}  // namespace detail

Expr parse_expression(std::string_view text) {
  try {
    return detail::parse_expression_at(text);
  } catch (const detail::ExpressionError& e) {
    throw Error(ErrorCode::InvalidArgument, fmt::format("expression: column {}: {}", e.column, e.message));
  }
}

}  // namespace geom
