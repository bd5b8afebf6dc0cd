#pragma once
/// @file
/// The compiled form of a field: a Tape (flat instruction list over numbered
/// slots) and the evaluators that run it: points in batches, intervals over
/// boxes (with min/max choices that shorten the tape), and gradients by
/// forward-mode automatic differentiation.
///
/// Evaluators hold scratch memory: use one evaluator per thread over a shared
/// Tape (tapes are immutable and cheap to copy).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <geom/core/box.hpp>
#include <geom/core/interval.hpp>
#include <geom/core/types.hpp>
#include <geom/implicit/expr.hpp>

namespace geom {

/// Instruction codes of a tape. `Imm` forms take their second operand from
/// the instruction's constant (SubImm: a - c, ImmSub: c - a, ...).
enum class TapeOp : std::uint8_t {
  Const,
  Neg, Abs, Square, Sqrt, Exp, Log, Sin, Cos, PowInt, PowReal,
  Add, Sub, Mul, Div, Min, Max, Atan2,
  AddImm, MulImm, ImmSub, DivImm, ImmDiv, MinImm, MaxImm,
  Select,
  Noise,  ///< noise(a, b, c); imm packs the kind and seed
};

/// One instruction. Operands name values in SSA form (0, 1, 2 are x, y, z;
/// instruction k defines value k + 3), and, for evaluation, the slots where
/// those values live (slots are reused once a value is dead).
struct TapeInstruction {
  TapeOp op;
  std::uint32_t a = 0, b = 0, c = 0;                       // SSA operands
  std::uint32_t out_slot = 0, a_slot = 0, b_slot = 0, c_slot = 0;
  double imm = 0.0;                                        // constant operand
};

/// Outcome of a min/max/select on a box, recorded by interval evaluation.
enum class Choice : std::uint8_t { Both = 0, First = 1, Second = 2 };

namespace detail {
struct TapeData {
  std::vector<TapeInstruction> code;
  std::uint32_t num_slots = 3;
  std::uint32_t result = 0;       // SSA id of the result
  std::uint32_t result_slot = 0;  // slot of the result
  std::uint32_t num_choices = 0;  // instructions that can be decided
};
}  // namespace detail

/// A compiled field. Immutable; copies share the instructions.
class Tape {
 public:
  Tape() = default;
  explicit Tape(std::shared_ptr<const detail::TapeData> data) : data_(std::move(data)) {}

  /// Number of instructions (the cost of one point evaluation).
  [[nodiscard]] std::size_t size() const noexcept { return data_ ? data_->code.size() : 0; }
  [[nodiscard]] std::uint32_t num_slots() const noexcept { return data_ ? data_->num_slots : 3; }
  /// Number of min/max/select instructions (those simplify() can remove).
  [[nodiscard]] std::uint32_t num_choices() const noexcept { return data_ ? data_->num_choices : 0; }
  [[nodiscard]] std::span<const TapeInstruction> code() const noexcept {
    return data_ ? std::span<const TapeInstruction>(data_->code) : std::span<const TapeInstruction>();
  }
  [[nodiscard]] const detail::TapeData& data() const noexcept { return *data_; }
  [[nodiscard]] bool valid() const noexcept { return data_ != nullptr; }

  /// The tape without the branches that `choices` (one per instruction, as
  /// recorded by IntervalEvaluator) decide, with dead instructions removed and
  /// slots reallocated. On every point of the box the choices were recorded
  /// on, it computes exactly the same value as this tape. O(size()).
  [[nodiscard]] Tape simplify(std::span<const Choice> choices) const;

 private:
  std::shared_ptr<const detail::TapeData> data_;
};

/// Flatten a field into a tape: identical subtrees are merged (hash-consing),
/// constants folded, constant operands turned into immediates, and slots
/// allocated by liveness. O(number of DAG nodes).
[[nodiscard]] Tape compile(const Expr& field);

/// Batch point evaluation. Points are processed in blocks of kBlock in
/// structure-of-arrays form: one pass of the tape per block, a tight loop per
/// instruction (vectorized; AVX2/AVX-512 chosen at run time where available).
class PointEvaluator {
 public:
  static constexpr std::size_t kBlock = 256;
  explicit PointEvaluator(Tape tape);

  [[nodiscard]] const Tape& tape() const noexcept { return tape_; }
  /// Switch to another tape (e.g. a simplified one) reusing the scratch memory.
  void set_tape(Tape tape);

  [[nodiscard]] double eval(const vec3& p);
  /// out[i] = f(points[i]); sizes must match (@throws Error otherwise).
  void eval(std::span<const vec3> points, std::span<double> out);
  /// Structure-of-arrays form: out[i] = f(xs[i], ys[i], zs[i]) for i < n.
  void eval(const double* xs, const double* ys, const double* zs, double* out, std::size_t n);

 private:
  void eval_block(const double* xs, const double* ys, const double* zs, double* out, std::size_t n);
  Tape tape_;
  std::vector<double> slots_;
};

/// Interval evaluation over boxes: a conservative range of the field (the
/// true range is always inside), and for every min/max/select the side that
/// decides it on the whole box (choices()), from which simplify() derives a
/// shorter tape valid on that box and every box inside it.
class IntervalEvaluator {
 public:
  explicit IntervalEvaluator(Tape tape);
  [[nodiscard]] const Tape& tape() const noexcept { return tape_; }
  void set_tape(Tape tape);

  [[nodiscard]] Interval eval(const Box3& box);
  [[nodiscard]] Interval eval(const Interval& x, const Interval& y, const Interval& z);
  /// Choices recorded by the last eval(), one per instruction.
  [[nodiscard]] std::span<const Choice> choices() const noexcept { return choices_; }
  /// True when the last eval() decided at least one choice.
  [[nodiscard]] bool has_decided_choices() const noexcept { return decided_ > 0; }
  /// tape().simplify(choices()).
  [[nodiscard]] Tape simplify() const;

 private:
  Tape tape_;
  std::vector<Interval> slots_;
  std::vector<Choice> choices_;
  std::size_t decided_ = 0;
};

/// Value and exact gradient by forward-mode automatic differentiation. At the
/// kinks of min/max/abs/select the derivative of the side the point evaluator
/// takes is used (ties: the first operand of min/max; abs'(0) = +1).
class GradientEvaluator {
 public:
  static constexpr std::size_t kBlock = 64;
  explicit GradientEvaluator(Tape tape);
  [[nodiscard]] const Tape& tape() const noexcept { return tape_; }
  void set_tape(Tape tape);

  /// Gradient at p; the value goes to *value when given.
  [[nodiscard]] vec3 gradient(const vec3& p, double* value = nullptr);
  /// values[i] = f(points[i]) (values may be empty), gradients[i] = ∇f(points[i]).
  void eval(std::span<const vec3> points, std::span<double> values, std::span<vec3> gradients);

 private:
  void eval_block(const vec3* points, std::size_t n);
  Tape tape_;
  // Structure of arrays: slot s holds kBlock values, then kBlock d/dx,
  // d/dy and d/dz (so every instruction is a vectorizable loop).
  std::vector<double> slots_;
};

/// Shortened tape for a box: intervals over the box, then simplify().
[[nodiscard]] Tape simplify(const Tape& tape, const Box3& box);

}  // namespace geom
