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
  const std::size_t need = static_cast<std::size_t>(tape_.num_slots()) * 4 * kBlock;
  if (slots_.size() < need) slots_.resize(need);
}

namespace {

// Forward-mode dual numbers over a block, one instruction at a time. Slot s
// is [v | dx | dy | dz], kBlock each. An instruction may write over one of
// its operands: every loop reads all of an element's inputs before it
// writes that element.
LIBGEOM_CLONES
void run_dual_block(const TapeInstruction* code, std::size_t ncode, double* slots, std::size_t n) {
  constexpr std::size_t B = GradientEvaluator::kBlock;
  double t0[B], t1[B];
  for (std::size_t k = 0; k < ncode; ++k) {
    const TapeInstruction& ins = code[k];
    double* o = slots + ins.out_slot * 4 * B;
    const double* a = slots + ins.a_slot * 4 * B;
    const double* b = slots + ins.b_slot * 4 * B;
    const double* c = slots + ins.c_slot * 4 * B;
    const double imm = ins.imm;
    // o = f(a) with derivative factor g(a): o.d = a.d * g.
    const auto chain = [&](auto&& value_and_factor) {
#pragma GCC ivdep
      for (std::size_t i = 0; i < n; ++i) {
        double f;
        const double v = value_and_factor(a[i], f);
        const double dx = a[B + i] * f, dy = a[2 * B + i] * f, dz = a[3 * B + i] * f;
        o[i] = v;
        o[B + i] = dx;
        o[2 * B + i] = dy;
        o[3 * B + i] = dz;
      }
    };
    // o = cond(i) ? p : q, componentwise.
    const auto pick = [&](auto&& cond, const double* p, const double* q) {
#pragma GCC ivdep
      for (std::size_t i = 0; i < n; ++i) {
        const bool w = cond(i);
        const double v = w ? p[i] : q[i], dx = w ? p[B + i] : q[B + i], dy = w ? p[2 * B + i] : q[2 * B + i],
                     dz = w ? p[3 * B + i] : q[3 * B + i];
        o[i] = v;
        o[B + i] = dx;
        o[2 * B + i] = dy;
        o[3 * B + i] = dz;
      }
    };
    // o = const (derivative 0) where cond, else a.
    const auto clamp_to = [&](auto&& cond) {
#pragma GCC ivdep
      for (std::size_t i = 0; i < n; ++i) {
        const bool w = cond(a[i]);
        const double v = w ? imm : a[i], dx = w ? 0.0 : a[B + i], dy = w ? 0.0 : a[2 * B + i],
                     dz = w ? 0.0 : a[3 * B + i];
        o[i] = v;
        o[B + i] = dx;
        o[2 * B + i] = dy;
        o[3 * B + i] = dz;
      }
    };
    switch (ins.op) {
      case TapeOp::Const:
        for (std::size_t i = 0; i < n; ++i) {
          o[i] = imm;
          o[B + i] = o[2 * B + i] = o[3 * B + i] = 0.0;
        }
        break;
      case TapeOp::Neg: chain([](double x, double& f) { f = -1.0; return -x; }); break;
      case TapeOp::Abs: chain([](double x, double& f) { f = x < 0.0 ? -1.0 : 1.0; return x < 0.0 ? -x : x; }); break;
      case TapeOp::Square: chain([](double x, double& f) { f = 2.0 * x; return x * x; }); break;
      case TapeOp::Sqrt:
        chain([](double x, double& f) {
          const double v = std::sqrt(x > 0.0 ? x : 0.0);
          f = v > 0.0 ? 0.5 / v : 0.0;
          return v;
        });
        break;
      case TapeOp::Exp:
        chain([](double x, double& f) {
          const double v = std::exp(x);
          f = v;
          return v;
        });
        break;
      case TapeOp::Log:
        chain([](double x, double& f) {
          f = x > 0.0 ? 1.0 / x : 0.0;
          return detail::op_log(x);
        });
        break;
      case TapeOp::Sin:
      case TapeOp::Cos: {
        detail::sincos_array(a, t0, t1, n);
        const bool is_sin = ins.op == TapeOp::Sin;
        const double* v = is_sin ? t0 : t1;
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) {
          const double f = is_sin ? t1[i] : -t0[i];
          const double dx = a[B + i] * f, dy = a[2 * B + i] * f, dz = a[3 * B + i] * f;
          o[i] = v[i];
          o[B + i] = dx;
          o[2 * B + i] = dy;
          o[3 * B + i] = dz;
        }
        break;
      }
      case TapeOp::PowInt:
        chain([imm](double x, double& f) {
          f = imm * std::pow(x, imm - 1.0);
          return std::pow(x, imm);
        });
        break;
      case TapeOp::PowReal:
        chain([imm](double x, double& f) {
          if (x > 0.0) {
            f = imm * std::pow(x, imm - 1.0);
            return std::pow(x, imm);
          }
          f = 0.0;
          return detail::op_pow(x, imm);
        });
        break;
      case TapeOp::Add:
        for (std::size_t q = 0; q < 4 * B; q += B) {
#pragma GCC ivdep
          for (std::size_t i = q; i < q + n; ++i) o[i] = a[i] + b[i];
        }
        break;
      case TapeOp::Sub:
        for (std::size_t q = 0; q < 4 * B; q += B) {
#pragma GCC ivdep
          for (std::size_t i = q; i < q + n; ++i) o[i] = a[i] - b[i];
        }
        break;
      case TapeOp::Mul:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) {
          const double av = a[i], bv = b[i];
          const double dx = a[B + i] * bv + av * b[B + i], dy = a[2 * B + i] * bv + av * b[2 * B + i],
                       dz = a[3 * B + i] * bv + av * b[3 * B + i];
          o[i] = av * bv;
          o[B + i] = dx;
          o[2 * B + i] = dy;
          o[3 * B + i] = dz;
        }
        break;
      case TapeOp::Div:
#pragma GCC ivdep
        for (std::size_t i = 0; i < n; ++i) {
          const double q = a[i] / b[i], inv = 1.0 / b[i];
          const double dx = (a[B + i] - q * b[B + i]) * inv, dy = (a[2 * B + i] - q * b[2 * B + i]) * inv,
                       dz = (a[3 * B + i] - q * b[3 * B + i]) * inv;
          o[i] = q;
          o[B + i] = dx;
          o[2 * B + i] = dy;
          o[3 * B + i] = dz;
        }
        break;
      case TapeOp::Min: pick([&](std::size_t i) { return b[i] < a[i]; }, b, a); break;
      case TapeOp::Max: pick([&](std::size_t i) { return a[i] < b[i]; }, b, a); break;
      case TapeOp::Select: pick([&](std::size_t i) { return a[i] < 0.0; }, b, c); break;
      case TapeOp::Atan2:
        for (std::size_t i = 0; i < n; ++i) {
          const double y = a[i], x = b[i];  // atan2(y, x)
          const double d = y * y + x * x;
          const double fy = d > 0 ? x / d : 0.0, fx = d > 0 ? -y / d : 0.0;
          const double dx = fy * a[B + i] + fx * b[B + i], dy = fy * a[2 * B + i] + fx * b[2 * B + i],
                       dz = fy * a[3 * B + i] + fx * b[3 * B + i];
          o[i] = std::atan2(y, x);
          o[B + i] = dx;
          o[2 * B + i] = dy;
          o[3 * B + i] = dz;
        }
        break;
      case TapeOp::AddImm: chain([imm](double x, double& f) { f = 1.0; return x + imm; }); break;
      case TapeOp::MulImm: chain([imm](double x, double& f) { f = imm; return x * imm; }); break;
      case TapeOp::ImmSub: chain([imm](double x, double& f) { f = -1.0; return imm - x; }); break;
      case TapeOp::DivImm: chain([imm](double x, double& f) { f = 1.0 / imm; return x / imm; }); break;
      case TapeOp::ImmDiv:
        chain([imm](double x, double& f) {
          const double v = imm / x;
          f = -v / x;
          return v;
        });
        break;
      case TapeOp::MinImm: clamp_to([imm](double x) { return imm < x; }); break;
      case TapeOp::MaxImm: clamp_to([imm](double x) { return x < imm; }); break;
      case TapeOp::Noise:
        for (std::size_t i = 0; i < n; ++i) {
          double g[3];
          const double v = detail::noise_at(detail::noise_kind(imm), detail::noise_seed(imm), a[i], b[i], c[i], g);
          double d[3];
          for (std::size_t q = 1; q <= 3; ++q)
            d[q - 1] = g[0] * a[q * B + i] + g[1] * b[q * B + i] + g[2] * c[q * B + i];
          o[i] = v;
          o[B + i] = d[0];
          o[2 * B + i] = d[1];
          o[3 * B + i] = d[2];
        }
        break;
    }
  }
}

}  // namespace

void GradientEvaluator::eval_block(const vec3* pts, std::size_t n) {
  constexpr std::size_t B = kBlock;
  double* s = slots_.data();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < 3; ++k) {
      double* slot = s + k * 4 * B;
      slot[i] = pts[i][static_cast<glm::length_t>(k)];
      for (std::size_t d = 0; d < 3; ++d) slot[(d + 1) * B + i] = d == k ? 1.0 : 0.0;
    }
  }
  const auto code = tape_.code();
  run_dual_block(code.data(), code.size(), s, n);
}

vec3 GradientEvaluator::gradient(const vec3& p, double* value) {
  eval_block(&p, 1);
  const double* r = slots_.data() + tape_.data().result_slot * 4 * kBlock;
  if (value) *value = r[0];
  return {r[kBlock], r[2 * kBlock], r[3 * kBlock]};
}

void GradientEvaluator::eval(std::span<const vec3> points, std::span<double> values,
                             std::span<vec3> gradients) {
  if (gradients.size() != points.size() || (!values.empty() && values.size() != points.size()))
    throw Error(ErrorCode::InvalidArgument,
                "GradientEvaluator::eval: outputs must have one entry per point (" +
                    std::to_string(points.size()) + " points, " +
                    std::to_string(values.size()) + " values, " +
                    std::to_string(gradients.size()) + " gradients)");
  const std::size_t rs = tape_.data().result_slot * 4 * kBlock;
  for (std::size_t i = 0; i < points.size(); i += kBlock) {
    const std::size_t m = std::min(kBlock, points.size() - i);
    eval_block(points.data() + i, m);
    const double* r = slots_.data() + rs;
    for (std::size_t j = 0; j < m; ++j) {
      gradients[i + j] = {r[kBlock + j], r[2 * kBlock + j], r[3 * kBlock + j]};
      if (!values.empty()) values[i + j] = r[j];
    }
  }
}

}  // namespace geom
