#pragma once
/// @file
/// geom::Expr: an immutable handle to a node of a shared expression DAG over
/// the coordinates x, y, z: a scalar field R³ → R.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <geom/core/types.hpp>

namespace geom {

/// Operators of the expression language. Arity: 0 for the leaves, 1 for the
/// unary functions, 2 for the binary ones, 3 for Select.
enum class Op : std::uint8_t {
  // leaves
  X, Y, Z, Const,
  // unary
  Neg, Abs, Square, Sqrt, Exp, Log, Sin, Cos,
  Pow,  ///< a^c for a constant exponent c (integer c: any a; otherwise a clipped at 0)
  // binary
  Add, Sub, Mul, Div, Min, Max, Atan2,
  // ternary
  Select,  ///< select(c, a, b) = a where c < 0, else b
  Noise,   ///< noise(px, py, pz): lattice noise, kind and seed packed in the constant (noise.hpp)
};

/// Number of operands of an operator (Noise: 3, the point).
[[nodiscard]] int arity(Op op) noexcept;
/// Lower-case name of an operator ("add", "sqrt", ...).
[[nodiscard]] const char* op_name(Op op) noexcept;

namespace detail {
struct ExprNode;
}

/// A scalar field over R³, as a node of an immutable expression DAG.
///
/// Expressions are cheap to copy (a shared pointer) and never change; the
/// arithmetic operators and functions below build new nodes that share their
/// operands, so a subexpression used many times is stored once. Build fields
/// with x(), y(), z(), constants and the operators; evaluate them by
/// compile()-ing to a Tape (see tape.hpp). Construction constant-folds
/// operations on constants and drops identities (e + 0, e * 1).
class Expr {
 public:
  /// The constant 0.
  Expr();
  /// A constant (implicit, so `2.0 * x()` reads naturally).
  Expr(double value);  // NOLINT(google-explicit-constructor)

  [[nodiscard]] Op op() const noexcept;
  /// The constant value; 0 for other nodes.
  [[nodiscard]] double value() const noexcept;
  /// The exponent of a Pow node.
  [[nodiscard]] double exponent() const noexcept;
  /// Operand i (0 <= i < arity(op())).
  [[nodiscard]] Expr operand(int i) const;
  [[nodiscard]] bool is_constant() const noexcept { return op() == Op::Const; }
  /// Identity of the node (same node ⇔ same id); stable while the node lives.
  [[nodiscard]] const void* id() const noexcept { return node_.get(); }

  /// Number of distinct nodes in the DAG below (and including) this one.
  [[nodiscard]] std::size_t node_count() const;

  /// The field with x, y, z replaced by the given expressions (f(X(p), Y(p),
  /// Z(p))); shared subtrees stay shared. O(number of nodes).
  [[nodiscard]] Expr remap(const Expr& nx, const Expr& ny, const Expr& nz) const;

  /// Value at one point by walking the DAG (slow; for tests and small jobs:
  /// compile() for anything repeated).
  [[nodiscard]] double evaluate(const vec3& p) const;

  /// Infix text, e.g. "sqrt(x^2 + y^2) - 1" (for __repr__ and debugging).
  [[nodiscard]] std::string to_string() const;

  /// Build a node from an operator and operands (the generic constructor
  /// behind the operators); @throws Error(InvalidArgument) on wrong arity.
  static Expr make(Op op, std::span<const Expr> operands, double constant = 0.0);

  explicit Expr(std::shared_ptr<const detail::ExprNode> node) : node_(std::move(node)) {}
  [[nodiscard]] const detail::ExprNode& node() const noexcept { return *node_; }
  /// Internal: give up the node (leaves this Expr empty; used by the node
  /// destructor to free deep DAGs without recursion).
  std::shared_ptr<const detail::ExprNode> release_node() noexcept { return std::move(node_); }

 private:
  std::shared_ptr<const detail::ExprNode> node_;
};

namespace detail {
struct ExprNode {
  Op op;
  double constant = 0.0;  // value of Const, exponent of Pow
  std::vector<Expr> operands;
  ExprNode() = default;
  ExprNode(const ExprNode&) = default;
  ExprNode& operator=(const ExprNode&) = default;
  /// Frees operands owned only by this node iteratively, so that a chain of
  /// a million nodes does not overflow the stack.
  ~ExprNode();
};
}  // namespace detail

/// Coordinates.
[[nodiscard]] Expr x();
[[nodiscard]] Expr y();
[[nodiscard]] Expr z();

Expr operator+(const Expr& a, const Expr& b);
Expr operator-(const Expr& a, const Expr& b);
Expr operator*(const Expr& a, const Expr& b);
Expr operator/(const Expr& a, const Expr& b);
Expr operator-(const Expr& a);

[[nodiscard]] Expr abs(const Expr& a);
[[nodiscard]] Expr square(const Expr& a);
[[nodiscard]] Expr sqrt(const Expr& a);
[[nodiscard]] Expr exp(const Expr& a);
[[nodiscard]] Expr log(const Expr& a);
[[nodiscard]] Expr sin(const Expr& a);
[[nodiscard]] Expr cos(const Expr& a);
/// a^c for a constant c. Integer c: defined for all a; otherwise a is clipped
/// to [0, inf) (use it on abs(a) or squares). @throws Error if c is not finite.
[[nodiscard]] Expr pow(const Expr& a, double c);
[[nodiscard]] Expr min(const Expr& a, const Expr& b);
[[nodiscard]] Expr max(const Expr& a, const Expr& b);
[[nodiscard]] Expr atan2(const Expr& y, const Expr& x);
/// clamp(a, lo, hi) = min(max(a, lo), hi); @throws Error if lo > hi.
[[nodiscard]] Expr clamp(const Expr& a, double lo, double hi);
/// c < 0 ? a : b.
[[nodiscard]] Expr select(const Expr& c, const Expr& a, const Expr& b);
/// Linear interpolation a + (b - a) t.
[[nodiscard]] Expr mix(const Expr& a, const Expr& b, const Expr& t);

/// n-ary min/max as balanced trees (depth log2 n); @throws Error if empty.
[[nodiscard]] Expr min(std::span<const Expr> terms);
[[nodiscard]] Expr max(std::span<const Expr> terms);
/// Sum of terms as a balanced tree; 0 if empty.
[[nodiscard]] Expr sum(std::span<const Expr> terms);

/// Euclidean length of a 2- or 3-vector of expressions.
[[nodiscard]] Expr length(const Expr& a, const Expr& b);
[[nodiscard]] Expr length(const Expr& a, const Expr& b, const Expr& c);

}  // namespace geom
