// Tests of geom::parse_expression: values against the same formulas in C++,
// precedence and associativity, and every syntax error with its column.
#include <cmath>
#include <string>

#include <geom/scene/scene.hpp>

#include "support/test_support.hpp"

using geom::parse_expression;
using geom::vec3;

namespace {

double eval(const std::string& text, const vec3& p) { return parse_expression(text).evaluate(p); }

}  // namespace

TEST_CASE("parse_expression: values match the formulas", "[scene]") {
  for (int i = 0; i < 50; ++i) {
    const vec3 p = test::uniform3(-2.0, 2.0);
    const double x = p.x, y = p.y, z = p.z;
    CHECK(eval("sqrt(x^2 + y^2 + z^2) - 1", p) == Approx(std::sqrt(x * x + y * y + z * z) - 1).margin(1e-14));
    CHECK(eval("min(x, y, z)", p) == std::min({x, y, z}));
    CHECK(eval("max(x, 2*y)", p) == std::max(x, 2 * y));
    CHECK(eval("atan2(y, x)", p) == Approx(std::atan2(y, x)).margin(1e-14));
    CHECK(eval("clamp(x, -1, 1)", p) == std::clamp(x, -1.0, 1.0));
    CHECK(eval("pow(abs(x), 1.5)", p) == Approx(std::pow(std::abs(x), 1.5)).margin(1e-14));
    CHECK(eval("square(x) + exp(y) * log(abs(z) + 1)", p) ==
          Approx(x * x + std::exp(y) * std::log(std::abs(z) + 1)).margin(1e-13));
    CHECK(eval("sin(x) * cos(y) + sin(y) * cos(z) + sin(z) * cos(x)", p) ==
          Approx(std::sin(x) * std::cos(y) + std::sin(y) * std::cos(z) + std::sin(z) * std::cos(x)).margin(1e-14));
    CHECK(eval("length(x, y) - length(x, y, z)", p) ==
          Approx(std::hypot(x, y) - std::sqrt(x * x + y * y + z * z)).margin(1e-14));
    CHECK(eval("x / (1 + y*y) - -z", p) == Approx(x / (1 + y * y) + z).margin(1e-14));
  }
}

TEST_CASE("parse_expression: precedence and associativity", "[scene]") {
  const vec3 p(3.0, 2.0, 0.5);
  CHECK(eval("2^3^2", p) == 512.0);      // right associative
  CHECK(eval("-x^2", p) == -9.0);        // unary minus binds looser than ^
  CHECK(eval("x - y - z", p) == 0.5);    // left associative
  CHECK(eval("x / y / z", p) == 3.0);
  CHECK(eval("1 + 2 * 3", p) == 7.0);
  CHECK(eval("(1 + 2) * 3", p) == 9.0);
  CHECK(eval("x^-1", p) == Approx(1.0 / 3.0));
  CHECK(eval("2 * pi", p) == Approx(6.283185307179586));
  CHECK(eval("1.5e1 + .5 + 2E-1", p) == Approx(15.7));
  CHECK(eval("  x  ", p) == 3.0);
}

TEST_CASE("parse_expression: syntax errors name the column", "[scene]") {
  CHECK_GEOM_ERROR(parse_expression(""), InvalidArgument, "column 1: expected an expression");
  CHECK_GEOM_ERROR(parse_expression("x +"), InvalidArgument, "column 4: expected a number, a variable");
  CHECK_GEOM_ERROR(parse_expression("x + * y"), InvalidArgument, "column 5: expected a number, a variable, a function or '(', got '*'");
  CHECK_GEOM_ERROR(parse_expression("foo(x)"), InvalidArgument, "column 1: unknown name 'foo'");
  CHECK_GEOM_ERROR(parse_expression("x + w"), InvalidArgument, "column 5: unknown name 'w'");
  CHECK_GEOM_ERROR(parse_expression("sin(x, y)"), InvalidArgument, "column 1: function 'sin' takes 1 argument, got 2");
  CHECK_GEOM_ERROR(parse_expression("min(x)"), InvalidArgument, "function 'min' takes at least 2 arguments, got 1");
  CHECK_GEOM_ERROR(parse_expression("x ^ y"), InvalidArgument, "column 5: the exponent of '^' must be a constant");
  CHECK_GEOM_ERROR(parse_expression("pow(x, y)"), InvalidArgument, "column 8: argument 2 of 'pow' must be a constant");
  CHECK_GEOM_ERROR(parse_expression("clamp(x, 2, 1)"), InvalidArgument, "clamp needs lo <= hi, got lo=2 > hi=1");
  CHECK_GEOM_ERROR(parse_expression("(x + 1"), InvalidArgument, "column 7: expected ')' to close '(', got the end");
  CHECK_GEOM_ERROR(parse_expression("x y"), InvalidArgument, "column 3: unexpected 'y' after the expression");
  CHECK_GEOM_ERROR(parse_expression("1.2.3"), InvalidArgument, "column 1: malformed number '1.2.3'");
  CHECK_GEOM_ERROR(parse_expression("sqrt x"), InvalidArgument, "expected '(' after the function name 'sqrt'");
  CHECK_GEOM_ERROR(parse_expression("x # 2"), InvalidArgument, "column 3: unexpected '#'");
  CHECK_GEOM_ERROR(parse_expression("1e999"), InvalidArgument, "malformed number '1e999'");
  CHECK_GEOM_ERROR(parse_expression(std::string(300, '(') + "x" + std::string(300, ')')), InvalidArgument,
                   "nested deeper than 200 levels");
  CHECK_GEOM_ERROR(parse_expression(std::string(300, '-') + "x"), InvalidArgument, "nested deeper than 200 levels");
}
