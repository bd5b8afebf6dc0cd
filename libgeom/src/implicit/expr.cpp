#include <geom/implicit/expr.hpp>

#include <cmath>
#include <sstream>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include <geom/core/error.hpp>

#include "ops_impl.hpp"
#include "core/format_impl.hpp"

namespace geom {

namespace detail {
ExprNode::~ExprNode() {
  std::vector<std::shared_ptr<const ExprNode>> pending;
  const auto take = [&pending](std::vector<Expr>& ops) {
    for (auto& e : ops) {
      auto p = e.release_node();
      if (p && p.use_count() == 1) pending.push_back(std::move(p));
    }
    ops.clear();
  };
  take(operands);
  while (!pending.empty()) {
    std::shared_ptr<const ExprNode> p = std::move(pending.back());
    pending.pop_back();
    // Sole owner: empty its operands before it dies, so its destructor
    // has nothing to recurse into.
    take(const_cast<ExprNode&>(*p).operands);
  }
}
}  // namespace detail

int arity(Op op) noexcept {
  switch (op) {
    case Op::X: case Op::Y: case Op::Z: case Op::Const: return 0;
    case Op::Neg: case Op::Abs: case Op::Square: case Op::Sqrt: case Op::Exp:
    case Op::Log: case Op::Sin: case Op::Cos: case Op::Pow: return 1;
    case Op::Select: case Op::Noise: return 3;
    default: return 2;
  }
}

const char* op_name(Op op) noexcept {
  switch (op) {
    case Op::X: return "x";
    case Op::Y: return "y";
    case Op::Z: return "z";
    case Op::Const: return "const";
    case Op::Neg: return "neg";
    case Op::Abs: return "abs";
    case Op::Square: return "square";
    case Op::Sqrt: return "sqrt";
    case Op::Exp: return "exp";
    case Op::Log: return "log";
    case Op::Sin: return "sin";
    case Op::Cos: return "cos";
    case Op::Pow: return "pow";
    case Op::Add: return "add";
    case Op::Sub: return "sub";
    case Op::Mul: return "mul";
    case Op::Div: return "div";
    case Op::Min: return "min";
    case Op::Max: return "max";
    case Op::Atan2: return "atan2";
    case Op::Select: return "select";
    case Op::Noise: return "noise";
  }
  return "?";
}

namespace {

Expr leaf(Op op) {
  auto n = std::make_shared<detail::ExprNode>();
  n->op = op;
  return Expr(std::shared_ptr<const detail::ExprNode>(std::move(n)));
}

bool is_const(const Expr& e, double v) { return e.is_constant() && e.value() == v; }

}  // namespace

Expr::Expr() : Expr(0.0) {}

Expr::Expr(double value) {
  auto n = std::make_shared<detail::ExprNode>();
  n->op = Op::Const;
  n->constant = value;
  node_ = std::move(n);
}

Op Expr::op() const noexcept { return node_->op; }
double Expr::value() const noexcept { return node_->op == Op::Const ? node_->constant : 0.0; }
double Expr::exponent() const noexcept { return node_->op == Op::Pow ? node_->constant : 0.0; }

Expr Expr::operand(int i) const {
  if (i < 0 || i >= static_cast<int>(node_->operands.size()))
    throw Error(ErrorCode::InvalidArgument,
                "Expr::operand: index " + std::to_string(i) + " out of range for " +
                    op_name(node_->op) + " with " +
                    std::to_string(node_->operands.size()) + " operands");
  return node_->operands[static_cast<std::size_t>(i)];
}

Expr Expr::make(Op op, std::span<const Expr> operands, double constant) {
  if (static_cast<int>(operands.size()) != arity(op))
    throw Error(ErrorCode::InvalidArgument,
                std::string("Expr::make: ") + op_name(op) + " takes " +
                    std::to_string(arity(op)) + " operands, got " +
                    std::to_string(operands.size()));
  if (op == Op::X) return x();
  if (op == Op::Y) return y();
  if (op == Op::Z) return z();
  if (op == Op::Const) return Expr(constant);
  if (op == Op::Noise && !(constant >= 0.0 && constant < 8589934592.0 && constant == std::floor(constant)))
    throw Error(ErrorCode::InvalidArgument,
                "Expr::make: noise takes kind * 2^32 + seed (an integer in [0, 2^33)) as its constant, got " +
                    detail::num(constant));
  // Constant folding: the same scalar kernel as the evaluators, so a folded
  // constant equals what the tape would have computed.
  bool all_const = true;
  for (const auto& e : operands) all_const = all_const && e.is_constant();
  if (all_const) {
    const double a = operands.size() > 0 ? operands[0].value() : 0.0;
    const double b = operands.size() > 1 ? operands[1].value() : 0.0;
    const double c = operands.size() > 2 ? operands[2].value() : 0.0;
    return Expr(detail::apply_scalar(op, a, b, c, constant));
  }
  auto n = std::make_shared<detail::ExprNode>();
  n->op = op;
  n->constant = constant;
  n->operands.assign(operands.begin(), operands.end());
  return Expr(std::shared_ptr<const detail::ExprNode>(std::move(n)));
}

std::size_t Expr::node_count() const {
  std::unordered_set<const void*> seen;
  std::vector<const detail::ExprNode*> stack{node_.get()};
  while (!stack.empty()) {
    const auto* n = stack.back();
    stack.pop_back();
    if (!seen.insert(n).second) continue;
    for (const auto& o : n->operands) stack.push_back(&o.node());
  }
  return seen.size();
}

Expr Expr::remap(const Expr& nx, const Expr& ny, const Expr& nz) const {
  std::unordered_map<const void*, Expr> memo;
  // Iterative post-order so that deep DAGs do not exhaust the stack.
  std::vector<std::pair<Expr, bool>> stack{{*this, false}};
  while (!stack.empty()) {
    auto [e, expanded] = stack.back();
    stack.pop_back();
    if (memo.count(e.id())) continue;
    const Op op = e.op();
    if (op == Op::X) { memo.emplace(e.id(), nx); continue; }
    if (op == Op::Y) { memo.emplace(e.id(), ny); continue; }
    if (op == Op::Z) { memo.emplace(e.id(), nz); continue; }
    if (op == Op::Const) { memo.emplace(e.id(), e); continue; }
    if (!expanded) {
      stack.push_back({e, true});
      for (const auto& o : e.node().operands)
        if (!memo.count(o.id())) stack.push_back({o, false});
      continue;
    }
    std::vector<Expr> ops;
    ops.reserve(e.node().operands.size());
    for (const auto& o : e.node().operands) ops.push_back(memo.at(o.id()));
    memo.emplace(e.id(), make(op, ops, e.node().constant));
  }
  return memo.at(id());
}

double Expr::evaluate(const vec3& p) const {
  std::unordered_map<const void*, double> memo;
  std::vector<std::pair<const detail::ExprNode*, bool>> stack{{node_.get(), false}};
  while (!stack.empty()) {
    auto [n, expanded] = stack.back();
    stack.pop_back();
    if (memo.count(n)) continue;
    switch (n->op) {
      case Op::X: memo[n] = p.x; continue;
      case Op::Y: memo[n] = p.y; continue;
      case Op::Z: memo[n] = p.z; continue;
      case Op::Const: memo[n] = n->constant; continue;
      default: break;
    }
    if (!expanded) {
      stack.push_back({n, true});
      for (const auto& o : n->operands) stack.push_back({&o.node(), false});
      continue;
    }
    double v[3] = {0, 0, 0};
    for (std::size_t i = 0; i < n->operands.size(); ++i) v[i] = memo.at(&n->operands[i].node());
    memo[n] = detail::apply_scalar(n->op, v[0], v[1], v[2], n->constant);
  }
  return memo.at(node_.get());
}

namespace {
void print(std::ostringstream& s, const Expr& e, int depth) {
  if (depth > 64) {
    s << "...";
    return;
  }
  const auto& n = e.node();
  switch (n.op) {
    case Op::X: s << "x"; return;
    case Op::Y: s << "y"; return;
    case Op::Z: s << "z"; return;
    case Op::Const: s << detail::num(n.constant); return;
    case Op::Neg: s << "-("; print(s, n.operands[0], depth + 1); s << ")"; return;
    case Op::Add: case Op::Sub: case Op::Mul: case Op::Div: {
      const char* sym = n.op == Op::Add ? " + " : n.op == Op::Sub ? " - " : n.op == Op::Mul ? "*" : "/";
      s << "(";
      print(s, n.operands[0], depth + 1);
      s << sym;
      print(s, n.operands[1], depth + 1);
      s << ")";
      return;
    }
    case Op::Pow:
      s << "pow(";
      print(s, n.operands[0], depth + 1);
      s << ", " << detail::num(n.constant) << ")";
      return;
    case Op::Noise: {
      s << (detail::noise_kind(n.constant) == NoiseKind::Value ? "value_noise(" : "noise(");
      for (std::size_t i = 0; i < 3; ++i) {
        if (i) s << ", ";
        print(s, n.operands[i], depth + 1);
      }
      if (const auto seed = detail::noise_seed(n.constant)) s << ", " << seed;
      s << ")";
      return;
    }
    default:
      s << op_name(n.op) << "(";
      for (std::size_t i = 0; i < n.operands.size(); ++i) {
        if (i) s << ", ";
        print(s, n.operands[i], depth + 1);
      }
      s << ")";
  }
}
}  // namespace

std::string Expr::to_string() const {
  std::ostringstream s;  // (numbers in their shortest round-trip form)
  print(s, *this, 0);
  return s.str();
}

Expr x() {
  static const Expr e = leaf(Op::X);
  return e;
}
Expr y() {
  static const Expr e = leaf(Op::Y);
  return e;
}
Expr z() {
  static const Expr e = leaf(Op::Z);
  return e;
}

namespace {
Expr make1(Op op, const Expr& a, double c = 0.0) {
  const Expr ops[1] = {a};
  return Expr::make(op, ops, c);
}
Expr make2(Op op, const Expr& a, const Expr& b) {
  const Expr ops[2] = {a, b};
  return Expr::make(op, ops);
}
}  // namespace

Expr operator+(const Expr& a, const Expr& b) {
  if (is_const(a, 0.0)) return b;
  if (is_const(b, 0.0)) return a;
  return make2(Op::Add, a, b);
}
Expr operator-(const Expr& a, const Expr& b) {
  if (is_const(b, 0.0)) return a;
  return make2(Op::Sub, a, b);
}
Expr operator*(const Expr& a, const Expr& b) {
  if (is_const(a, 1.0)) return b;
  if (is_const(b, 1.0)) return a;
  return make2(Op::Mul, a, b);
}
Expr operator/(const Expr& a, const Expr& b) {
  if (is_const(b, 1.0)) return a;
  return make2(Op::Div, a, b);
}
Expr operator-(const Expr& a) {
  if (a.op() == Op::Neg) return a.operand(0);
  return make1(Op::Neg, a);
}
Expr abs(const Expr& a) { return make1(Op::Abs, a); }
Expr square(const Expr& a) { return make1(Op::Square, a); }
Expr sqrt(const Expr& a) { return make1(Op::Sqrt, a); }
Expr exp(const Expr& a) { return make1(Op::Exp, a); }
Expr log(const Expr& a) { return make1(Op::Log, a); }
Expr sin(const Expr& a) { return make1(Op::Sin, a); }
Expr cos(const Expr& a) { return make1(Op::Cos, a); }
Expr pow(const Expr& a, double c) {
  if (!std::isfinite(c))
    throw Error(ErrorCode::InvalidArgument,
                "pow: the exponent must be finite, got " + detail::num(c));
  if (c == 1.0) return a;
  if (c == 2.0) return square(a);
  if (c == 0.0) return Expr(1.0);
  return make1(Op::Pow, a, c);
}
Expr min(const Expr& a, const Expr& b) {
  if (a.id() == b.id()) return a;
  return make2(Op::Min, a, b);
}
Expr max(const Expr& a, const Expr& b) {
  if (a.id() == b.id()) return a;
  return make2(Op::Max, a, b);
}
Expr atan2(const Expr& y, const Expr& x) { return make2(Op::Atan2, y, x); }
Expr clamp(const Expr& a, double lo, double hi) {
  if (!(lo <= hi))
    throw Error(ErrorCode::InvalidArgument,
                "clamp: needs lo <= hi, got lo=" + detail::num(lo) + " > hi=" + detail::num(hi));
  return min(max(a, Expr(lo)), Expr(hi));
}
Expr select(const Expr& c, const Expr& a, const Expr& b) {
  const Expr ops[3] = {c, a, b};
  return Expr::make(Op::Select, ops);
}
Expr mix(const Expr& a, const Expr& b, const Expr& t) { return a + (b - a) * t; }

namespace {
template <class F>
Expr balanced(std::span<const Expr> terms, F combine) {
  if (terms.size() == 1) return terms[0];
  const std::size_t half = terms.size() / 2;
  return combine(balanced(terms.subspan(0, half), combine), balanced(terms.subspan(half), combine));
}
}  // namespace

Expr min(std::span<const Expr> terms) {
  if (terms.empty()) throw Error(ErrorCode::InvalidArgument, "min: needs at least one term");
  return balanced(terms, [](const Expr& a, const Expr& b) { return min(a, b); });
}
Expr max(std::span<const Expr> terms) {
  if (terms.empty()) throw Error(ErrorCode::InvalidArgument, "max: needs at least one term");
  return balanced(terms, [](const Expr& a, const Expr& b) { return max(a, b); });
}
Expr sum(std::span<const Expr> terms) {
  if (terms.empty()) return Expr(0.0);
  return balanced(terms, [](const Expr& a, const Expr& b) { return a + b; });
}
Expr length(const Expr& a, const Expr& b) { return sqrt(square(a) + square(b)); }
Expr length(const Expr& a, const Expr& b, const Expr& c) {
  return sqrt(square(a) + square(b) + square(c));
}

}  // namespace geom
