#pragma once
#include <geom/implicit/tape.hpp>

namespace geom::detail {
/// True for min/max/select instructions (those interval evaluation decides).
bool is_choice(TapeOp op) noexcept;
/// Number of SSA operands of an instruction.
int tape_arity(TapeOp op) noexcept;
/// Assign slots by liveness (fills *_slot, num_slots, result_slot, num_choices).
void allocate_slots(TapeData& t);
}  // namespace geom::detail
