// Tapes and their evaluators: compilation, every evaluator on one shared
// suite, interval containment for every instruction (including singular
// boxes), and simplification on boxes.
#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include <geom/implicit/implicit.hpp>

#include "implicit_helpers.hpp"

using namespace geom;

namespace {

// One field per instruction kind (and a few variants); together they cover
// every TapeOp, which the containment test checks.
std::vector<Expr> op_fields() {
  const Expr X = x(), Y = y(), Z = z();
  return {
      Expr(2.5),                         // Const
      -X,                                // Neg
      abs(X),                            // Abs
      square(X),                         // Square
      sqrt(X),                           // Sqrt (clipped at 0)
      sqrt(X * Y),                       // Sqrt of a product through 0
      exp(X),                            // Exp
      log(X),                            // Log (−inf at and below 0)
      log(square(X) + Y * Expr(1e-3)),   // Log near 0
      sin(X * Expr(3.0)),                // Sin
      cos(X * Expr(3.0) + Y),            // Cos
      pow(X, 3.0),                       // PowInt, odd
      pow(X, 4.0),                       // PowInt, even
      pow(X, -2.0),                      // PowInt, negative (pole at 0)
      pow(X, -3.0),                      // PowInt, negative odd
      pow(X, 0.5),                       // PowReal (clipped base)
      pow(abs(X), 2.5),                  // PowReal
      pow(abs(X) + Expr(1e-300), -0.5),  // PowReal, negative exponent
      X + Y,                             // Add
      X - Y,                             // Sub
      X * Y,                             // Mul
      X / Y,                             // Div (through 0)
      (X + Z) / (Y * Z),                 // Div, both operands through 0
      min(X, Y),                         // Min
      max(X, Y),                         // Max
      atan2(Y, X),                       // Atan2 (cut and origin)
      X + Expr(2.0),                     // AddImm
      X * Expr(-3.0),                    // MulImm
      Expr(2.0) - X,                     // ImmSub
      X / Expr(3.0),                     // DivImm
      Expr(3.0) / X,                     // ImmDiv (through 0)
      min(X, Expr(0.5)),                 // MinImm
      max(X, Expr(-0.5)),                // MaxImm
      select(X, Y, Z),                   // Select
      select(X - Y, square(Z), -Z),      // Select on a difference
  };
}

std::vector<Box3> test_boxes() {
  std::vector<Box3> boxes;
  for (int i = 0; i < 300; ++i) {
    const vec3 a = test::uniform3(-3, 3);
    const double s = std::pow(10.0, test::uniform(-6, 0.5));
    const vec3 b = a + vec3(test::uniform(0, s), test::uniform(0, s), test::uniform(0, s));
    boxes.emplace_back(a, b);
  }
  // Boxes straddling singular points: 0 for sqrt/log/division/poles, the
  // atan2 cut, and degenerate (point) boxes at 0.
  const double e[] = {1e-300, 1e-12, 1e-3, 0.5};
  for (double w : e) {
    boxes.emplace_back(vec3(-w), vec3(w));
    boxes.emplace_back(vec3(0.0), vec3(w));
    boxes.emplace_back(vec3(-w), vec3(0.0));
    boxes.emplace_back(vec3(-w, -w, 0.5), vec3(w, w, 1.0));
    boxes.emplace_back(vec3(-2, -w, -w), vec3(-1, w, w));  // atan2 branch cut
  }
  boxes.emplace_back(vec3(0.0), vec3(0.0));
  boxes.emplace_back(vec3(-1, 0, 0), vec3(-1, 0, 0));
  return boxes;
}

// The two evaluators' values at pts, bit for bit.
void require_same_values(PointEvaluator& a, PointEvaluator& b, const std::vector<vec3>& pts) {
  std::vector<double> va(pts.size()), vb(pts.size());
  a.eval(pts, va);
  b.eval(pts, vb);
  for (std::size_t k = 0; k < pts.size(); ++k) REQUIRE(test::same(va[k], vb[k]));
}

}  // namespace

TEST_CASE("compile: hash-consing, immediates and slot reuse", "[implicit]") {
  // Two structurally identical but separately built subtrees become one.
  const Expr a = sqrt(square(x()) + square(y()));
  const Expr b = sqrt(square(x()) + square(y()));
  CHECK(a.id() != b.id());
  const Tape t = compile(a - b);
  // square x, square y, add, sqrt, sub: 5 instructions, not 9.
  CHECK(t.size() == 5);
  PointEvaluator ev(t);
  CHECK(ev.eval(vec3(3, 4, 0)) == 0.0);
  // Commutative operands are ordered, so x+y and y+x merge.
  CHECK(compile((x() + y()) * (y() + x())).size() == 2);
  // Constants become immediates: no Const instruction is left.
  const Tape s = compile(sphere(2.0, vec3(1, 2, 3)).field());
  for (const auto& ins : s.code()) CHECK(ins.op != TapeOp::Const);
  // A long sum needs only a few slots.
  std::vector<Expr> terms;
  for (int i = 0; i < 500; ++i) terms.push_back(sin(x() * Expr(double(i + 1))));
  const Tape big = compile(sum(terms));
  CHECK(big.size() >= 1000);
  CHECK(big.num_slots() < 20);
  CHECK(big.num_choices() == 0);
  CHECK(compile(min(x(), y())).num_choices() == 1);
  // A constant field compiles to one Const instruction.
  const Tape c = compile(Expr(4.5));
  REQUIRE(c.size() == 1);
  CHECK(c.code()[0].op == TapeOp::Const);
  CHECK(PointEvaluator(c).eval(vec3(1, 2, 3)) == 4.5);
  // A bare coordinate compiles to no instruction at all.
  const Tape yy = compile(y());
  CHECK(yy.size() == 0);
  CHECK(PointEvaluator(yy).eval(vec3(1, 2, 3)) == 2.0);
  CHECK(IntervalEvaluator(yy).eval(Box3(vec3(0), vec3(1, 5, 1))) == Interval(0, 5));
  CHECK(GradientEvaluator(yy).gradient(vec3(1, 2, 3)) == vec3(0, 1, 0));
}

TEST_CASE("evaluators: one suite for every evaluator on every operator", "[implicit]") {
  const auto pts = test::random_points(300, -2.5, 2.5);
  std::size_t checked = 0;
  for (const Expr& f : op_fields()) checked += test::check_evaluators(f, pts).gradient_checked;
  CHECK(checked > 300 * op_fields().size() * 3 / 4);
}

TEST_CASE("evaluators: blocks, tails and sizes", "[implicit]") {
  const Tape t = compile(sphere(1.0).field());
  PointEvaluator ev(t);
  for (std::size_t n : {std::size_t(0), std::size_t(1), PointEvaluator::kBlock - 1,
                        PointEvaluator::kBlock, PointEvaluator::kBlock + 1, std::size_t(1000)}) {
    const auto pts = test::random_points(n, -2, 2);
    std::vector<double> out(n);
    ev.eval(pts, out);
    for (std::size_t i = 0; i < n; ++i) CHECK(out[i] == glm::length(pts[i]) - 1.0);
    std::vector<double> vals(n);
    std::vector<vec3> grads(n);
    GradientEvaluator ge(t);
    ge.eval(pts, vals, grads);
    ge.eval(pts, {}, grads);  // values are optional
    for (std::size_t i = 0; i < n; ++i) test::require_near(grads[i], pts[i] / glm::length(pts[i]), 1e-14);
  }
  // set_tape switches tapes and grows scratch memory as needed.
  std::vector<Expr> many;
  for (int i = 0; i < 50; ++i) many.push_back(sphere(0.1, test::uniform3(-1, 1)).field());
  const Tape big = compile(min(many));
  ev.set_tape(big);
  CHECK(ev.tape().size() == big.size());
  const vec3 p(0.3, 0.2, 0.1);
  double ref = INFINITY;
  for (const auto& e : many) ref = std::min(ref, e.evaluate(p));
  CHECK(ev.eval(p) == Approx(ref).epsilon(1e-15));
  IntervalEvaluator ie(t);
  ie.set_tape(big);
  CHECK(ie.eval(Box3(p, p)).contains(ev.eval(p)));
  GradientEvaluator ge(t);
  ge.set_tape(big);
  CHECK(ge.tape().size() == big.size());
}

TEST_CASE("interval: containment for every instruction on random and singular boxes",
          "[implicit]") {
  std::set<TapeOp> covered;
  const auto boxes = test_boxes();
  for (const Expr& f : op_fields()) {
    const Tape t = compile(f);
    for (const auto& ins : t.code()) covered.insert(ins.op);
    IntervalEvaluator ie(t);
    PointEvaluator pe(t);
    for (const Box3& b : boxes) {
      const Interval iv = ie.eval(b);
      const auto pts = test::box_samples(b, 5, 16);
      std::vector<double> v(pts.size());
      pe.eval(pts, v);
      for (std::size_t i = 0; i < pts.size(); ++i) {
        if (test::encloses(iv, v[i])) continue;
        INFO(f.to_string() << " on [" << b.min.x << ", " << b.max.x << "] x [" << b.min.y << ", "
                           << b.max.y << "] x [" << b.min.z << ", " << b.max.z << "]: value "
                           << v[i] << " outside [" << iv.lo << ", " << iv.hi << "]");
        REQUIRE(test::encloses(iv, v[i]));
      }
    }
  }
  // Every instruction kind was exercised.
  for (int op = 0; op <= static_cast<int>(TapeOp::Select); ++op) {
    INFO("TapeOp " << op);
    CHECK(covered.count(static_cast<TapeOp>(op)) == 1);
  }
}

TEST_CASE("interval: containment for every primitive and operator", "[implicit]") {
  const Skeleton sk[] = {Skeleton::point(vec3(0.3, 0, 0), 1.0),
                         Skeleton::segment(vec3(-0.5, 0, 0), vec3(0.5, 0.2, 0), 0.6, 0.8),
                         Skeleton::triangle(vec3(0, 0, 0.3), vec3(1, 0, 0.3), vec3(0, 1, 0.3), 0.5)};
  mat3 q(1.0);
  q[0][1] = 0.3;
  q[2][2] = -0.5;
  const std::vector<Solid> solids = {
      half_space(vec3(1, 2, -1), 0.3),
      sphere(1.0, vec3(0.2, 0, 0)),
      ellipsoid(vec3(1, 0.5, 0.7)),
      ellipsoid_distance(vec3(1, 0.5, 0.7)),
      box(vec3(1, 2, 0.5)),
      rounded_box(vec3(1, 2, 1.5), 0.2),
      cylinder(0.7),
      cylinder(0.7, 1.2),
      cone(0.5),
      cone(0.8, 1.5),
      capsule(vec3(-1, 0, 0), vec3(1, 0.5, 0), 0.3),
      torus(1.0, 0.3),
      quadric(q, vec3(0.1, 0, 0), -1.0),
      superellipsoid(vec3(1, 0.8, 0.6), 3.0),
      superquadric(vec3(1, 0.8, 0.6), 0.5, 1.5),
      gyroid(2.0, 0.3),
      tpms(Tpms::SchwarzP, 1.5, 0.0),
      tpms(Tpms::Diamond, 1.5, 0.2),
      blobby(sk, Falloff::Wyvill),
      blobby(sk, Falloff::Blinn, 0.3, 2.0),
      blobby(sk, Falloff::Metaball),
      smooth_union(sphere(0.6), box(vec3(1)).translate(vec3(0.5, 0, 0)), 0.2),
      smooth_intersection(sphere(0.6), box(vec3(1)), 0.2),
      smooth_difference(sphere(0.6), box(vec3(1)), 0.2),
      (sphere(0.5) | box(vec3(0.8)).translate(vec3(0.6, 0, 0))) - cylinder(0.2),
      ~sphere(1.0),
      sphere(0.5).shell(0.1),
      box(vec3(1)).rotate(vec3(1, 1, 0), 0.7).scale(vec3(1, 2, 0.5)),
      linear_array(sphere(0.2), 4, vec3(0.5, 0, 0)),
      polar_array(box(vec3(0.2)).translate(vec3(1, 0, 0)), 6, vec3(0, 0, 1)),
  };
  for (const Solid& s : solids) {
    const Tape t = compile(s.field());
    IntervalEvaluator ie(t);
    PointEvaluator pe(t);
    for (int i = 0; i < 120; ++i) {
      const vec3 a = test::uniform3(-2, 2);
      const double w = std::pow(10.0, test::uniform(-4, 0.3));
      const Box3 b(a, a + vec3(test::uniform(0, w), test::uniform(0, w), test::uniform(0, w)));
      const Interval iv = ie.eval(b);
      const auto pts = test::box_samples(b, 4, 16);
      std::vector<double> v(pts.size());
      pe.eval(pts, v);
      for (std::size_t k = 0; k < pts.size(); ++k) {
        if (test::encloses(iv, v[k])) continue;
        INFO("solid " << s.field().to_string().substr(0, 200));
        REQUIRE(test::encloses(iv, v[k]));
      }
    }
  }
}

TEST_CASE("interval: decided choices follow the point semantics", "[implicit]") {
  const Tape t = compile(min(x(), y()));
  IntervalEvaluator ie(t);
  (void)ie.eval(Box3(vec3(0, 2, 0), vec3(1, 3, 0)));
  REQUIRE(ie.choices().size() == 1);
  CHECK(ie.choices()[0] == Choice::First);
  CHECK(ie.has_decided_choices());
  (void)ie.eval(Box3(vec3(2, 0, 0), vec3(3, 1, 0)));
  CHECK(ie.choices()[0] == Choice::Second);
  (void)ie.eval(Box3(vec3(0, 0, 0), vec3(3, 1, 0)));
  CHECK(ie.choices()[0] == Choice::Both);
  CHECK_FALSE(ie.has_decided_choices());
  CHECK(ie.simplify().size() == t.size());
  // Ties go to the first operand, as in the point evaluator: min on [1,1]x[1,1].
  (void)ie.eval(Box3(vec3(1, 1, 0), vec3(1, 1, 0)));
  CHECK(ie.choices()[0] == Choice::First);
}

TEST_CASE("simplify: the shortened tape equals the full tape bit for bit on its box",
          "[implicit]") {
  // A CSG part of many primitives.
  std::vector<Solid> parts;
  for (int i = 0; i < 24; ++i) {
    const vec3 c = test::uniform3(-2, 2);
    switch (i % 4) {
      case 0: parts.push_back(sphere(test::uniform(0.2, 0.6), c)); break;
      case 1: parts.push_back(box(vec3(test::uniform(0.2, 0.8)), c)); break;
      case 2: parts.push_back(cylinder(0.2, 0.8).rotate(vec3(1, 0, 0), 0.5).translate(c)); break;
      default: parts.push_back(torus(0.4, 0.1).translate(c)); break;
    }
  }
  const Solid part = (unite(std::span(parts).subspan(0, 16)) - unite(std::span(parts).subspan(16))) &
                     ~sphere(0.3, vec3(0.1, 0.2, 0.3));
  const Tape full = compile(part.field());
  PointEvaluator pe_full(full), pe_short(full);
  std::size_t shorter = 0, cases = 0;
  for (int i = 0; i < 200; ++i) {
    const vec3 a = test::uniform3(-2.5, 2.5);
    const double w = std::pow(10.0, test::uniform(-3, 0));
    const Box3 b(a, a + vec3(w));
    const Tape s = simplify(full, b);
    CHECK(s.size() <= full.size());
    if (s.size() < full.size()) ++shorter;
    ++cases;
    pe_short.set_tape(s);
    require_same_values(pe_full, pe_short, test::box_samples(b, 5, 64));
    // Nested boxes simplify further and stay exact.
    const Box3 inner(b.min, b.center());
    const Tape s2 = simplify(s, inner);
    CHECK(s2.size() <= s.size());
    pe_short.set_tape(s2);
    require_same_values(pe_full, pe_short, test::box_samples(inner, 4, 16));
    // The other evaluators run simplified tapes too.
    GradientEvaluator gf(full), gs(s);
    const vec3 p = b.center();
    double vf = 0, vs = 0;
    const vec3 g1 = gf.gradient(p, &vf), g2 = gs.gradient(p, &vs);
    CHECK(vf == vs);
    CHECK(g1 == g2);
  }
  CHECK(shorter > cases * 9 / 10);
  // A small box near one sphere keeps only a handful of instructions.
  const Tape tiny = simplify(full, Box3(parts[0].bounds_hint().center() - vec3(1e-3),
                                        parts[0].bounds_hint().center() + vec3(1e-3)));
  CHECK(tiny.size() * 5 < full.size());
}

TEST_CASE("simplify: blended CSG folds what its decided blends leave, and stays exact", "[implicit]") {
  // Smooth unions, differences and intersections of spheres and boxes: on
  // boxes away from a blend, the blend's max is decided to 0 and what
  // remains of it, min(a, b) - (r/4) 0^2, folds to one side. Every simplified
  // tape must give the full tape's values and gradients bit for bit, and
  // keep no instruction whose operands are all constants.
  std::mt19937_64 gen(77);
  const auto uni = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(gen); };
  Solid part = sphere(0.7);
  for (int i = 0; i < 12; ++i) {
    const vec3 c(uni(-2, 2), uni(-2, 2), uni(-2, 2));
    const Solid q = i % 2 ? sphere(uni(0.2, 0.6), c) : box(vec3(uni(0.3, 0.9)), c);
    const double r = uni(0.05, 0.3);
    part = i % 3 == 0 ? smooth_union(part, q, r) : i % 3 == 1 ? smooth_difference(part, q, r) : smooth_union(q, part, r);
  }
  part = smooth_intersection(part, sphere(2.5), 0.2);
  const Tape full = compile(part.field());
  PointEvaluator pf(full), ps(full);
  GradientEvaluator gf(full), gs(full);
  const auto foldable = [](TapeOp op) {
    switch (op) {
      case TapeOp::Neg: case TapeOp::Abs: case TapeOp::Square: case TapeOp::AddImm: case TapeOp::MulImm:
      case TapeOp::ImmSub: case TapeOp::DivImm: case TapeOp::ImmDiv: case TapeOp::MinImm: case TapeOp::MaxImm:
        return 1;
      case TapeOp::Add: case TapeOp::Sub: case TapeOp::Mul: case TapeOp::Div: case TapeOp::Min: case TapeOp::Max:
        return 2;
      default: return 0;
    }
  };
  std::size_t total = 0;
  for (int i = 0; i < 300; ++i) {
    const vec3 a(uni(-3, 3), uni(-3, 3), uni(-3, 3));
    const double w = std::pow(10.0, uni(-2, 0.3));
    const Box3 b(a, a + vec3(w));
    const Tape s = simplify(full, b);
    total += s.size();
    const auto code = s.code();
    const auto is_const = [&](std::uint32_t id) { return id >= 3 && code[id - 3].op == TapeOp::Const; };
    for (const auto& ins : code) {
      const int ar = foldable(ins.op);
      INFO("box " << i << ", op " << static_cast<int>(ins.op));
      CHECK_FALSE((ar >= 1 && is_const(ins.a) && (ar == 1 || is_const(ins.b))));
    }
    ps.set_tape(s);
    gs.set_tape(s);
    const auto pts = test::box_samples(b, 5, 32);
    require_same_values(pf, ps, pts);
    std::vector<vec3> g1(pts.size()), g2(pts.size());
    std::vector<double> d1(pts.size()), d2(pts.size());
    gf.eval(pts, d1, g1);
    gs.eval(pts, d2, g2);
    for (std::size_t k = 0; k < pts.size(); ++k) {
      REQUIRE(test::same(d1[k], d2[k]));
      REQUIRE(g1[k] == g2[k]);
    }
  }
  // Most boxes see one or two solids of the thirteen: far less than the whole.
  CHECK(total < 300 * full.size() / 3);
}

TEST_CASE("simplify: constants chosen by min/max and select branches", "[implicit]") {
  // min(x, 0.5) on x >= 1 is the constant 0.5; select picks one branch.
  const Tape t = compile(min(x(), Expr(0.5)) + select(y(), z(), square(z())));
  const Tape s = simplify(t, Box3(vec3(1, -2, -1), vec3(2, -1, 1)));
  CHECK(s.size() < t.size());
  CHECK(s.num_choices() == 0);
  PointEvaluator a(t), b(s);
  for (const vec3& p : test::box_samples(Box3(vec3(1, -2, -1), vec3(2, -1, 1)), 4, 0))
    CHECK(a.eval(p) == b.eval(p));
  const Tape s2 = simplify(t, Box3(vec3(-2, 1, -1), vec3(-1, 2, 1)));
  PointEvaluator c(s2);
  for (const vec3& p : test::box_samples(Box3(vec3(-2, 1, -1), vec3(-1, 2, 1)), 4, 0))
    CHECK(a.eval(p) == c.eval(p));
  // A field that simplifies to a constant on the box.
  const Tape k = simplify(compile(max(x(), Expr(3.0))), Box3(vec3(0), vec3(1)));
  CHECK(PointEvaluator(k).eval(vec3(0.5)) == 3.0);
  // What decided branches leave constant is folded: max(x, 3) + min(y, 2)^2
  // on x < 3, y > 2 is the one constant 3 + 2^2, and 0.5 (z - 0) * 1 + (-0)
  // is 0.5 z.
  const Tape f = simplify(compile(max(x(), Expr(3.0)) + square(min(y(), Expr(2.0)))), Box3(vec3(0, 3, 0), vec3(1, 4, 1)));
  CHECK(f.size() == 1);
  CHECK(PointEvaluator(f).eval(vec3(0.5, 3.5, 0.5)) == 7.0);
  const Expr zero = max(x(), Expr(0.0)) * Expr(0.0), one = max(x(), Expr(1.0));
  const Tape t2 = compile((z() - zero) * one * Expr(0.5) + (-zero));
  const Box3 b2(vec3(-2, -1, -1), vec3(-1, 1, 1));
  const Tape g = simplify(t2, b2);
  CHECK(g.size() == 1);  // MulImm(z, 0.5)
  PointEvaluator full2(t2), short2(g);
  for (const vec3& p : test::box_samples(b2, 4, 0)) CHECK(short2.eval(p) == full2.eval(p));
}

TEST_CASE("simplify: a smooth union far from its blend keeps only the nearer solid", "[implicit]") {
  // Two spheres 10 apart, blended with r = 0.5: on a box round the first,
  // the fields differ by more than r, so the blend's max is decided to 0
  // and its min to the first sphere; the second sphere's instructions go.
  const Solid a = sphere(1.0), b = sphere(1.0, vec3(10, 0, 0));
  const Tape t = compile(smooth_union(a, b, 0.5).field());
  const Box3 box(vec3(-1.5), vec3(1.5));
  const Tape s = simplify(t, box);
  const Tape alone = compile(a.field());
  // The sphere alone: min(., .) - (r/4) 0^2 folds to the first sphere (x - (+0) is x).
  CHECK(s.size() == alone.size());
  CHECK(s.num_choices() == 0);
  PointEvaluator full(t), local(s), one(alone);
  for (const vec3& p : test::box_samples(box, 5, 0)) {
    CHECK(local.eval(p) == full.eval(p));  // bit for bit (see above)
    CHECK(local.eval(p) == one.eval(p));   // and the first sphere's own value
  }
  // In the blend both stay, and the value is the polynomial smooth minimum
  // mix(f_b, f_a, h) - r h (1 - h), h = clamp(1/2 + (f_b - f_a) / (2r), 0, 1).
  const Tape near = simplify(t, Box3(vec3(4.5, -0.5, -0.5), vec3(5.5, 0.5, 0.5)));
  CHECK(near.size() > alone.size() * 2);
  PointEvaluator blend(near), fb(compile(b.field()));
  for (const vec3& p : test::box_samples(Box3(vec3(4.5, -0.5, -0.5), vec3(5.5, 0.5, 0.5)), 4, 0)) {
    const double va = one.eval(p), vb = fb.eval(p);
    const double h = std::clamp(0.5 + (vb - va) / (2 * 0.5), 0.0, 1.0);
    CHECK(blend.eval(p) == Approx(vb + (va - vb) * h - 0.5 * h * (1 - h)).margin(1e-14));
  }
}

TEST_CASE("tape and evaluator errors", "[implicit]") {
  const Tape t = compile(sphere(1.0).field());
  const std::vector<Choice> wrong(t.size() + 1, Choice::Both);
  CHECK_GEOM_ERROR(t.simplify(wrong), InvalidArgument,
                   "Tape::simplify: needs one choice per instruction (" +
                       std::to_string(t.size()) + " instructions, " +
                       std::to_string(t.size() + 1) + " choices)");
  CHECK_GEOM_ERROR(PointEvaluator(Tape()), InvalidArgument, "PointEvaluator: empty tape");
  CHECK_GEOM_ERROR(IntervalEvaluator(Tape()), InvalidArgument, "IntervalEvaluator: empty tape");
  CHECK_GEOM_ERROR(GradientEvaluator(Tape()), InvalidArgument, "GradientEvaluator: empty tape");
  PointEvaluator pe(t);
  std::vector<vec3> pts(3);
  std::vector<double> out(2);
  CHECK_GEOM_ERROR(pe.eval(pts, out), InvalidArgument,
                   "PointEvaluator::eval: out has 2 entries for 3 points");
  GradientEvaluator ge(t);
  std::vector<vec3> g(2);
  CHECK_GEOM_ERROR(ge.eval(pts, {}, g), InvalidArgument,
                   "GradientEvaluator::eval: outputs must have one entry per point (3 points, 0 "
                   "values, 2 gradients)");
  CHECK(Tape().size() == 0);
  CHECK_FALSE(Tape().valid());
  CHECK(Tape().simplify({}).size() == 0);
}
