// compile(): Expr DAG → SSA instruction list with hash-consing, immediates
// and liveness-based slot allocation; Tape::simplify(): removal of decided
// branches, folding of what they leave constant.
#include <geom/implicit/tape.hpp>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <geom/core/error.hpp>

#include "ops_impl.hpp"
#include "tape_impl.hpp"

namespace geom {

namespace detail {

namespace {
// Per-thread scratch of allocate_slots and Tape::simplify: they run once per
// brick and per collapse cube, where a few allocations cost as much as the
// work. (Reached through a call the compiler cannot see into: in a shared
// library each access to a thread_local is a call, which GCC would repeat
// at every use rather than keep the address.)
struct SlotScratch {
  std::vector<std::uint32_t> last_use, slot_of, free_slots;
};
[[gnu::noinline]] SlotScratch* slot_scratch() {
  thread_local SlotScratch s;
  return &s;
}
}  // namespace

void allocate_slots(TapeData& t) {
  const std::size_t n = t.code.size();
  const std::uint32_t kNever = 0xffffffffu;
  SlotScratch& sc = *slot_scratch();
  std::vector<std::uint32_t>&last_use = sc.last_use, &slot_of = sc.slot_of, &free_slots = sc.free_slots;
  last_use.assign(n + 3, kNever);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& ins = t.code[k];
    const int ar = tape_arity(ins.op);
    if (ar >= 1) last_use[ins.a] = static_cast<std::uint32_t>(k);
    if (ar >= 2) last_use[ins.b] = static_cast<std::uint32_t>(k);
    if (ar >= 3) last_use[ins.c] = static_cast<std::uint32_t>(k);
  }
  last_use[t.result] = kNever - 1;  // the result lives to the end
  slot_of.assign(n + 3, 0);
  slot_of[0] = 0;
  slot_of[1] = 1;
  slot_of[2] = 2;
  free_slots.clear();
  std::uint32_t num_slots = 3;
  // Inputs that are never read free their slots at once.
  for (std::uint32_t i = 3; i-- > 0;)
    if (last_use[i] == kNever) free_slots.push_back(i);
  for (std::size_t k = 0; k < n; ++k) {
    auto& ins = t.code[k];
    const int ar = tape_arity(ins.op);
    const std::uint32_t ops[3] = {ins.a, ins.b, ins.c};
    ins.a_slot = ar >= 1 ? slot_of[ins.a] : 0;
    ins.b_slot = ar >= 2 ? slot_of[ins.b] : 0;
    ins.c_slot = ar >= 3 ? slot_of[ins.c] : 0;
    // Operands dying here free their slots first, so the result can reuse
    // one (element-wise loops make in-place evaluation safe).
    for (int i = 0; i < ar; ++i) {
      const std::uint32_t v = ops[i];
      bool dup = false;
      for (int j = 0; j < i; ++j) dup = dup || ops[j] == v;
      if (!dup && last_use[v] == k) free_slots.push_back(slot_of[v]);
    }
    std::uint32_t s;
    if (!free_slots.empty()) {
      s = free_slots.back();
      free_slots.pop_back();
    } else {
      s = num_slots++;
    }
    ins.out_slot = s;
    const std::uint32_t id = static_cast<std::uint32_t>(k + 3);
    slot_of[id] = s;
    if (last_use[id] == kNever) free_slots.push_back(s);  // dead value
  }
  t.num_slots = num_slots;
  t.result_slot = slot_of[t.result];
  std::uint32_t choices = 0;
  for (const auto& ins : t.code) choices += is_choice(ins.op) ? 1 : 0;
  t.num_choices = choices;
}

}  // namespace detail

namespace {

struct Key {
  TapeOp op;
  std::uint32_t a, b, c;
  std::uint64_t imm;
  bool operator==(const Key&) const = default;
};
struct KeyHash {
  std::size_t operator()(const Key& k) const noexcept {
    std::uint64_t h = static_cast<std::uint64_t>(k.op) * 0x9E3779B97F4A7C15ull;
    for (std::uint64_t v : {std::uint64_t(k.a), std::uint64_t(k.b), std::uint64_t(k.c), k.imm}) {
      h ^= v + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    }
    return static_cast<std::size_t>(h);
  }
};

class Compiler {
 public:
  std::uint32_t emit(TapeOp op, std::uint32_t a = 0, std::uint32_t b = 0, std::uint32_t c = 0,
                     double imm = 0.0) {
    if ((op == TapeOp::Add || op == TapeOp::Mul) && a > b) std::swap(a, b);
    const Key key{op, a, b, c, std::bit_cast<std::uint64_t>(imm)};
    auto it = memo_.find(key);
    if (it != memo_.end()) return it->second;
    TapeInstruction ins;
    ins.op = op;
    ins.a = a;
    ins.b = b;
    ins.c = c;
    ins.imm = imm;
    data_.code.push_back(ins);
    const auto id = static_cast<std::uint32_t>(data_.code.size() + 2);
    memo_.emplace(key, id);
    if (op == TapeOp::Const) const_value_.emplace(id, imm);
    return id;
  }

  bool constant(std::uint32_t id, double* v) const {
    auto it = const_value_.find(id);
    if (it == const_value_.end()) return false;
    *v = it->second;
    return true;
  }

  std::uint32_t node(const Expr& e, const std::uint32_t* o) {
    const double k = e.node().constant;
    double ca = 0, cb = 0;
    const bool a_const = arity(e.op()) >= 1 && constant(o[0], &ca);
    const bool b_const = arity(e.op()) >= 2 && constant(o[1], &cb);
    switch (e.op()) {
      case Op::X: return 0;
      case Op::Y: return 1;
      case Op::Z: return 2;
      case Op::Const: return emit(TapeOp::Const, 0, 0, 0, k);
      case Op::Neg: return emit(TapeOp::Neg, o[0]);
      case Op::Abs: return emit(TapeOp::Abs, o[0]);
      case Op::Square: return emit(TapeOp::Square, o[0]);
      case Op::Sqrt: return emit(TapeOp::Sqrt, o[0]);
      case Op::Exp: return emit(TapeOp::Exp, o[0]);
      case Op::Log: return emit(TapeOp::Log, o[0]);
      case Op::Sin: return emit(TapeOp::Sin, o[0]);
      case Op::Cos: return emit(TapeOp::Cos, o[0]);
      case Op::Pow:
        return emit(detail::is_int_exponent(k) ? TapeOp::PowInt : TapeOp::PowReal, o[0], 0, 0, k);
      case Op::Add:
        if (b_const) return emit(TapeOp::AddImm, o[0], 0, 0, cb);
        if (a_const) return emit(TapeOp::AddImm, o[1], 0, 0, ca);
        return emit(TapeOp::Add, o[0], o[1]);
      case Op::Sub:
        if (b_const) return emit(TapeOp::AddImm, o[0], 0, 0, -cb);  // a − c == a + (−c) exactly
        if (a_const) return emit(TapeOp::ImmSub, o[1], 0, 0, ca);
        return emit(TapeOp::Sub, o[0], o[1]);
      case Op::Mul:
        if (b_const) return emit(TapeOp::MulImm, o[0], 0, 0, cb);
        if (a_const) return emit(TapeOp::MulImm, o[1], 0, 0, ca);
        return emit(TapeOp::Mul, o[0], o[1]);
      case Op::Div:
        if (b_const) return emit(TapeOp::DivImm, o[0], 0, 0, cb);
        if (a_const) return emit(TapeOp::ImmDiv, o[1], 0, 0, ca);
        return emit(TapeOp::Div, o[0], o[1]);
      case Op::Min:
        if (b_const) return emit(TapeOp::MinImm, o[0], 0, 0, cb);
        if (a_const) return emit(TapeOp::MinImm, o[1], 0, 0, ca);
        return emit(TapeOp::Min, o[0], o[1]);
      case Op::Max:
        if (b_const) return emit(TapeOp::MaxImm, o[0], 0, 0, cb);
        if (a_const) return emit(TapeOp::MaxImm, o[1], 0, 0, ca);
        return emit(TapeOp::Max, o[0], o[1]);
      case Op::Atan2: return emit(TapeOp::Atan2, o[0], o[1]);
      case Op::Select: return emit(TapeOp::Select, o[0], o[1], o[2]);
      case Op::Noise: return emit(TapeOp::Noise, o[0], o[1], o[2], k);
    }
    LIBGEOM_ASSERT(false, "compile: unknown operator");
    return 0;
  }

  Tape run(const Expr& root) {
    std::unordered_map<const void*, std::uint32_t> ids;
    std::vector<std::pair<Expr, bool>> stack{{root, false}};
    while (!stack.empty()) {
      auto [e, expanded] = stack.back();
      stack.pop_back();
      if (ids.count(e.id())) continue;
      const auto& ops = e.node().operands;
      if (!expanded && !ops.empty()) {
        stack.push_back({e, true});
        for (auto it = ops.rbegin(); it != ops.rend(); ++it)
          if (!ids.count(it->id())) stack.push_back({*it, false});
        continue;
      }
      std::uint32_t o[3] = {0, 0, 0};
      for (std::size_t i = 0; i < ops.size(); ++i) o[i] = ids.at(ops[i].id());
      ids.emplace(e.id(), node(e, o));
    }
    data_.result = ids.at(root.id());
    detail::allocate_slots(data_);
    // Constants that became immediates leave dead Const instructions behind:
    // simplifying with no decided choice is exactly dead-code elimination.
    const Tape full(std::make_shared<const detail::TapeData>(std::move(data_)));
    return full.simplify(std::vector<Choice>(full.size(), Choice::Both));
  }

 private:
  detail::TapeData data_;
  std::unordered_map<Key, std::uint32_t, KeyHash> memo_;
  std::unordered_map<std::uint32_t, double> const_value_;
};

}  // namespace

Tape compile(const Expr& field) { return Compiler().run(field); }

namespace {

// Tape::simplify's alias entries: an SSA id, or kConst | an index into its
// constants; kNone: no alias.
constexpr std::uint32_t kConst = 0x80000000u, kNone = 0xFFFFFFFFu;

// The constant value of SSA id v, if it has one.
std::optional<double> constant(std::uint32_t v, const std::vector<std::uint32_t>& alias,
                               const std::vector<double>& consts) {
  const std::uint32_t a = alias[v];
  if (!(a & kConst)) return std::nullopt;
  return consts[a & ~kConst];
}

// The value of an instruction all of whose operands are constants, computed
// as the point evaluator computes it (one IEEE operation, or a comparison),
// when it is finite; nothing for other instructions.
std::optional<double> fold(const TapeInstruction& ins, const std::vector<std::uint32_t>& alias,
                           const std::vector<double>& consts) {
  if (ins.op == TapeOp::Const) return ins.imm;
  const int ar = detail::tape_arity(ins.op);
  if (ar < 1 || ar > 2) return std::nullopt;
  const std::optional<double> x = constant(ins.a, alias, consts);
  if (!x) return std::nullopt;
  std::optional<double> y;
  if (ar == 2 && !(y = constant(ins.b, alias, consts))) return std::nullopt;
  const double a = *x, b = y.value_or(0.0), imm = ins.imm;
  double r = 0.0;
  switch (ins.op) {
    case TapeOp::Neg: r = -a; break;
    case TapeOp::Abs: r = std::fabs(a); break;
    case TapeOp::Square: r = a * a; break;
    case TapeOp::Add: r = a + b; break;
    case TapeOp::Sub: r = a - b; break;
    case TapeOp::Mul: r = a * b; break;
    case TapeOp::Div: r = a / b; break;
    case TapeOp::Min: r = b < a ? b : a; break;
    case TapeOp::Max: r = a < b ? b : a; break;
    case TapeOp::AddImm: r = a + imm; break;
    case TapeOp::MulImm: r = a * imm; break;
    case TapeOp::ImmSub: r = imm - a; break;
    case TapeOp::DivImm: r = a / imm; break;
    case TapeOp::ImmDiv: r = imm / a; break;
    case TapeOp::MinImm: r = imm < a ? imm : a; break;
    case TapeOp::MaxImm: r = a < imm ? imm : a; break;
    default: return std::nullopt;  // (sqrt, exp, sin, ...: the evaluators' own approximations)
  }
  if (!std::isfinite(r)) return std::nullopt;
  return r;
}

// The operand an instruction equals exactly, whatever its value: x - (+0),
// x + (-0), -0 + x, x * 1, 1 * x, x / 1 (and the immediate forms); kNone
// otherwise. (x + (+0) is not: -0 + +0 is +0.)
std::uint32_t identity(const TapeInstruction& ins, const std::vector<std::uint32_t>& alias,
                       const std::vector<double>& consts) {
  const auto is = [&](std::uint32_t v, double want) {
    const std::optional<double> c = constant(v, alias, consts);
    return c && *c == want && std::signbit(*c) == std::signbit(want);
  };
  switch (ins.op) {
    case TapeOp::Sub: return is(ins.b, 0.0) ? alias[ins.a] : kNone;
    case TapeOp::Add:
      if (is(ins.b, -0.0)) return alias[ins.a];
      return is(ins.a, -0.0) ? alias[ins.b] : kNone;
    case TapeOp::Mul:
      if (is(ins.b, 1.0)) return alias[ins.a];
      return is(ins.a, 1.0) ? alias[ins.b] : kNone;
    case TapeOp::Div: return is(ins.b, 1.0) ? alias[ins.a] : kNone;
    case TapeOp::AddImm: return ins.imm == 0.0 && std::signbit(ins.imm) ? alias[ins.a] : kNone;
    case TapeOp::MulImm:
    case TapeOp::DivImm: return ins.imm == 1.0 ? alias[ins.a] : kNone;
    default: return kNone;
  }
}

}  // namespace

namespace {
struct SimplifyScratch {
  std::vector<std::uint32_t> alias, new_id, const_id;
  std::vector<double> consts;
  std::vector<char> kept, needed;
};
[[gnu::noinline]] SimplifyScratch* simplify_scratch() {
  thread_local SimplifyScratch s;
  return &s;
}
}  // namespace

Tape Tape::simplify(std::span<const Choice> choices) const {
  if (!data_) return *this;
  const auto& code = data_->code;
  const std::size_t n = code.size();
  if (choices.size() != n)
    throw Error(ErrorCode::InvalidArgument,
                "Tape::simplify: needs one choice per instruction (" + std::to_string(n) +
                    " instructions, " + std::to_string(choices.size()) + " choices)");
  // alias[v]: the value that v equals on the box; constants are encoded as
  // kConst | index into `consts`.
  SimplifyScratch& sc = *simplify_scratch();  // (see slot_scratch)
  std::vector<std::uint32_t>&alias = sc.alias, &new_id = sc.new_id, &const_id = sc.const_id;
  std::vector<double>& consts = sc.consts;
  std::vector<char>&kept = sc.kept, &needed = sc.needed;
  alias.assign(n + 3, 0);
  consts.clear();
  for (std::uint32_t i = 0; i < 3; ++i) alias[i] = i;
  kept.assign(n, 0);
  for (std::size_t k = 0; k < n; ++k) {
    const auto& ins = code[k];
    const std::uint32_t id = static_cast<std::uint32_t>(k + 3);
    const Choice ch = choices[k];
    if (detail::is_choice(ins.op) && ch != Choice::Both) {
      if (ins.op == TapeOp::Select) {
        alias[id] = alias[ch == Choice::First ? ins.b : ins.c];
      } else if (ch == Choice::First) {
        alias[id] = alias[ins.a];
      } else if (ins.op == TapeOp::MinImm || ins.op == TapeOp::MaxImm) {
        consts.push_back(ins.imm);
        alias[id] = kConst | static_cast<std::uint32_t>(consts.size() - 1);
      } else {
        alias[id] = alias[ins.b];
      }
      continue;
    }
    // Constants: folded where every operand is one (the operations whose
    // result is the same correctly rounded one the evaluators compute, so
    // the tape stays exact), and the identities x - (+0), x + (-0), x * 1,
    // x / 1 dropped (what a decided smooth minimum leaves: min(a, b) -
    // (r/4) 0^2).
    if (const std::optional<double> c = fold(ins, alias, consts)) {
      consts.push_back(*c);
      alias[id] = kConst | static_cast<std::uint32_t>(consts.size() - 1);
      continue;
    }
    if (const std::uint32_t same = identity(ins, alias, consts); same != kNone) {
      alias[id] = same;
      continue;
    }
    alias[id] = id;
    kept[k] = 1;
  }
  // Liveness from the result backwards.
  needed.assign(n + 3, 0);
  const std::uint32_t result = alias[data_->result];
  if (!(result & kConst)) needed[result] = 1;
  for (std::size_t k = n; k-- > 0;) {
    if (!kept[k] || !needed[k + 3]) continue;
    const auto& ins = code[k];
    const int ar = detail::tape_arity(ins.op);
    const std::uint32_t ops[3] = {ins.a, ins.b, ins.c};
    for (int i = 0; i < ar; ++i) {
      const std::uint32_t v = alias[ops[i]];
      if (!(v & kConst)) needed[v] = 1;
    }
  }
  detail::TapeData out;
  std::size_t live = 0;
  for (std::size_t k = 0; k < n; ++k) live += kept[k] && needed[k + 3] ? 1 : 0;
  out.code.reserve(live + consts.size());
  new_id.assign(n + 3, 0);
  for (std::uint32_t i = 0; i < 3; ++i) new_id[i] = i;
  const_id.assign(consts.size(), 0);
  const auto emit_const = [&](std::uint32_t ci) {
    if (!const_id[ci]) {
      TapeInstruction c;
      c.op = TapeOp::Const;
      c.imm = consts[ci];
      out.code.push_back(c);
      const_id[ci] = static_cast<std::uint32_t>(out.code.size() + 2);
    }
    return const_id[ci];
  };
  const auto resolve = [&](std::uint32_t v) {
    const std::uint32_t a = alias[v];
    return (a & kConst) ? emit_const(a & ~kConst) : new_id[a];
  };
  for (std::size_t k = 0; k < n; ++k) {
    if (!kept[k] || !needed[k + 3]) continue;
    TapeInstruction ins = code[k];
    const int ar = detail::tape_arity(ins.op);
    if (ar >= 1) ins.a = resolve(ins.a);
    if (ar >= 2) ins.b = resolve(ins.b);
    if (ar >= 3) ins.c = resolve(ins.c);
    out.code.push_back(ins);
    new_id[k + 3] = static_cast<std::uint32_t>(out.code.size() + 2);
  }
  out.result = resolve(data_->result);
  detail::allocate_slots(out);
  return Tape(std::make_shared<const detail::TapeData>(std::move(out)));
}

Tape simplify(const Tape& tape, const Box3& box) {
  IntervalEvaluator ev(tape);
  (void)ev.eval(box);
  return ev.simplify();
}

}  // namespace geom
