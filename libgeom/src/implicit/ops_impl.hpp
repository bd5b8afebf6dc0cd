#pragma once
// The scalar semantics of every operator, shared by constant folding, the
// DAG walker and (for reference) the evaluators, which must agree with it:
//   sqrt(a) = sqrt(max(a, 0)), log(a) = log(max(a, 0)) (−inf at and below 0),
//   pow(a, c) for non-integer c clips a at 0, min/max return the first
//   operand on ties, select(c, a, b) = c < 0 ? a : b.

#include <cmath>

#include <geom/implicit/expr.hpp>

#include "noise_impl.hpp"

namespace geom::detail {

inline bool is_int_exponent(double c) noexcept {
  return c == std::floor(c) && std::fabs(c) < 2147483648.0;
}
inline double op_min(double a, double b) noexcept { return b < a ? b : a; }
inline double op_max(double a, double b) noexcept { return a < b ? b : a; }
inline double op_sqrt(double a) noexcept { return std::sqrt(a > 0.0 ? a : 0.0); }
inline double op_log(double a) noexcept { return std::log(a > 0.0 ? a : 0.0); }
inline double op_pow(double a, double c) noexcept {
  if (is_int_exponent(c)) return std::pow(a, c);
  return std::pow(a > 0.0 ? a : 0.0, c);
}

inline double apply_scalar(Op op, double a, double b, double c, double k) noexcept {
  switch (op) {
    case Op::X: case Op::Y: case Op::Z: return 0.0;
    case Op::Const: return k;
    case Op::Neg: return -a;
    case Op::Abs: return std::fabs(a);
    case Op::Square: return a * a;
    case Op::Sqrt: return op_sqrt(a);
    case Op::Exp: return std::exp(a);
    case Op::Log: return op_log(a);
    case Op::Sin: return std::sin(a);
    case Op::Cos: return std::cos(a);
    case Op::Pow: return op_pow(a, k);
    case Op::Add: return a + b;
    case Op::Sub: return a - b;
    case Op::Mul: return a * b;
    case Op::Div: return a / b;
    case Op::Min: return op_min(a, b);
    case Op::Max: return op_max(a, b);
    case Op::Atan2: return std::atan2(a, b);
    case Op::Select: return a < 0.0 ? b : c;  // operands (cond, then, else)
    case Op::Noise: return noise_at(noise_kind(k), noise_seed(k), a, b, c);
  }
  return 0.0;
}

}  // namespace geom::detail
