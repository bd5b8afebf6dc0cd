// geom::Expr: construction, folding, sharing, remapping, the DAG walker and
// the errors of the expression builders.
#include <cmath>
#include <numbers>
#include <vector>

#include <geom/implicit/expr.hpp>

#include "implicit_helpers.hpp"

using namespace geom;

TEST_CASE("Expr: leaves, operators and the DAG walker agree with C++ arithmetic", "[implicit]") {
  const Expr X = x(), Y = y(), Z = z();
  const Expr f = (X * Y + Z) / (Expr(2.0) + square(X)) - sqrt(abs(Y)) + exp(-Z) * sin(X) +
                 cos(Y) * log(Expr(1.0) + square(Z)) + atan2(Y, X) + pow(abs(X), 1.5) +
                 min(X, Y) - max(Y, Z) + clamp(Z, -0.5, 0.5) + select(X - Y, Z, -Z);
  for (int i = 0; i < 200; ++i) {
    const vec3 p = test::uniform3(-2, 2);
    const double xx = p.x, yy = p.y, zz = p.z;
    const double ref = (xx * yy + zz) / (2 + xx * xx) - std::sqrt(std::fabs(yy)) +
                       std::exp(-zz) * std::sin(xx) + std::cos(yy) * std::log(1 + zz * zz) +
                       std::atan2(yy, xx) + std::pow(std::fabs(xx), 1.5) + std::min(xx, yy) -
                       std::max(yy, zz) + std::clamp(zz, -0.5, 0.5) + (xx - yy < 0 ? zz : -zz);
    CHECK(f.evaluate(p) == Approx(ref).epsilon(1e-13).margin(1e-13));
  }
}

TEST_CASE("Expr: constants fold with the evaluators' semantics", "[implicit]") {
  CHECK((Expr(2.0) + Expr(3.0)).is_constant());
  CHECK((Expr(2.0) + Expr(3.0)).value() == 5.0);
  CHECK(sqrt(Expr(-4.0)).value() == 0.0);          // clipped to the domain
  CHECK(std::isinf(log(Expr(0.0)).value()));       // log(0) = -inf
  CHECK(log(Expr(-1.0)).value() == -INFINITY);
  CHECK(pow(Expr(-2.0), 3.0).value() == -8.0);     // integer exponents: any base
  CHECK(pow(Expr(-2.0), 0.5).value() == 0.0);      // real exponents clip the base
  CHECK(select(Expr(-1.0), Expr(7.0), Expr(9.0)).value() == 7.0);
  CHECK(select(Expr(0.0), Expr(7.0), Expr(9.0)).value() == 9.0);
  CHECK(min(Expr(1.0), Expr(2.0)).value() == 1.0);
  CHECK(atan2(Expr(1.0), Expr(0.0)).value() == Approx(std::numbers::pi / 2));
}

TEST_CASE("Expr: identities are dropped and subtrees shared", "[implicit]") {
  const Expr X = x();
  CHECK((X + Expr(0.0)).id() == X.id());
  CHECK((Expr(0.0) + X).id() == X.id());
  CHECK((X - Expr(0.0)).id() == X.id());
  CHECK((X * Expr(1.0)).id() == X.id());
  CHECK((Expr(1.0) * X).id() == X.id());
  CHECK((X / Expr(1.0)).id() == X.id());
  CHECK((-(-X)).id() == X.id());
  CHECK(min(X, X).id() == X.id());
  CHECK(max(X, X).id() == X.id());
  CHECK(pow(X, 1.0).id() == X.id());
  CHECK(pow(X, 2.0).op() == Op::Square);
  CHECK(pow(X, 0.0).value() == 1.0);
  CHECK(x().id() == x().id());  // one node per coordinate
  // A subexpression used twice is stored once.
  const Expr r = sqrt(square(x()) + square(y()));
  const Expr f = r * r + r;
  CHECK(f.node_count() == r.node_count() + 2);
}

TEST_CASE("Expr: accessors and names", "[implicit]") {
  const Expr p = pow(x(), 2.5);
  CHECK(p.op() == Op::Pow);
  CHECK(p.exponent() == 2.5);
  CHECK(p.value() == 0.0);
  CHECK(p.operand(0).id() == x().id());
  CHECK(Expr(3.0).exponent() == 0.0);
  CHECK(Expr().value() == 0.0);
  const Op ops[] = {Op::X, Op::Y, Op::Z, Op::Const, Op::Neg, Op::Abs, Op::Square, Op::Sqrt,
                    Op::Exp, Op::Log, Op::Sin, Op::Cos, Op::Pow, Op::Add, Op::Sub, Op::Mul,
                    Op::Div, Op::Min, Op::Max, Op::Atan2, Op::Select};
  const int ar[] = {0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 3};
  const char* names[] = {"x", "y", "z", "const", "neg", "abs", "square", "sqrt", "exp", "log",
                         "sin", "cos", "pow", "add", "sub", "mul", "div", "min", "max",
                         "atan2", "select"};
  for (std::size_t i = 0; i < std::size(ops); ++i) {
    CHECK(arity(ops[i]) == ar[i]);
    CHECK(std::string(op_name(ops[i])) == names[i]);
  }
  CHECK(length(x(), y()).evaluate(vec3(3, 4, 7)) == 5.0);
  CHECK(length(x(), y(), z()).evaluate(vec3(2, 3, 6)) == 7.0);
  CHECK(mix(Expr(2.0), Expr(4.0), x()).evaluate(vec3(0.25, 0, 0)) == 2.5);
}

TEST_CASE("Expr: to_string prints infix text", "[implicit]") {
  CHECK((sqrt(square(x()) + square(y())) - Expr(1.0)).to_string() ==
        "(sqrt((square(x) + square(y))) - 1)");
  CHECK((x() * Expr(2.0) / y()).to_string() == "((x*2)/y)");
  CHECK((-z()).to_string() == "-(z)");
  CHECK(pow(x(), 0.5).to_string() == "pow(x, 0.5)");
  // Constants in their shortest round-trip form.
  CHECK((x() - Expr(0.1)).to_string() == "(x - 0.1)");
  CHECK((x() * Expr(1.0 / 3.0)).to_string() == "(x*0.3333333333333333)");
  CHECK(pow(x(), 1e-20).to_string() == "pow(x, 1e-20)");
  CHECK(select(x(), y(), z()).to_string() == "select(x, y, z)");
  // Deep expressions are cut off instead of recursing without bound.
  Expr deep = x();
  for (int i = 0; i < 200; ++i) deep = sin(deep);
  CHECK(deep.to_string().find("...") != std::string::npos);
}

TEST_CASE("Expr: n-ary min, max and sum are balanced", "[implicit]") {
  std::vector<Expr> terms;
  for (int i = 0; i < 64; ++i) terms.push_back(x() - Expr(double(i)));
  const Expr mn = min(terms), mx = max(terms), s = sum(terms);
  CHECK(mn.evaluate(vec3(10, 0, 0)) == -53.0);
  CHECK(mx.evaluate(vec3(10, 0, 0)) == 10.0);
  CHECK(s.evaluate(vec3(10, 0, 0)) == Approx(640.0 - 63.0 * 32.0));
  CHECK(sum(std::span<const Expr>()).value() == 0.0);
  // Depth of a balanced tree: log2(64) = 6 levels of min above the leaves.
  int depth = 0;
  for (Expr e = mn; e.op() == Op::Min; e = e.operand(0)) ++depth;
  CHECK(depth == 6);
}

TEST_CASE("Expr: remap substitutes the coordinates and keeps sharing", "[implicit]") {
  const Expr r = sqrt(square(x()) + square(y()) + square(z()));
  const Expr f = r * r - r;
  const Expr g = f.remap(x() - Expr(1.0), y() * Expr(2.0), z());
  for (int i = 0; i < 50; ++i) {
    const vec3 p = test::uniform3(-3, 3);
    CHECK(g.evaluate(p) == Approx(f.evaluate(vec3(p.x - 1, 2 * p.y, p.z))).epsilon(1e-14));
  }
  CHECK(g.node_count() <= f.node_count() + 4);
  // Deep chains remap without exhausting the stack.
  Expr deep = x();
  for (int i = 0; i < 100000; ++i) deep = deep + y();
  const Expr moved = deep.remap(x(), Expr(1.0), z());
  CHECK(moved.evaluate(vec3(0.5, 7, 0)) == Approx(100000.5));
}

TEST_CASE("Expr: errors name the operator, condition and values", "[implicit]") {
  CHECK_GEOM_ERROR(x().operand(0), InvalidArgument,
                   "Expr::operand: index 0 out of range for x with 0 operands");
  CHECK_GEOM_ERROR((x() + y()).operand(2), InvalidArgument,
                   "Expr::operand: index 2 out of range for add with 2 operands");
  const Expr one[1] = {x()};
  CHECK_GEOM_ERROR(Expr::make(Op::Add, one), InvalidArgument,
                   "Expr::make: add takes 2 operands, got 1");
  CHECK_GEOM_ERROR(pow(x(), INFINITY), InvalidArgument, "pow: the exponent must be finite, got inf");
  CHECK_GEOM_ERROR(clamp(x(), 2.0, 1.0), InvalidArgument, "clamp: needs lo <= hi, got lo=2");
  CHECK_GEOM_ERROR(min(std::span<const Expr>()), InvalidArgument, "min: needs at least one term");
  CHECK_GEOM_ERROR(max(std::span<const Expr>()), InvalidArgument, "max: needs at least one term");
  // make() builds every kind of node, including leaves.
  CHECK(Expr::make(Op::X, {}).id() == x().id());
  CHECK(Expr::make(Op::Const, {}, 4.0).value() == 4.0);
}
