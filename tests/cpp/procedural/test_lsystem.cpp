// L-systems: derivation (ABOP examples checked by hand), stochastic choice,
// contexts, parameters, the turtle and the geometry.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <geom/implicit/tape.hpp>
#include <geom/mesh/check.hpp>
#include <geom/procedural/lsystem.hpp>
#include <geom/tessellate/tessellate.hpp>

#include "support/test_support.hpp"

using namespace geom;

namespace {

std::string derive_word(const std::string& axiom, const std::vector<LRule>& rules, int n,
                        const LSystemOptions& o = {}) {
  return LSystem(axiom, rules, o).derive(n).word().str();
}

}  // namespace

TEST_CASE("LSystem: the bracketed system a -> a[+a]a[-a-a]a", "[procedural]") {
  const LSystem s("a", {"a -> a[+a]a[-a-a]a"});
  CHECK(s.word().str() == "a");
  CHECK(s.derive(1).word().str() == "a[+a]a[-a-a]a");
  const LSystem s2 = s.derive(2);
  const std::string expected =
      "a[+a]a[-a-a]a[+a[+a]a[-a-a]a]a[+a]a[-a-a]a[-a[+a]a[-a-a]a-a[+a]a[-a-a]a]a[+a]a[-a-a]a";
  CHECK(expected.size() == 85);
  CHECK(s2.word().str() == expected);
  CHECK(s2.word().size() == 85);
  CHECK(s2.steps() == 2);
  // derive is a pure function of the state: two single steps equal one double step.
  CHECK(s.derive(1).derive(1).word() == s2.word());
  CHECK(s.derive(0).word() == s.word());
}

TEST_CASE("LSystem: algae (Lindenmayer's original) grows by Fibonacci numbers", "[procedural]") {
  const LSystem s("a", {"a -> ab", "b -> a"});
  CHECK(s.derive(4).word().str() == "abaababa");
  std::size_t f0 = 1, f1 = 2;
  for (int n = 2; n <= 20; ++n) {
    const std::size_t f2 = f0 + f1;
    f0 = f1;
    f1 = f2;
    CHECK(s.derive(n).word().size() == f1);
  }
  // The empty successor erases.
  CHECK(derive_word("abab", {"b ->"}, 1) == "aa");
}

TEST_CASE("LSystem: context-sensitive signal propagation (ABOP 1.8)", "[procedural]") {
  // Acropetal signal: b moves right one module per step.
  const LSystem s("baaaaaaaa", {"b < a -> b", "b -> a"});
  CHECK(s.derive(1).word().str() == "abaaaaaaa");
  CHECK(s.derive(3).word().str() == "aaabaaaaa");
  CHECK(s.derive(8).word().str() == "aaaaaaaab");
  // Basipetal (right context): the signal travels left.
  CHECK(derive_word("aaaab", {"a > b -> b", "b -> a"}, 2) == "aabaa");
  // Both contexts.
  CHECK(derive_word("abcabc", {"a < b > c -> X"}, 1) == "aXcaXc");
  CHECK(derive_word("abdabc", {"a < b > c -> X"}, 1) == "abdaXc");
  // Multi-module left context.
  CHECK(derive_word("xyzyz", {"x y < z -> Q"}, 1) == "xyQyz");
}

TEST_CASE("LSystem: contexts skip branches and ignored symbols", "[procedural]") {
  // The left context of the C after the branch is B (the branch is skipped);
  // the first module inside a branch sees the module before the '['.
  CHECK(derive_word("B[A]C", {"B < C -> X"}, 1) == "B[A]X");
  CHECK(derive_word("B[A]C", {"B < A -> Y"}, 1) == "B[Y]C");
  CHECK(derive_word("B[D][A]C", {"B < A -> Y"}, 1) == "B[D][Y]C");
  // Right context: branches are skipped, the end of a branch fails.
  CHECK(derive_word("A[B]C", {"A > C -> X"}, 1) == "X[B]C");
  CHECK(derive_word("A[B]C", {"B > C -> X"}, 1) == "A[B]C");
  // Ignored symbols.
  LSystemOptions o;
  o.ignore = "+-";
  CHECK(derive_word("A+-B", {"A < B -> X"}, 1, o) == "A+-X");
  CHECK(derive_word("A+-B", {"A < B -> X"}, 1) == "A+-B");
  // Context-sensitive productions win over context-free ones for the same symbol.
  CHECK(derive_word("ABB", {"B -> c", "A < B -> d"}, 1) == "Adc");
}

TEST_CASE("LSystem: parametric productions with conditions (ABOP 1.10)", "[procedural]") {
  // ABOP eq. 1.7 style: F(t) : t > 2 -> F(t-1) H(t+7).
  const LSystem s("F(5)", {"F(t) : t > 2 -> F(t-1) H(t+7)"});
  CHECK(s.derive(1).word().str() == "F(4)H(12)");
  CHECK(s.derive(2).word().str() == "F(3)H(11)H(12)");
  CHECK(s.derive(3).word().str() == "F(2)H(10)H(11)H(12)");
  CHECK(s.derive(4).word().str() == s.derive(3).word().str());  // t > 2 no longer holds
  // ABOP p. 43: the example word with several productions.
  const LSystem abop("B(2)A(4,4)", {"A(x,y) : y <= 3 -> A(x*2,x+y)", "A(x,y) : y > 3 -> B(x)A(x/y,0)",
                                    "B(x) : x < 1 -> C", "B(x) : x >= 1 -> B(x-1)"});
  CHECK(abop.derive(1).word().str() == "B(1)B(4)A(1,0)");
  CHECK(abop.derive(2).word().str() == "B(0)B(3)A(2,1)");
  CHECK(abop.derive(3).word().str() == "CB(2)A(4,3)");
  CHECK(abop.derive(4).word().str() == "CB(1)A(8,7)");
  // A condition that is undefined (NaN) does not hold.
  CHECK(derive_word("A(-1)", {"A(x) : sqrt(x) -> B"}, 1) == "A(-1)");
  CHECK(derive_word("A(4)", {"A(x) : sqrt(x) -> B"}, 1) == "B");
  // Modules with a different number of parameters are not matched.
  CHECK(derive_word("F F(1) F(1,2)", {"F(x) -> G(x*10)"}, 1) == "FG(10)F(1,2)");
  // Expressions: precedence, power, functions, constants, logic.
  LSystemOptions o;
  o.constants = {{"R", 1.5}};
  CHECK(derive_word("A(2)", {"A(x) -> B(-x^2, 2^3^2, (1+2)*3-4/2, R*x, max(x,3), sqrt(16), x>1 && x<3, !x)"}, 1,
                    o) == "B(-4,512,7,3,3,4,1,0)");
  CHECK(derive_word("A(0)", {"A(x) -> B(sin(pi/2), floor(2.7), ceil(2.1), abs(-3), pow(2,10), x==0 || x>5)"}, 1) ==
        "B(1,2,3,3,1024,1)");
  // Contexts carry parameters too.
  CHECK(derive_word("A(1)B(2)C(3)", {"A(x) < B(y) > C(z) : x + z == 2*y -> B(x+y+z)"}, 1) == "A(1)B(6)C(3)");
  CHECK(derive_word("A(1)B(2)C(4)", {"A(x) < B(y) > C(z) : x + z == 2*y -> B(x+y+z)"}, 1) == "A(1)B(2)C(4)");
  // The axiom takes constant expressions.
  CHECK(LSystem("F(2*R)", {}, o).word().str() == "F(3)");
  // Shortest round-trip printing.
  CHECK(LWord::parse("F(0.1) + (1e-3) G(1.5,-2)").str() == "F(0.1)+(0.001)G(1.5,-2)");
  CHECK(LWord::parse("F(1)").modules() == std::vector<LModule>{{'F', {1.0}}});
}

TEST_CASE("LSystem: stochastic productions are reproducible and follow their probabilities", "[procedural]") {
  const std::vector<LRule> rules = {"F ->(0.33) F[+F]F", "F ->(0.33) F[-F]F", LRule("F -> F", 0.34)};
  LSystemOptions o;
  o.seed = 42;
  const LSystem s("F", rules, o);
  const LWord w3 = s.derive(3).word();
  CHECK(LSystem("F", rules, o).derive(3).word() == w3);
  o.seed = 43;
  CHECK(LSystem("F", rules, o).derive(3).word() != w3);
  // Frequencies: one step on a word of n F's; each F chooses independently.
  const int n = 20000;
  o.seed = 7;
  const LSystem big(std::string(static_cast<std::size_t>(n), 'F'),
                    {"F ->(0.2) A", "F ->(0.5) B", "F ->(0.3) C"}, o);
  const std::string w = big.derive(1).word().str();
  const double pa = static_cast<double>(std::count(w.begin(), w.end(), 'A')) / n;
  const double pb = static_cast<double>(std::count(w.begin(), w.end(), 'B')) / n;
  const double pc = static_cast<double>(std::count(w.begin(), w.end(), 'C')) / n;
  // 4.5 standard deviations of a binomial proportion.
  const auto tol = [n](double p) { return 4.5 * std::sqrt(p * (1 - p) / n); };
  CHECK(std::abs(pa - 0.2) < tol(0.2));
  CHECK(std::abs(pb - 0.5) < tol(0.5));
  CHECK(std::abs(pc - 0.3) < tol(0.3));
  // Golden word for seed 42 (pins the generator across platforms).
  o.seed = 42;
  // u(seed, step, i) = SplitMix64(SplitMix64(SplitMix64(seed) ^ step) ^ i) >> 11 · 2⁻⁵³, recomputed
  // independently in tests/python/test_procedural_lsystem.py.
  CHECK(LSystem("FFFFFFFF", {"F ->(0.5) A", "F ->(0.5) B"}, o).derive(1).word().str() == "ABBAAABB");
}

TEST_CASE("LSystem: parse errors name the rule, the problem and the column", "[procedural]") {
  CHECK_GEOM_ERROR(LSystem("a", {"F(t) : t > 1 F"}), InvalidArgument,
                   "rule 1 \"F(t) : t > 1 F\": expected '->', got 'F' at column 14");
  CHECK_GEOM_ERROR(LSystem("a", {"a = b"}), InvalidArgument, "the predecessor must be a single module");
  CHECK_GEOM_ERROR(LSystem("a", {"a -> b", "ab -> c"}), InvalidArgument,
                   "rule 2 \"ab -> c\": the predecessor must be a single module");
  CHECK_GEOM_ERROR(LSystem("a", {"-> c"}), InvalidArgument, "expected a predecessor at column 1");
  CHECK_GEOM_ERROR(LSystem("a", {"F(t) : t > -> F"}), InvalidArgument,
                   "rule 1 \"F(t) : t > -> F\": expected an expression, got '-' at column 12");
  CHECK_GEOM_ERROR(LSystem("a", {"F(t) -> F(t-"}), InvalidArgument, "expected an expression, got the end at column 13");
  CHECK_GEOM_ERROR(LSystem("a", {"F(t) -> F(s)"}), InvalidArgument,
                   "unknown name 's' (parameters: t) at column 11");
  CHECK_GEOM_ERROR(LSystem("a", {"F(t) -> F(foo(t))"}), InvalidArgument, "unknown function 'foo' at column 11");
  CHECK_GEOM_ERROR(LSystem("a", {"F(t,t) -> F"}), InvalidArgument, "duplicate parameter name 't' at column 5");
  CHECK_GEOM_ERROR(LSystem("a", {"F(1) -> F"}), InvalidArgument, "expected a parameter name, got '1' at column 3");
  CHECK_GEOM_ERROR(LSystem("a", {"[ -> F"}), InvalidArgument, "brackets are not allowed in a predecessor or context");
  CHECK_GEOM_ERROR(LSystem("a", {"a -> b>c"}), InvalidArgument, "expected a symbol in the successor, got '>' at column 7");
  CHECK_GEOM_ERROR(LSystem("a", {"a -> F(1"}), InvalidArgument, "expected ')' after the parameters, got the end");
  CHECK_GEOM_ERROR(LSystem("a", {"a < -> b"}), InvalidArgument, "expected a predecessor after '<' at column 5");
  CHECK_GEOM_ERROR(LSystem("a", {"a > -> b"}), InvalidArgument, "expected a right context after '>'");
  CHECK_GEOM_ERROR(LSystem("a", {"a : -> b"}), InvalidArgument, "expected a condition after ':'");
  CHECK_GEOM_ERROR(LSystem("F(x)", {}), InvalidArgument, "axiom \"F(x)\": unknown name 'x' (parameters: none)");
  CHECK_GEOM_ERROR(LSystem("F(1/0)", {}), InvalidArgument, "axiom \"F(1/0)\": parameter of module 0 ('F') is not finite");
  CHECK_GEOM_ERROR(LWord::parse("F(1,)"), InvalidArgument, "word \"F(1,)\": expected an expression, got ')' at column 5");
}

TEST_CASE("LSystem: probability errors", "[procedural]") {
  CHECK_GEOM_ERROR(LSystem("F", {"F ->(0.5) A", "F ->(0.4) B"}), InvalidArgument,
                   "the probabilities of the productions for 'F' must sum to 1, got 0.9 (rules 1 (0.5), 2 (0.4))");
  CHECK_GEOM_ERROR(LSystem("F", {"F -> A", "F -> B"}), InvalidArgument,
                   "productions for 'F' must sum to 1, got 2");
  CHECK_GEOM_ERROR(LSystem("F", {"a < F(t) : t>1 ->(0.5) A"}), InvalidArgument, "productions for 'a < F : t>1' must sum to 1, got 0.5");
  CHECK_GEOM_ERROR(LSystem("F", {"F ->(1.5) A"}), InvalidArgument, "probability must be in (0, 1], got 1.5 at column 6");
  CHECK_GEOM_ERROR(LSystem("F", {LRule("F -> A", 0.0)}), InvalidArgument,
                   "rule 1 \"F -> A\": probability must be in (0, 1], got 0");
  CHECK_GEOM_ERROR(LSystem("F", {LRule("F ->(0.5) A", 0.5)}), InvalidArgument,
                   "probability given both in the text and as an argument");
}

TEST_CASE("LSystem: limits and option errors", "[procedural]") {
  LSystemOptions o;
  o.max_length = 1000;
  const LSystem s("F", {"F -> FF"}, o);
  CHECK(s.derive(9).word().size() == 512);
  CHECK_GEOM_ERROR((void)s.derive(10), InvalidArgument,
                   "LSystem::derive: step 10 makes a word longer than max_length 1000 modules (the word had 512 modules");
  // The default limit: ten million modules.
  const LSystem big("F", {"F -> FFFFFFFFFF"});
  CHECK_GEOM_ERROR((void)big.derive(8), InvalidArgument, "longer than max_length 10000000 modules");
  CHECK_GEOM_ERROR((void)s.derive(-1), InvalidArgument, "LSystem::derive: n must be >= 0, got -1");
  // A word no production applies to is a fixed point: many steps cost one.
  const LSystem fixed = LSystem("F(1)", {"F(t) : t > 1 -> F(t-1)"}).derive(2'000'000'000);
  CHECK(fixed.word().str() == "F(1)");
  CHECK(fixed.steps() == 2'000'000'000);
  CHECK_GEOM_ERROR((void)fixed.derive(2'000'000'000), InvalidArgument,
                   "LSystem::derive: n = 2000000000 overflows the step count 2000000000");
  CHECK_GEOM_ERROR((void)LSystem("F(1)", {"F(t) -> F(t/0)"}).derive(1), InvalidArgument,
                   "rule 1 \"F(t) -> F(t/0)\" gives a non-finite parameter (inf) for 'F' at module 0 in step 1");
  o.max_length = 2;
  CHECK_GEOM_ERROR(LSystem("FFF", {}, o), InvalidArgument, "LSystem: axiom has 3 modules, more than max_length 2");
  LSystemOptions bad;
  bad.ignore = "+[";
  CHECK_GEOM_ERROR(LSystem("F", {}, bad), InvalidArgument, "LSystem: ignore must not contain brackets, got \"+[\"");
  bad = {};
  bad.constants = {{"2x", 1.0}};
  CHECK_GEOM_ERROR(LSystem("F", {}, bad), InvalidArgument, "LSystem: constant name \"2x\" is not an identifier");
  bad.constants = {{"x", NAN}};
  CHECK_GEOM_ERROR(LSystem("F", {}, bad), InvalidArgument, "LSystem: constant x must be finite, got nan");
  bad = {};
  bad.max_length = 0;
  CHECK_GEOM_ERROR(LSystem("F", {}, bad), InvalidArgument, "LSystem: max_length must be positive, got 0");
}

TEST_CASE("LSystem: long words are derived in parallel chunks with the same result", "[procedural]") {
  // Chunks hold 32768 modules; contexts read across chunk boundaries.
  const std::size_t n = 100000;
  for (const std::size_t at : {std::size_t(0), std::size_t(32766), std::size_t(32767), std::size_t(65535), n - 2}) {
    std::string w(n, 'a');
    w[at] = 'b';
    const std::string got = LSystem(w, {"b < a -> b", "b -> a"}).derive(1).word().str();
    std::string expected(n, 'a');
    expected[at + 1] = 'b';
    CHECK(got == expected);
    CHECK(LSystem(w, {"a > b -> c"}).derive(1).word().str()[at == 0 ? 0 : at - 1] == (at == 0 ? 'b' : 'c'));
  }
  // Parametric: every module keeps its own value, in order.
  std::string axiom;
  for (int i = 0; i < 70000; ++i) axiom += "F(" + std::to_string(i) + ")";
  const LWord w = LSystem(axiom, {"F(x) -> F(x) G(2*x)"}).derive(1).word();
  REQUIRE(w.size() == 140000);
  bool ok = true;
  for (std::size_t i = 0; i < 70000; ++i)
    ok = ok && w.symbol(2 * i) == 'F' && w.params(2 * i)[0] == static_cast<double>(i) && w.symbol(2 * i + 1) == 'G' &&
         w.params(2 * i + 1)[0] == 2.0 * static_cast<double>(i);
  CHECK(ok);
  // The error of the earliest failing module is reported, wherever its chunk runs.
  CHECK_GEOM_ERROR((void)LSystem(axiom, {"F(x) : x >= 39000 -> F(1/(x-39000))"}).derive(1), InvalidArgument,
                   "gives a non-finite parameter (inf) for 'F' at module 39000 in step 1");
  LSystemOptions o;
  o.max_length = 150000;
  CHECK_GEOM_ERROR((void)LSystem(axiom, {"F(x) -> F F F"}, o).derive(1), InvalidArgument,
                   "step 1 makes a word longer than max_length 150000 modules (the word had 70000 modules");
}

TEST_CASE("LSystem: random rule texts parse or throw Error, never crash", "[procedural]") {
  // A deterministic stream of random texts over the grammar's characters
  // (run under ASan/UBSan in CI): each either parses and derives within a
  // small length limit, or throws geom::Error.
  std::mt19937_64 rng(1234);
  const std::string alphabet = "abFfAB+-[]()<>:,.0123456789 ^*/!&|=txy_";
  int parsed = 0;
  for (int k = 0; k < 3000; ++k) {
    const auto len = static_cast<std::size_t>(rng() % 24);
    std::string text;
    for (std::size_t i = 0; i < len; ++i) text += alphabet[rng() % alphabet.size()];
    if (rng() % 2) text = "a(t) " + text.substr(0, len / 2) + " -> " + text.substr(len / 2);
    LSystemOptions o;
    o.max_length = 2000;
    try {
      const LSystem s("a(1)b[a(2)]F", {text}, o);
      const LSystem d = s.derive(4);
      (void)interpret(d.word(), {});
      ++parsed;
    } catch (const geom::Error& e) {
      CHECK(e.code() == ErrorCode::InvalidArgument);
    }
  }
  CHECK(parsed > 100);  // the generator does reach valid rules
}

TEST_CASE("LSystem: productions() reports the parsed rules", "[procedural]") {
  const LSystem s("a", {"x < a(t) > y : t > 1 -> b(t) c", "F ->(0.25) G", LRule("F -> H", 0.75)});
  const auto p = s.productions();
  REQUIRE(p.size() == 3);
  CHECK(p[0].predecessor == 'a');
  CHECK(p[0].left_context == "x");
  CHECK(p[0].right_context == "y");
  CHECK(p[0].condition == "t>1");
  CHECK(p[0].successor == "b(t)c");
  CHECK(p[1].probability == 0.25);
  CHECK(p[1].successor == "G");
  CHECK(p[2].probability == 0.75);
}

// --------------------------------------------------------------- turtle ---

TEST_CASE("interpret: F+F+F+F at 90 degrees is a closed unit square", "[procedural]") {
  const auto segs = interpret(LWord::parse("F+F+F+F"), {});
  REQUIRE(segs.size() == 4);
  // Heading +z, left −x: the square is in the xz plane, turning left (to −x).
  test::require_near(segs[0].a, vec3(0, 0, 0), 1e-15);
  test::require_near(segs[0].b, vec3(0, 0, 1), 1e-15);
  test::require_near(segs[1].b, vec3(-1, 0, 1), 1e-15);
  test::require_near(segs[2].b, vec3(-1, 0, 0), 1e-15);
  test::require_near(segs[3].b, vec3(0, 0, 0), 1e-15);
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(glm::length(segs[i].b - segs[i].a) == Approx(1.0).epsilon(1e-15));
    CHECK(segs[i].depth == 0);
    CHECK(segs[i].parent == static_cast<std::int64_t>(i) - 1);
    CHECK(segs[i].radius_a == 0.05);
  }
  // Right turns go the other way; parametric F and + override step and angle.
  const auto r = interpret(LWord::parse("F(2)-(45)F(2)"), {});
  test::require_near(r[1].b, vec3(std::sqrt(2.0), 0, 2 + std::sqrt(2.0)), 1e-14);
}

TEST_CASE("interpret: pitch, roll, turn around and moves", "[procedural]") {
  TurtleSettings t;
  t.angle = 90;
  // & pitches the heading towards −U = +y; ^ towards −y.
  test::require_near(interpret(LWord::parse("&F"), t)[0].b, vec3(0, 1, 0), 1e-15);
  test::require_near(interpret(LWord::parse("^F"), t)[0].b, vec3(0, -1, 0), 1e-15);
  // After & (H = +y, U = +z), \ rolls L = −x onto U = +z, so + turns the heading up again.
  test::require_near(interpret(LWord::parse("&\\+F"), t)[0].b, vec3(0, 0, 1), 1e-15);
  test::require_near(interpret(LWord::parse("\\+F"), t)[0].b, vec3(0, -1, 0), 1e-15);
  test::require_near(interpret(LWord::parse("/+F"), t)[0].b, vec3(0, 1, 0), 1e-15);
  test::require_near(interpret(LWord::parse("F|F"), t)[1].b, vec3(0, 0, 0), 1e-15);
  // f moves without drawing and breaks the chain.
  const auto m = interpret(LWord::parse("FfF"), t);
  REQUIRE(m.size() == 2);
  test::require_near(m[1].a, vec3(0, 0, 2), 1e-15);
  CHECK(m[1].parent == -1);
  // $ rolls so that L is horizontal: after pitching and rolling, + stays in a horizontal turn.
  const auto d = interpret(LWord::parse("&(90)\\(30)$+F"), t);
  CHECK(std::abs(d[0].b.z) < 1e-15);
  // Tropism bends the heading towards T by e·|H × T| after each segment.
  TurtleSettings w;
  w.tropism = vec3(1, 0, 0);
  w.elasticity = 0.2;
  const auto bent = interpret(LWord::parse("FFF"), w);
  test::require_near(bent[0].b, vec3(0, 0, 1), 1e-15);
  test::require_near(bent[1].b - bent[1].a, vec3(std::sin(0.2), 0, std::cos(0.2)), 1e-15);
  const double a2 = 0.2 * std::cos(0.2);  // |H × T| = cos(0.2) after the first bend
  test::require_near(bent[2].b - bent[2].a, vec3(std::sin(0.2 + a2), 0, std::cos(0.2 + a2)), 1e-14);
  w.tropism = vec3(0, 0, 1);  // parallel to H: no bending
  test::require_near(interpret(LWord::parse("FF"), w)[1].b, vec3(0, 0, 2), 1e-15);
  w.elasticity = NAN;
  CHECK_GEOM_ERROR(interpret(LWord::parse("F"), w), InvalidArgument, "interpret: elasticity must be finite, got nan");
  // Custom draw/move symbols.
  t.draw = "FG";
  t.move = "fg";
  CHECK(interpret(LWord::parse("FGgF"), t).size() == 3);
}

TEST_CASE("interpret: branches restore the state; depth and parents", "[procedural]") {
  TurtleSettings t;
  t.angle = 90;
  t.width = 1.0;
  t.width_factor = 0.5;
  const auto s = interpret(LWord::parse("F[+F!F[-F]]F"), t);
  REQUIRE(s.size() == 5);
  CHECK(s[0].depth == 0);
  CHECK(s[1].depth == 1);
  CHECK(s[2].depth == 1);
  CHECK(s[3].depth == 2);
  CHECK(s[4].depth == 0);
  // After the pop the turtle is back at the end of segment 0, heading up, full width.
  test::require_near(s[4].a, vec3(0, 0, 1), 1e-15);
  test::require_near(s[4].b, vec3(0, 0, 2), 1e-15);
  CHECK(s[4].radius_a == 0.5);
  CHECK(s[4].parent == 0);
  CHECK(s[1].parent == 0);
  CHECK(s[3].parent == 2);
  // Widths: ! halves; with taper the end radius of a segment is the start of its continuation.
  CHECK(s[1].radius_a == 0.5);
  CHECK(s[1].radius_b == 0.25);
  CHECK(s[2].radius_a == 0.25);
  CHECK(s[3].radius_a == 0.25);
  CHECK(s[0].radius_b == 0.5);  // continued by segment 4 (same width), not by the branch
  t.taper = false;
  CHECK(interpret(LWord::parse("F!F"), t)[0].radius_b == 0.5);
  CHECK(interpret(LWord::parse("F!(0.2)F"), t)[1].radius_a == Approx(0.1));
}

TEST_CASE("interpret_all: polygons from { . } and leaves", "[procedural]") {
  // A unit square leaf: the start and every move are vertices, the return to the start closes it.
  const TurtleResult r = interpret_all(LWord::parse("F{f+f+f+f}F"), {});
  REQUIRE(r.polygons.size() == 1);
  REQUIRE(r.polygons[0].size() == 4);
  test::require_near(r.polygons[0][0], vec3(0, 0, 1), 1e-15);
  test::require_near(r.polygons[0][1], vec3(0, 0, 2), 1e-15);
  test::require_near(r.polygons[0][2], vec3(-1, 0, 2), 1e-15);
  test::require_near(r.polygons[0][3], vec3(-1, 0, 1), 1e-15);
  // Moves inside a polygon draw no segment; the turtle goes on from where the polygon left it.
  REQUIRE(r.segments.size() == 2);
  test::require_near(r.segments[1].a, vec3(0, 0, 1), 1e-15);
  CHECK(interpret(LWord::parse("F{f+f+f+f}F"), {}).size() == 2);
  // '.' records explicitly; nested polygons; degenerate ones are dropped.
  // (Moves inside a branch still add to the open polygon, as in ABOP.)
  const TurtleResult d = interpret_all(LWord::parse("{.f.[{.+f.-f.}]-f.}{f}"), {});
  REQUIRE(d.polygons.size() == 2);
  REQUIRE(d.polygons[0].size() == 3);  // the inner one closes first
  test::require_near(d.polygons[0][2], vec3(-1, 0, 2), 1e-15);
  REQUIRE(d.polygons[1].size() == 3);
  test::require_near(d.polygons[1][2], vec3(1, 0, 1), 1e-15);
  // A slab per polygon: closed, outward, volume = area · thickness.
  const Mesh m = leaves(r.polygons, 0.1);
  const MeshReport rep = check_mesh(m);
  CHECK(rep.is_valid_solid());
  CHECK(rep.volume == Approx(0.1).epsilon(1e-12));
  // A leaf drawn clockwise is a slab just the same.
  std::vector<std::vector<vec3>> cw = {{vec3(0, 0, 0), vec3(0, 1, 0), vec3(1, 1, 0), vec3(1, 0, 0)}};
  const MeshReport rc = check_mesh(leaves(cw, 0.5));
  CHECK(rc.is_valid_solid());
  CHECK(rc.volume == Approx(0.5).epsilon(1e-12));
  // Zero-area polygons are skipped; errors.
  std::vector<std::vector<vec3>> flat = {{vec3(0.0), vec3(1, 0, 0), vec3(2, 0, 0)}};
  CHECK(leaves(flat, 0.1).empty());
  CHECK_GEOM_ERROR(leaves(cw, 0.0), InvalidArgument, "leaves: thickness must be a positive number, got 0");
  cw[0][2].y = NAN;
  CHECK_GEOM_ERROR(leaves(cw, 0.1), InvalidArgument, "leaves: vertex 2 of polygon 0 is not finite");
  CHECK_GEOM_ERROR(interpret_all(LWord::parse("F}"), {}), InvalidArgument,
                   "interpret: '}' at module 1 has no matching '{'");
}

TEST_CASE("interpret: errors", "[procedural]") {
  CHECK_GEOM_ERROR(interpret(LWord::parse("F]F"), {}), InvalidArgument, "interpret: ']' at module 1 has no matching '['");
  CHECK_GEOM_ERROR(interpret(LWord::parse("!(-1)F"), {}), InvalidArgument,
                   "interpret: module 0 sets a negative width (-1)");
  TurtleSettings t;
  t.width_factor = 0;
  CHECK_GEOM_ERROR(interpret(LWord::parse("F"), t), InvalidArgument, "interpret: width_factor must be finite and > 0, got 0");
  t = {};
  t.width = -1;
  CHECK_GEOM_ERROR(interpret(LWord::parse("F"), t), InvalidArgument, "interpret: width must be finite and >= 0, got -1");
  t = {};
  t.up = t.heading;
  CHECK_GEOM_ERROR(interpret(LWord::parse("F"), t), InvalidArgument, "interpret: up must not be zero or parallel to heading");
  t = {};
  t.heading = vec3(0.0);
  CHECK_GEOM_ERROR(interpret(LWord::parse("F"), t), InvalidArgument, "interpret: heading must be a non-zero vector");
  t = {};
  t.step = INFINITY;
  CHECK_GEOM_ERROR(interpret(LWord::parse("F"), t), InvalidArgument, "interpret: step must be finite, got inf");
  LWord w;
  const double nan[] = {NAN};
  w.push_back('F', nan);
  CHECK_GEOM_ERROR(interpret(w, {}), InvalidArgument, "interpret: module 0 ('F') has a non-finite parameter (nan)");
}

// ------------------------------------------------------------- geometry ---

namespace {

std::vector<TurtleSegment> small_plant(int steps) {
  const LSystem s("F", {"F -> F[+F]F[-F]F"});
  TurtleSettings t;
  t.angle = 25.7;
  t.width = 0.3;
  t.width_factor = 0.8;
  return interpret(s.derive(steps).word(), t);
}

}  // namespace

TEST_CASE("tubes: every tube is closed, oriented and outward", "[procedural]") {
  // A straight chain of three segments is one tube: one component, volume of the cylinder.
  TurtleSettings t;
  t.width = 0.4;
  const auto line = interpret(LWord::parse("FFF"), t);
  const Mesh m = tubes(line, {.sides = 64});
  const MeshReport r = check_mesh(m);
  CHECK(r.is_valid_solid());
  CHECK(r.components == 1);
  // Inscribed 64-gon prism: area (n/2) r² sin(2π/n) times height 3.
  const double prism = 0.5 * 64 * 0.04 * std::sin(2 * std::numbers::pi / 64) * 3;
  CHECK(r.volume == Approx(prism).epsilon(1e-12));
  // Mitred square: F+F+F+F with width small against the step: one tube per chain
  // (one chain, turns of 90 degrees > 75 split it).
  const auto sq = interpret(LWord::parse("F+(30)F+(30)F"), t);
  const MeshReport rs = check_mesh(tubes(sq, {.sides = 12}));
  CHECK(rs.is_valid_solid());
  CHECK(rs.components == 1);
  CHECK(check_mesh(tubes(interpret(LWord::parse("F+F+F+F"), t), {.sides = 12})).components == 4);
  // A branching plant: each chain closed, manifold, oriented; components = chains.
  const auto plant = small_plant(2);
  const Mesh pm = tubes(plant, {.sides = 8});
  CheckOptions co;
  co.self_intersections = false;
  const MeshReport rp = check_mesh(pm, co);
  CHECK(rp.closed);
  CHECK(rp.edge_manifold);
  CHECK(rp.vertex_manifold);
  CHECK(rp.oriented);
  CHECK(!rp.has_degenerate);
  CHECK(rp.components > 1);
  CHECK(rp.volume > 0.0);
}

TEST_CASE("tubes: errors", "[procedural]") {
  const auto segs = small_plant(1);
  CHECK_GEOM_ERROR(tubes(segs, {.sides = 2}), InvalidArgument, "tubes: sides must be >= 3, got 2");
  CHECK_GEOM_ERROR(tubes(segs, {.sides = 8, .max_joint_angle = 180}), InvalidArgument,
                   "tubes: max_joint_angle must be in [0, 180) degrees, got 180");
  std::vector<TurtleSegment> bad = segs;
  bad[1].radius_b = -1;
  CHECK_GEOM_ERROR(tubes(bad), InvalidArgument, "tubes: segment 1 has a negative radius (0.15, -1)");
  bad[1].b.x = NAN;
  CHECK_GEOM_ERROR(tubes(bad), InvalidArgument, "tubes: segment 1 has a non-finite point or radius");
  CHECK(tubes(std::vector<TurtleSegment>{}).empty());
}

TEST_CASE("branch_solid: a small plant meshes to one closed manifold", "[procedural]") {
  const auto plant = small_plant(1);
  const Solid s = branch_solid(plant);
  TessellateSettings ts;
  ts.cell = 0.04;
  const Mesh m = tessellate(s, ts);
  CheckOptions co;
  co.self_intersections = false;
  const MeshReport r = check_mesh(m, co);
  CHECK(r.is_valid_solid());
  CHECK(r.components == 1);
  CHECK(r.genus == 0);
  // A lone straight chain has exactly the segment radius: a capsule of radius 0.15.
  TurtleSettings t;
  t.width = 0.3;
  const Solid c = branch_solid(interpret(LWord::parse("FF"), t));
  const Mesh cm = tessellate(c, ts);
  const double capsule = std::numbers::pi * 0.15 * 0.15 * 2 + 4.0 / 3.0 * std::numbers::pi * 0.15 * 0.15 * 0.15;
  CHECK(check_mesh(cm, co).volume == Approx(capsule).epsilon(0.02));
  for (const vec3& p : cm.positions) {
    // Distance to the axis segment (0,0,0)-(0,0,2) equals the radius.
    const double z = std::clamp(p.z, 0.0, 2.0);
    CHECK(glm::length(p - vec3(0, 0, z)) == Approx(0.15).margin(2e-3));
  }
}

TEST_CASE("branch_solid: the field is 1/2 minus the sum of the chains' Wyvill densities", "[procedural]") {
  // Independent reference: per chain (a segment and its same-depth
  // continuations) F(min d²/R²), summed over chains; compared at random
  // points in and around a stochastic bush of a few hundred segments.
  LSystemOptions o;
  o.seed = 3;
  const LSystem s("F", {"F ->(0.4) F[+F]F[-F]F", "F ->(0.3) F[&F]F", "F ->(0.3) F[/+F]F"}, o);
  TurtleSettings t;
  t.angle = 30;
  t.width = 0.3;
  t.width_factor = 0.8;
  const auto segs = interpret(s.derive(4).word(), t);
  REQUIRE(segs.size() > 100);
  const auto seg_distance = [](const vec3& p, const vec3& a, const vec3& b) {
    const vec3 ab = b - a;
    const double u = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0);
    return glm::length(p - (a + u * ab));
  };
  const auto wyvill = [](double q) {
    q = std::min(q, 1.0);
    return ((-4.0 / 9.0 * q + 17.0 / 9.0) * q - 22.0 / 9.0) * q + 1.0;
  };
  PointEvaluator eval(compile(branch_solid(segs).field()));
  Box3 box;
  for (const auto& g : segs) box.expand(g.a).expand(g.b);
  box = box.padded(0.5);
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  int near = 0;
  for (int k = 0; k < 800; ++k) {
    // Half the points anywhere in the box, half within 2 radii (per axis) of a segment.
    const auto& g0 = segs[static_cast<std::size_t>(rng() % segs.size())];
    const vec3 p = k % 2 ? box.min + vec3(u(rng), u(rng), u(rng)) * box.size()
                         : glm::mix(g0.a, g0.b, u(rng)) + (vec3(u(rng), u(rng), u(rng)) - 0.5) * (4.0 * g0.radius_a);
    // Chains: a segment starts a new chain unless it continues its parent at the same depth.
    std::vector<double> chain_min(segs.size(), 1e300);
    std::vector<std::size_t> chain_of(segs.size());
    for (std::size_t i = 0; i < segs.size(); ++i) {
      const auto& g = segs[i];
      const bool cont = g.parent >= 0 && segs[static_cast<std::size_t>(g.parent)].depth == g.depth;
      chain_of[i] = cont ? chain_of[static_cast<std::size_t>(g.parent)] : i;
      const double R = g.radius_a + g.radius_b;  // 2 × mean radius
      const double d = seg_distance(p, g.a, g.b);
      chain_min[chain_of[i]] = std::min(chain_min[chain_of[i]], d * d / (R * R));
    }
    double density = 0.0;
    for (std::size_t i = 0; i < segs.size(); ++i)
      if (chain_min[i] < 1e300) density += wyvill(chain_min[i]);
    near += density > 0.0;
    worst = std::max(worst, std::abs(eval.eval(p) - (0.5 - density)));
  }
  CHECK(near > 250);
  CHECK(worst < 1e-12);
}

TEST_CASE("branch_solid: errors", "[procedural]") {
  CHECK_GEOM_ERROR(branch_solid(std::vector<TurtleSegment>{}), InvalidArgument,
                   "branch_solid: no segment with positive length and radius (of 0 segments)");
  TurtleSettings t;
  t.width = 0.0;
  CHECK_GEOM_ERROR(branch_solid(interpret(LWord::parse("FF"), t)), InvalidArgument,
                   "branch_solid: no segment with positive length and radius (of 2 segments)");
  CHECK(branch_solid(interpret(LWord::parse("FF"), t), {.min_radius = 0.1}).bounds_hint().max.z == Approx(2.2));
  CHECK_GEOM_ERROR(branch_solid(interpret(LWord::parse("F"), {}), {.min_radius = -1}), InvalidArgument,
                   "branch_solid: min_radius must be finite and >= 0, got -1");
}
