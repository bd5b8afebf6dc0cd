#pragma once
#include <geom/implicit/tape.hpp>

namespace geom::detail {
/// True for min/max/select instructions (those interval evaluation decides).
inline bool is_choice(TapeOp op) noexcept {
  return op == TapeOp::Min || op == TapeOp::Max || op == TapeOp::MinImm || op == TapeOp::MaxImm ||
         op == TapeOp::Select;
}
/// Number of SSA operands of an instruction.
inline int tape_arity(TapeOp op) noexcept {
  switch (op) {
    case TapeOp::Const: return 0;
    case TapeOp::Add: case TapeOp::Sub: case TapeOp::Mul: case TapeOp::Div:
    case TapeOp::Min: case TapeOp::Max: case TapeOp::Atan2: return 2;
    case TapeOp::Select: case TapeOp::Noise: return 3;
    default: return 1;
  }
}
/// Assign slots by liveness (fills *_slot, num_slots, result_slot, num_choices).
void allocate_slots(TapeData& t);
}  // namespace geom::detail
