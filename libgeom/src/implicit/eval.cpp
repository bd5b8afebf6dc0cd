// The three evaluators over a tape: points (blocks, vectorized), intervals
// (with choices) and gradients (forward-mode dual numbers).
#include <algorithm>
#include <cmath>
#include <string>

#include <geom/core/error.hpp>
#include <geom/implicit/tape.hpp>

#include "fast_math_impl.hpp"
#include "ops_impl.hpp"
#include "tape_impl.hpp"

// Runtime dispatch to AVX-512/AVX2 builds of the block kernel, without
// -march=native for the rest of the library. Sanitizer builds keep one version.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(LIBGEOM_NO_CLONES)
#define LIBGEOM_CLONES __attribute__((target_clones("default", "arch=haswell", "arch=x86-64-v4")))
#else
#define LIBGEOM_CLONES
#endif

namespace geom {

namespace {

using detail::op_max;
using detail::op_min;

LIBGEOM_CLONES
void run_block(const TapeInstruction* code, std::size_t ncode, double* slots, std::size_t n) {
  constexpr std::size_t B = PointEvaluator::kBlock;
  for (std::size_t k = 0; k < ncode; ++k) {
    const TapeInstruction& ins = code[k];
    double* o = slots + ins.out_slot * B;
    const double* a = slots + ins.a_slot * B;
    const double* b = slots + ins.b_slot * B;
    const double* c = slots + ins.c_slot * B;
    const double imm = ins.imm;
    switch (ins.op) {
      case TapeOp::Const:
        for (std::size_t i = 0; i < n; ++i) o[i] = imm;
        break;
      case TapeOp::Neg:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = -a[i];
        break;
      case TapeOp::Abs:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = std::fabs(a[i]);
        break;
      case TapeOp::Square:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] * a[i];
        break;
      case TapeOp::Sqrt:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = std::sqrt(a[i] > 0.0 ? a[i] : 0.0);
        break;
      case TapeOp::Exp:
        for (std::size_t i = 0; i < n; ++i) o[i] = std::exp(a[i]);
        break;
      case TapeOp::Log:
        for (std::size_t i = 0; i < n; ++i) o[i] = detail::op_log(a[i]);
        break;
      case TapeOp::Sin:
        if (o == a) {  // in place: the kernel wants distinct buffers
          double tmp[B];
          detail::trig_array<false>(a, tmp, n);
          std::copy(tmp, tmp + n, o);
        } else {
          detail::trig_array<false>(a, o, n);
        }
        break;
      case TapeOp::Cos:
        if (o == a) {
          double tmp[B];
          detail::trig_array<true>(a, tmp, n);
          std::copy(tmp, tmp + n, o);
        } else {
          detail::trig_array<true>(a, o, n);
        }
        break;
      case TapeOp::PowInt:
        if (imm == 3.0) {
#pragma GCC ivdep
          for (std::size_t i = 0; i < n; ++i) o[i] = a[i] * a[i] * a[i];
        } else {
          for (std::size_t i = 0; i < n; ++i) o[i] = std::pow(a[i], imm);
        }
        break;
      case TapeOp::PowReal:
        for (std::size_t i = 0; i < n; ++i) o[i] = std::pow(a[i] > 0.0 ? a[i] : 0.0, imm);
        break;
      case TapeOp::Add:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] + b[i];
        break;
      case TapeOp::Sub:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] - b[i];
        break;
      case TapeOp::Mul:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] * b[i];
        break;
      case TapeOp::Div:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] / b[i];
        break;
      case TapeOp::Min:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = b[i] < a[i] ? b[i] : a[i];
        break;
      case TapeOp::Max:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] < b[i] ? b[i] : a[i];
        break;
      case TapeOp::Atan2:
        for (std::size_t i = 0; i < n; ++i) o[i] = std::atan2(a[i], b[i]);
        break;
      case TapeOp::AddImm:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] + imm;
        break;
      case TapeOp::MulImm:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] * imm;
        break;
      case TapeOp::ImmSub:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = imm - a[i];
        break;
      case TapeOp::DivImm:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] / imm;
        break;
      case TapeOp::ImmDiv:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = imm / a[i];
        break;
      case TapeOp::MinImm:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = imm < a[i] ? imm : a[i];
        break;
      case TapeOp::MaxImm:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] < imm ? imm : a[i];
        break;
      case TapeOp::Select:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) o[i] = a[i] < 0.0 ? b[i] : c[i];
        break;
      case TapeOp::Noise: {
        // In place (o aliasing an operand) is safe: element-wise.
        const std::uint32_t seed = detail::noise_seed(imm);
        if (detail::noise_kind(imm) == NoiseKind::Gradient)
          detail::noise_batch<true>(seed, a, b, c, o, n);
        else
          detail::noise_batch<false>(seed, a, b, c, o, n);
        break;
      }
    }
  }
}

}  // namespace

// ---------------------------------------------------------------- points ---

PointEvaluator::PointEvaluator(Tape tape) { set_tape(std::move(tape)); }

void PointEvaluator::set_tape(Tape tape) {
  if (!tape.valid()) throw Error(ErrorCode::InvalidArgument, "PointEvaluator: empty tape");
  tape_ = std::move(tape);
  const std::size_t need = static_cast<std::size_t>(tape_.num_slots()) * kBlock;
  if (slots_.size() < need) slots_.resize(need);
}

void PointEvaluator::eval_block(const double* xs, const double* ys, const double* zs,
                                double* out, std::size_t n) {
  double* s = slots_.data();
  std::copy(xs, xs + n, s);
  std::copy(ys, ys + n, s + kBlock);
  std::copy(zs, zs + n, s + 2 * kBlock);
  const auto code = tape_.code();
  run_block(code.data(), code.size(), s, n);
  const double* r = s + tape_.data().result_slot * kBlock;
  std::copy(r, r + n, out);
}

double PointEvaluator::eval(const vec3& p) {
  double out;
  eval_block(&p.x, &p.y, &p.z, &out, 1);
  return out;
}

void PointEvaluator::eval(const double* xs, const double* ys, const double* zs, double* out,
                          std::size_t n) {
  for (std::size_t i = 0; i < n; i += kBlock) {
    const std::size_t m = std::min(kBlock, n - i);
    eval_block(xs + i, ys + i, zs + i, out + i, m);
  }
}

void PointEvaluator::eval(std::span<const vec3> points, std::span<double> out) {
  if (points.size() != out.size())
    throw Error(ErrorCode::InvalidArgument,
                "PointEvaluator::eval: out has " + std::to_string(out.size()) +
                    " entries for " + std::to_string(points.size()) + " points");
  double xs[kBlock], ys[kBlock], zs[kBlock];
  for (std::size_t i = 0; i < points.size(); i += kBlock) {
    const std::size_t m = std::min(kBlock, points.size() - i);
    for (std::size_t j = 0; j < m; ++j) {
      xs[j] = points[i + j].x;
      ys[j] = points[i + j].y;
      zs[j] = points[i + j].z;
    }
    eval_block(xs, ys, zs, out.data() + i, m);
  }
}

// ------------------------------------------------------------- intervals ---

IntervalEvaluator::IntervalEvaluator(Tape tape) { set_tape(std::move(tape)); }

void IntervalEvaluator::set_tape(Tape tape) {
  if (!tape.valid()) throw Error(ErrorCode::InvalidArgument, "IntervalEvaluator: empty tape");
  tape_ = std::move(tape);
  if (slots_.size() < tape_.num_slots()) slots_.resize(tape_.num_slots());
  choices_.assign(tape_.size(), Choice::Both);
  decided_ = 0;
}

Interval IntervalEvaluator::eval(const Box3& box) {
  return eval(Interval(box.min.x, box.max.x), Interval(box.min.y, box.max.y),
              Interval(box.min.z, box.max.z));
}

Interval IntervalEvaluator::eval(const Interval& x, const Interval& y, const Interval& z) {
  Interval* s = slots_.data();
  s[0] = x;
  s[1] = y;
  s[2] = z;
  const auto code = tape_.code();
  std::size_t decided = 0;
  const Interval zero(0.0);
  for (std::size_t k = 0; k < code.size(); ++k) {
    const TapeInstruction& ins = code[k];
    const Interval& a = s[ins.a_slot];
    const Interval& b = s[ins.b_slot];
    const double imm = ins.imm;
    Interval r;
    Choice ch = Choice::Both;
    switch (ins.op) {
      case TapeOp::Const: r = Interval(imm); break;
      case TapeOp::Neg: r = -a; break;
      case TapeOp::Abs: r = abs(a); break;
      case TapeOp::Square: r = square(a); break;
      case TapeOp::Sqrt: r = sqrt(max(a, zero)); break;
      case TapeOp::Exp: r = exp(a); break;
      case TapeOp::Log: r = log(max(a, zero)); break;
      case TapeOp::Sin: r = sin(a); break;
      case TapeOp::Cos: r = cos(a); break;
      case TapeOp::PowInt: r = pow(a, static_cast<int>(imm)); break;
      case TapeOp::PowReal: r = pow(max(a, zero), imm); break;
      case TapeOp::Add: r = a + b; break;
      case TapeOp::Sub: r = a - b; break;
      case TapeOp::Mul: r = a * b; break;
      case TapeOp::Div: r = a / b; break;
      case TapeOp::Min:
        // Point semantics b < a ? b : a: the first operand wins ties.
        if (a.hi <= b.lo) { r = a; ch = Choice::First; }
        else if (b.hi < a.lo) { r = b; ch = Choice::Second; }
        else r = min(a, b);
        break;
      case TapeOp::Max:
        if (a.lo >= b.hi) { r = a; ch = Choice::First; }
        else if (a.hi < b.lo) { r = b; ch = Choice::Second; }
        else r = max(a, b);
        break;
      case TapeOp::Atan2: r = atan2(a, b); break;
      case TapeOp::AddImm: r = a + Interval(imm); break;
      case TapeOp::MulImm: r = a * Interval(imm); break;
      case TapeOp::ImmSub: r = Interval(imm) - a; break;
      case TapeOp::DivImm: r = a / Interval(imm); break;
      case TapeOp::ImmDiv: r = Interval(imm) / a; break;
      case TapeOp::MinImm:
        if (a.hi <= imm) { r = a; ch = Choice::First; }
        else if (imm < a.lo) { r = Interval(imm); ch = Choice::Second; }
        else r = min(a, Interval(imm));
        break;
      case TapeOp::MaxImm:
        if (a.lo >= imm) { r = a; ch = Choice::First; }
        else if (a.hi < imm) { r = Interval(imm); ch = Choice::Second; }
        else r = max(a, Interval(imm));
        break;
      case TapeOp::Select: {
        const Interval& t = s[ins.b_slot];
        const Interval& e = s[ins.c_slot];
        if (a.hi < 0.0) { r = t; ch = Choice::First; }
        else if (a.lo >= 0.0) { r = e; ch = Choice::Second; }
        else r = hull(t, e);
        break;
      }
      case TapeOp::Noise:
        r = detail::noise_interval(detail::noise_kind(imm), detail::noise_seed(imm), a, b,
                                   s[ins.c_slot]);
        break;
    }
    if (ch != Choice::Both) ++decided;
    choices_[k] = ch;
    s[ins.out_slot] = r;
  }
  decided_ = decided;
  return s[tape_.data().result_slot];
}

Tape IntervalEvaluator::simplify() const {
  if (decided_ == 0) return tape_;
  return tape_.simplify(choices_);
}

// ------------------------------------------------------------- gradients ---

GradientEvaluator::GradientEvaluator(Tape tape) { set_tape(std::move(tape)); }

void GradientEvaluator::set_tape(Tape tape) {
  if (!tape.valid()) throw Error(ErrorCode::InvalidArgument, "GradientEvaluator: empty tape");
  tape_ = std::move(tape);
  const std::size_t need = static_cast<std::size_t>(tape_.num_slots()) * kBlock;
  if (slots_.size() < need) slots_.resize(need);
}

void GradientEvaluator::eval_block(const vec3* pts, std::size_t n) {
  constexpr std::size_t B = kBlock;
  Dual* s = slots_.data();
  for (std::size_t i = 0; i < n; ++i) {
    s[i] = {pts[i].x, 1, 0, 0};
    s[B + i] = {pts[i].y, 0, 1, 0};
    s[2 * B + i] = {pts[i].z, 0, 0, 1};
  }
  const auto scale = [](const Dual& d, double f, double v) {
    return Dual{v, d.dx * f, d.dy * f, d.dz * f};
  };
  for (const TapeInstruction& ins : tape_.code()) {
    Dual* o = s + ins.out_slot * B;
    const Dual* a = s + ins.a_slot * B;
    const Dual* b = s + ins.b_slot * B;
    const Dual* c = s + ins.c_slot * B;
    const double imm = ins.imm;
    for (std::size_t i = 0; i < n; ++i) {
      const Dual& x = a[i];
      Dual r;
      switch (ins.op) {
        case TapeOp::Const: r = {imm, 0, 0, 0}; break;
        case TapeOp::Neg: r = scale(x, -1.0, -x.v); break;
        case TapeOp::Abs: r = x.v < 0.0 ? scale(x, -1.0, -x.v) : x; break;
        case TapeOp::Square: r = scale(x, 2.0 * x.v, x.v * x.v); break;
        case TapeOp::Sqrt: {
          const double v = detail::op_sqrt(x.v);
          r = v > 0.0 ? scale(x, 0.5 / v, v) : Dual{v, 0, 0, 0};
          break;
        }
        case TapeOp::Exp: {
          const double v = std::exp(x.v);
          r = scale(x, v, v);
          break;
        }
        case TapeOp::Log:
          r = x.v > 0.0 ? scale(x, 1.0 / x.v, std::log(x.v)) : Dual{detail::op_log(x.v), 0, 0, 0};
          break;
        case TapeOp::Sin: r = scale(x, std::cos(x.v), std::sin(x.v)); break;
        case TapeOp::Cos: r = scale(x, -std::sin(x.v), std::cos(x.v)); break;
        case TapeOp::PowInt:
          r = scale(x, imm * std::pow(x.v, imm - 1.0), std::pow(x.v, imm));
          break;
        case TapeOp::PowReal:
          r = x.v > 0.0 ? scale(x, imm * std::pow(x.v, imm - 1.0), std::pow(x.v, imm))
                        : Dual{detail::op_pow(x.v, imm), 0, 0, 0};
          break;
        case TapeOp::Add: {
          const Dual& y = b[i];
          r = {x.v + y.v, x.dx + y.dx, x.dy + y.dy, x.dz + y.dz};
          break;
        }
        case TapeOp::Sub: {
          const Dual& y = b[i];
          r = {x.v - y.v, x.dx - y.dx, x.dy - y.dy, x.dz - y.dz};
          break;
        }
        case TapeOp::Mul: {
          const Dual& y = b[i];
          r = {x.v * y.v, x.dx * y.v + x.v * y.dx, x.dy * y.v + x.v * y.dy,
               x.dz * y.v + x.v * y.dz};
          break;
        }
        case TapeOp::Div: {
          const Dual& y = b[i];
          const double q = x.v / y.v, inv = 1.0 / y.v;
          r = {q, (x.dx - q * y.dx) * inv, (x.dy - q * y.dy) * inv, (x.dz - q * y.dz) * inv};
          break;
        }
        case TapeOp::Min: r = b[i].v < x.v ? b[i] : x; break;
        case TapeOp::Max: r = x.v < b[i].v ? b[i] : x; break;
        case TapeOp::Atan2: {
          const Dual& w = b[i];  // atan2(x.v, w.v)
          const double d = x.v * x.v + w.v * w.v;
          const double fy = d > 0 ? w.v / d : 0.0, fx = d > 0 ? -x.v / d : 0.0;
          r = {std::atan2(x.v, w.v), fy * x.dx + fx * w.dx, fy * x.dy + fx * w.dy,
               fy * x.dz + fx * w.dz};
          break;
        }
        case TapeOp::AddImm: r = {x.v + imm, x.dx, x.dy, x.dz}; break;
        case TapeOp::MulImm: r = scale(x, imm, x.v * imm); break;
        case TapeOp::ImmSub: r = scale(x, -1.0, imm - x.v); break;
        case TapeOp::DivImm: r = scale(x, 1.0 / imm, x.v / imm); break;
        case TapeOp::ImmDiv: {
          const double v = imm / x.v;
          r = scale(x, -v / x.v, v);
          break;
        }
        case TapeOp::MinImm: r = imm < x.v ? Dual{imm, 0, 0, 0} : x; break;
        case TapeOp::MaxImm: r = x.v < imm ? Dual{imm, 0, 0, 0} : x; break;
        case TapeOp::Select: r = x.v < 0.0 ? b[i] : c[i]; break;
        case TapeOp::Noise: {
          const Dual& py = b[i];
          const Dual& pz = c[i];
          double g[3];
          const double v = detail::noise_at(detail::noise_kind(imm), detail::noise_seed(imm), x.v,
                                            py.v, pz.v, g);
          r = {v, g[0] * x.dx + g[1] * py.dx + g[2] * pz.dx, g[0] * x.dy + g[1] * py.dy + g[2] * pz.dy,
               g[0] * x.dz + g[1] * py.dz + g[2] * pz.dz};
          break;
        }
      }
      o[i] = r;
    }
  }
}

vec3 GradientEvaluator::gradient(const vec3& p, double* value) {
  eval_block(&p, 1);
  const Dual& r = slots_[tape_.data().result_slot * kBlock];
  if (value) *value = r.v;
  return {r.dx, r.dy, r.dz};
}

void GradientEvaluator::eval(std::span<const vec3> points, std::span<double> values,
                             std::span<vec3> gradients) {
  if (gradients.size() != points.size() || (!values.empty() && values.size() != points.size()))
    throw Error(ErrorCode::InvalidArgument,
                "GradientEvaluator::eval: outputs must have one entry per point (" +
                    std::to_string(points.size()) + " points, " +
                    std::to_string(values.size()) + " values, " +
                    std::to_string(gradients.size()) + " gradients)");
  const std::size_t rs = tape_.data().result_slot * kBlock;
  for (std::size_t i = 0; i < points.size(); i += kBlock) {
    const std::size_t m = std::min(kBlock, points.size() - i);
    eval_block(points.data() + i, m);
    for (std::size_t j = 0; j < m; ++j) {
      const Dual& r = slots_[rs + j];
      gradients[i + j] = {r.dx, r.dy, r.dz};
      if (!values.empty()) values[i + j] = r.v;
    }
  }
}

}  // namespace geom
