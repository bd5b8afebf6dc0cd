// LSystem: words, the rule parser (a recursive-descent parser for the
// productions and their parameter expressions, compiled to small postfix
// programs) and parallel derivation with contexts, conditions and seeded
// stochastic choice.
#include <geom/procedural/lsystem.hpp>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <numbers>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <tbb/parallel_for.h>

#include <geom/core/error.hpp>

#include "lsystem_impl.hpp"
#include "core/format_impl.hpp"

namespace geom {

namespace {

using detail::LGrammar;
using detail::LGroup;
using detail::LPattern;
using detail::LProduction;
using detail::LProgram;
using Op = LProgram::Op;

using detail::num;

// ------------------------------------------------------------ functions ---

struct Function {
  const char* name;
  int arity;
};
constexpr Function kFunctions[] = {
    {"sin", 1}, {"cos", 1},   {"tan", 1},  {"asin", 1},  {"acos", 1}, {"atan", 1},
    {"sqrt", 1}, {"abs", 1},  {"exp", 1},  {"log", 1},   {"floor", 1}, {"ceil", 1},
    {"atan2", 2}, {"min", 2}, {"max", 2},  {"pow", 2},
};

double apply1(int fn, double a) {
  switch (fn) {
    case 0: return std::sin(a);
    case 1: return std::cos(a);
    case 2: return std::tan(a);
    case 3: return std::asin(a);
    case 4: return std::acos(a);
    case 5: return std::atan(a);
    case 6: return std::sqrt(a);
    case 7: return std::abs(a);
    case 8: return std::exp(a);
    case 9: return std::log(a);
    case 10: return std::floor(a);
    default: return std::ceil(a);
  }
}
double apply2(int fn, double a, double b) {
  switch (fn) {
    case 12: return std::atan2(a, b);
    case 13: return std::min(a, b);
    case 14: return std::max(a, b);
    default: return std::pow(a, b);
  }
}

bool is_reserved(char c) {
  return c == '(' || c == ')' || c == ',' || c == '<' || c == '>' || c == ':';
}
bool is_symbol_char(char c) {
  return c > ' ' && c < 127 && !is_reserved(c);
}
bool is_ident_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
bool is_ident(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

// --------------------------------------------------------------- parser ---

/// Parses one text (a rule, the axiom or a word); errors name `what` (e.g.
/// `rule 2 "a -> b"`) and the 1-based column.
class Parser {
 public:
  Parser(std::string_view text, std::string what, const LSystemOptions* options)
      : s_(text), what_(std::move(what)), options_(options) {}

  [[noreturn]] void fail(const std::string& message, std::size_t pos) const {
    throw Error(ErrorCode::InvalidArgument,
                "LSystem: " + what_ + ": " + message + " at column " + std::to_string(pos + 1));
  }

  void skip() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  bool at_end() {
    skip();
    return pos_ >= s_.size();
  }
  char peek() {
    skip();
    return pos_ < s_.size() ? s_[pos_] : '\0';
  }
  bool at_arrow() {
    skip();
    return pos_ + 1 < s_.size() && s_[pos_] == '-' && s_[pos_ + 1] == '>';
  }
  bool accept(char c) {
    if (peek() == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool accept2(const char* two) {
    skip();
    if (pos_ + 1 < s_.size() && s_[pos_] == two[0] && s_[pos_ + 1] == two[1]) {
      pos_ += 2;
      return true;
    }
    return false;
  }
  void expect(char c, const char* context) {
    if (!accept(c)) {
      if (at_end()) fail(std::string("expected '") + c + "' " + context + ", got the end", pos_);
      fail(std::string("expected '") + c + "' " + context + ", got '" + s_[pos_] + "'", pos_);
    }
  }
  std::size_t pos() {
    skip();
    return pos_;
  }

  std::string identifier() {
    skip();
    const std::size_t b = pos_;
    if (pos_ >= s_.size() || !is_ident_start(s_[pos_])) {
      if (pos_ >= s_.size()) fail("expected a parameter name, got the end", pos_);
      fail(std::string("expected a parameter name, got '") + s_[pos_] + "'", pos_);
    }
    while (pos_ < s_.size() && is_ident(s_[pos_])) ++pos_;
    return std::string(s_.substr(b, pos_ - b));
  }

  /// A module symbol (not the start of the arrow, not reserved).
  char symbol(const char* context) {
    skip();
    if (pos_ >= s_.size()) fail(std::string("expected a symbol ") + context + ", got the end", pos_);
    const char c = s_[pos_];
    if (!is_symbol_char(c) || at_arrow())
      fail(std::string("expected a symbol ") + context + ", got '" + (at_arrow() ? std::string("->") : std::string(1, c)) + "'",
           pos_);
    ++pos_;
    return c;
  }

  double number() {
    skip();
    const std::size_t b = pos_;
    double v = 0.0;
    const auto r = std::from_chars(s_.data() + pos_, s_.data() + s_.size(), v);
    if (r.ec != std::errc() || r.ptr == s_.data() + pos_) fail("expected a number", b);
    pos_ = static_cast<std::size_t>(r.ptr - s_.data());
    return v;
  }

  // --- expressions -------------------------------------------------------
  /// Compile an expression; names resolve to `formals` (slots), then the
  /// constants, then pi.
  LProgram expression(const std::vector<std::string>& formals) {
    formals_ = &formals;
    LProgram p;
    depth_ = 0;
    max_depth_ = 0;
    parse_or(p);
    p.max_stack = max_depth_;
    return p;
  }

 private:
  void emit(LProgram& p, LProgram::Instr in, int stack_delta) {
    p.code.push_back(in);
    depth_ += stack_delta;
    max_depth_ = std::max(max_depth_, depth_);
  }
  void parse_or(LProgram& p) {
    parse_and(p);
    while (accept2("||")) {
      parse_and(p);
      emit(p, {Op::Or}, -1);
    }
  }
  void parse_and(LProgram& p) {
    parse_cmp(p);
    while (accept2("&&")) {
      parse_cmp(p);
      emit(p, {Op::And}, -1);
    }
  }
  void parse_cmp(LProgram& p) {
    parse_add(p);
    for (;;) {
      Op op;
      if (accept2("<=")) op = Op::Le;
      else if (accept2(">=")) op = Op::Ge;
      else if (accept2("==")) op = Op::Eq;
      else if (accept2("!=")) op = Op::Ne;
      else if (peek() == '<') { ++pos_; op = Op::Lt; }
      else if (peek() == '>') { ++pos_; op = Op::Gt; }
      else return;
      parse_add(p);
      emit(p, {op}, -1);
    }
  }
  void parse_add(LProgram& p) {
    parse_mul(p);
    for (;;) {
      if (at_arrow()) return;
      if (accept('+')) {
        parse_mul(p);
        emit(p, {Op::Add}, -1);
      } else if (accept('-')) {
        parse_mul(p);
        emit(p, {Op::Sub}, -1);
      } else {
        return;
      }
    }
  }
  void parse_mul(LProgram& p) {
    parse_unary(p);
    for (;;) {
      if (accept('*')) {
        parse_unary(p);
        emit(p, {Op::Mul}, -1);
      } else if (accept('/')) {
        parse_unary(p);
        emit(p, {Op::Div}, -1);
      } else {
        return;
      }
    }
  }
  void parse_unary(LProgram& p) {
    if (!at_arrow() && accept('-')) {
      parse_unary(p);
      emit(p, {Op::Neg}, 0);
    } else if (peek() == '!' && !(pos_ + 1 < s_.size() && s_[pos_ + 1] == '=')) {
      ++pos_;
      parse_unary(p);
      emit(p, {Op::Not}, 0);
    } else if (accept('+')) {
      parse_unary(p);
    } else {
      parse_power(p);
    }
  }
  void parse_power(LProgram& p) {
    parse_primary(p);
    if (accept('^')) {
      parse_unary(p);  // right associative; binds tighter than unary minus on its left
      emit(p, {Op::Pow}, -1);
    }
  }
  void parse_primary(LProgram& p) {
    skip();
    if (pos_ >= s_.size()) fail("expected an expression, got the end", pos_);
    const char c = s_[pos_];
    if (c == '(') {
      ++pos_;
      parse_or(p);
      expect(')', "to close the parenthesis");
      return;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      emit(p, {Op::Num, 0, 0, number()}, 1);
      return;
    }
    if (is_ident_start(c)) {
      const std::size_t b = pos_;
      const std::string name = identifier();
      if (peek() == '(') {
        for (int f = 0; f < static_cast<int>(std::size(kFunctions)); ++f) {
          if (name != kFunctions[f].name) continue;
          ++pos_;
          parse_or(p);
          if (kFunctions[f].arity == 2) {
            expect(',', std::string("between the arguments of " + name).c_str());
            parse_or(p);
          }
          expect(')', std::string("after the argument" + std::string(kFunctions[f].arity == 2 ? "s" : "") +
                                  " of " + name)
                          .c_str());
          emit(p, {kFunctions[f].arity == 1 ? Op::Fn1 : Op::Fn2, static_cast<std::uint8_t>(f)},
               kFunctions[f].arity == 1 ? 0 : -1);
          return;
        }
        fail("unknown function '" + name + "'", b);
      }
      const auto& formals = *formals_;
      for (std::size_t k = 0; k < formals.size(); ++k)
        if (formals[k] == name) {
          emit(p, {Op::Var, 0, static_cast<std::uint32_t>(k)}, 1);
          return;
        }
      if (options_) {
        const auto it = options_->constants.find(name);
        if (it != options_->constants.end()) {
          emit(p, {Op::Num, 0, 0, it->second}, 1);
          return;
        }
      }
      if (name == "pi") {
        emit(p, {Op::Num, 0, 0, std::numbers::pi}, 1);
        return;
      }
      std::string known;
      for (const auto& f : formals) known += (known.empty() ? "" : ", ") + f;
      fail("unknown name '" + name + "' (parameters: " + (known.empty() ? "none" : known) +
               (options_ && !options_->constants.empty() ? "; or a constant" : "") + ")",
           b);
    }
    fail(std::string("expected an expression, got '") + c + "'", pos_);
  }

  std::string_view s_;
  std::size_t pos_ = 0;
  std::string what_;
  const LSystemOptions* options_;
  const std::vector<std::string>* formals_ = nullptr;
  int depth_ = 0, max_depth_ = 0;
};

/// Modules with formal parameters, up to one of < > : -> or the end.
std::vector<LPattern> parse_formal_modules(Parser& ps, std::vector<std::string>& formals,
                                           std::vector<std::size_t>& formal_pos, const char* context) {
  std::vector<LPattern> out;
  for (;;) {
    const char c = ps.peek();
    if (c == '\0' || c == '<' || c == '>' || c == ':' || ps.at_arrow()) break;
    const std::size_t at = ps.pos();
    LPattern m;
    m.symbol = ps.symbol(context);
    if (m.symbol == '[' || m.symbol == ']')
      ps.fail(std::string("brackets are not allowed in a predecessor or context"), at);
    if (ps.accept('(')) {
      do {
        const std::size_t np = ps.pos();
        std::string name = ps.identifier();
        for (const auto& f : formals)
          if (f == name) ps.fail("duplicate parameter name '" + name + "'", np);
        formals.push_back(std::move(name));
        formal_pos.push_back(np);
        ++m.arity;
      } while (ps.accept(','));
      ps.expect(')', "after the parameter names");
    }
    out.push_back(m);
  }
  return out;
}

/// Successor modules with parameter expressions, to the end.
std::vector<detail::LSuccessorModule> parse_successor(Parser& ps, const std::vector<std::string>& formals) {
  std::vector<detail::LSuccessorModule> out;
  while (!ps.at_end()) {
    detail::LSuccessorModule m;
    m.symbol = ps.symbol("in the successor");
    if (ps.accept('(')) {
      do {
        m.params.push_back(ps.expression(formals));
      } while (ps.accept(','));
      ps.expect(')', "after the parameters");
    }
    out.push_back(std::move(m));
  }
  return out;
}

std::string strip_spaces(std::string_view s) {
  std::string out;
  for (char c : s)
    if (!std::isspace(static_cast<unsigned char>(c))) out += c;
  return out;
}

std::string pattern_text(const std::vector<LPattern>& ps) {
  std::string out;
  for (const auto& p : ps) {
    out += p.symbol;
    if (p.arity > 0) out += "(" + std::to_string(p.arity) + ")";
  }
  return out;
}

LProduction parse_production(const LRule& rule, int number, const LSystemOptions& options) {
  LProduction pr;
  pr.number = number;
  pr.text = rule.text;
  Parser ps(rule.text, "rule " + std::to_string(number) + " \"" + rule.text + "\"", &options);
  std::vector<std::string> formals;
  std::vector<std::size_t> formal_pos;
  const std::size_t start = ps.pos();
  std::vector<LPattern> first = parse_formal_modules(ps, formals, formal_pos, "as predecessor");
  std::vector<std::string> pred_formals;
  if (ps.accept('<')) {
    if (first.empty()) ps.fail("expected a left context before '<'", start);
    pr.left = std::move(first);
    const std::size_t at = ps.pos();
    first = parse_formal_modules(ps, formals, formal_pos, "as predecessor");
    if (first.size() != 1)
      ps.fail(first.empty() ? "expected a predecessor after '<'" : "the predecessor must be a single module", at);
  } else if (first.size() != 1) {
    if (first.empty()) ps.fail(ps.at_end() ? "expected a predecessor, got the end" : "expected a predecessor", start);
    ps.fail("the predecessor must be a single module (use '<' for a left context)", start);
  }
  pr.pred = first[0];
  if (ps.accept('>')) {
    const std::size_t at = ps.pos();
    pr.right = parse_formal_modules(ps, formals, formal_pos, "as right context");
    if (pr.right.empty()) ps.fail("expected a right context after '>'", at);
  }
  pr.num_vars = static_cast<int>(formals.size());
  if (ps.accept(':')) {
    const std::size_t at = ps.pos();
    if (ps.at_arrow() || ps.at_end()) ps.fail("expected a condition after ':'", at);
    pr.condition = ps.expression(formals);
    pr.has_condition = true;
    pr.info.condition = strip_spaces(std::string_view(rule.text).substr(at, ps.pos() - at));
  }
  if (!ps.accept2("->")) {
    if (ps.at_end()) ps.fail("expected '->', got the end", ps.pos());
    ps.fail(std::string("expected '->', got '") + ps.peek() + "'", ps.pos());
  }
  // ->(p): a probability right after the arrow.
  std::optional<double> p_text;
  if (ps.peek() == '(') {
    const std::size_t at = ps.pos();
    ps.accept('(');
    const std::size_t np = ps.pos();
    const double p = ps.number();
    ps.expect(')', "after the probability");
    if (!(p > 0.0 && p <= 1.0)) ps.fail("probability must be in (0, 1], got " + num(p), np);
    if (rule.probability) ps.fail("probability given both in the text and as an argument", at);
    p_text = p;
  }
  const std::size_t succ_at = ps.pos();
  pr.successor = parse_successor(ps, formals);
  pr.plain = true;
  for (const auto& m : pr.successor) {
    pr.plain = pr.plain && m.params.empty();
    pr.plain_symbols += m.symbol;
  }
  if (!pr.plain) pr.plain_symbols.clear();
  if (rule.probability) {
    const double p = *rule.probability;
    if (!(p > 0.0 && p <= 1.0))
      throw Error(ErrorCode::InvalidArgument, "LSystem: rule " + std::to_string(number) + " \"" + rule.text +
                                                  "\": probability must be in (0, 1], got " + num(p));
    pr.probability = p;
  } else if (p_text) {
    pr.probability = *p_text;
  }
  pr.info.predecessor = pr.pred.symbol;
  pr.info.left_context = pattern_text(pr.left);
  pr.info.right_context = pattern_text(pr.right);
  pr.info.successor = strip_spaces(std::string_view(rule.text).substr(std::min(succ_at, rule.text.size())));
  pr.info.probability = pr.probability;
  return pr;
}

/// Parse a word whose parameters are constant expressions.
LWord parse_word(std::string_view text, const std::string& what, const LSystemOptions* options) {
  Parser ps(text, what, options);
  const std::vector<std::string> none;
  const auto mods = parse_successor(ps, none);
  LWord w;
  std::vector<double> stack, params;
  for (std::size_t i = 0; i < mods.size(); ++i) {
    params.clear();
    for (const auto& p : mods[i].params) {
      const double v = p.eval(nullptr, stack);
      if (!std::isfinite(v))
        throw Error(ErrorCode::InvalidArgument, "LSystem: " + what + ": parameter of module " + std::to_string(i) +
                                                    " ('" + mods[i].symbol + "') is not finite (" + num(v) + ")");
      params.push_back(v);
    }
    w.push_back(mods[i].symbol, params);
  }
  return w;
}

// ------------------------------------------------------------ random ------

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
/// Uniform in [0, 1) from (seed, step, index): 53 bits of a SplitMix64 hash.
double unit_random(std::uint64_t seed, std::uint64_t step, std::uint64_t index) {
  const std::uint64_t h = splitmix64(splitmix64(splitmix64(seed) ^ step) ^ index);
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

}  // namespace

// ----------------------------------------------------------- LProgram ----

double detail::LProgram::eval(const double* vars, std::vector<double>& stack) const {
  stack.resize(static_cast<std::size_t>(std::max(max_stack, 1)));
  double* s = stack.data();
  int top = -1;
  for (const Instr& in : code) {
    switch (in.op) {
      case Op::Num: s[++top] = in.value; break;
      case Op::Var: s[++top] = vars[in.slot]; break;
      case Op::Neg: s[top] = -s[top]; break;
      case Op::Not: s[top] = s[top] == 0.0 ? 1.0 : 0.0; break;
      case Op::Fn1: s[top] = apply1(in.fn, s[top]); break;
      default: {
        const double b = s[top--];
        double& a = s[top];
        switch (in.op) {
          case Op::Add: a = a + b; break;
          case Op::Sub: a = a - b; break;
          case Op::Mul: a = a * b; break;
          case Op::Div: a = a / b; break;
          case Op::Pow: a = std::pow(a, b); break;
          case Op::Lt: a = a < b; break;
          case Op::Le: a = a <= b; break;
          case Op::Gt: a = a > b; break;
          case Op::Ge: a = a >= b; break;
          case Op::Eq: a = a == b; break;
          case Op::Ne: a = a != b; break;
          case Op::And: a = (a != 0.0 && b != 0.0) ? 1.0 : 0.0; break;
          case Op::Or: a = (a != 0.0 || b != 0.0) ? 1.0 : 0.0; break;
          case Op::Fn2: a = apply2(in.fn, a, b); break;
          default: LIBGEOM_ASSERT(false, "LProgram: unknown instruction");
        }
      }
    }
  }
  LIBGEOM_ASSERT(top == 0, "LProgram: unbalanced stack");
  return s[0];
}

// -------------------------------------------------------------- LWord ----

void LWord::push_back(char symbol, std::span<const double> params) {
  if (params_.size() + params.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorCode::InvalidArgument, "LWord: more than 2^32 - 1 parameters in one word");
  symbols_.push_back(symbol);
  params_.insert(params_.end(), params.begin(), params.end());
  offsets_.push_back(static_cast<std::uint32_t>(params_.size()));
}

void LWord::append(const LWord& other) {
  if (params_.size() + other.params_.size() > std::numeric_limits<std::uint32_t>::max())
    throw Error(ErrorCode::InvalidArgument, "LWord: more than 2^32 - 1 parameters in one word");
  const auto base = static_cast<std::uint32_t>(params_.size());
  symbols_ += other.symbols_;
  params_.insert(params_.end(), other.params_.begin(), other.params_.end());
  for (std::size_t i = 1; i < other.offsets_.size(); ++i) offsets_.push_back(base + other.offsets_[i]);
}

void LWord::append_symbols(std::string_view symbols) {
  symbols_ += symbols;
  offsets_.insert(offsets_.end(), symbols.size(), static_cast<std::uint32_t>(params_.size()));
}

void LWord::reserve(std::size_t modules, std::size_t params) {
  symbols_.reserve(modules);
  offsets_.reserve(modules + 1);
  params_.reserve(params);
}

LWord LWord::parse(std::string_view text) { return parse_word(text, "word \"" + std::string(text) + "\"", nullptr); }

std::string LWord::str() const {
  std::string out;
  out.reserve(symbols_.size() + 6 * params_.size());
  for (std::size_t i = 0; i < size(); ++i) {
    out += symbols_[i];
    const auto p = params(i);
    if (p.empty()) continue;
    out += '(';
    for (std::size_t k = 0; k < p.size(); ++k) {
      if (k) out += ',';
      out += num(p[k]);
    }
    out += ')';
  }
  return out;
}

std::vector<LModule> LWord::modules() const {
  std::vector<LModule> out(size());
  for (std::size_t i = 0; i < size(); ++i) {
    out[i].symbol = symbols_[i];
    const auto p = params(i);
    out[i].params.assign(p.begin(), p.end());
  }
  return out;
}

// ------------------------------------------------------------ LSystem ----

LSystem::LSystem(std::string_view axiom, const std::vector<LRule>& rules, const LSystemOptions& options) {
  auto g = std::make_shared<LGrammar>();
  g->options = options;
  if (options.max_length == 0)
    throw Error(ErrorCode::InvalidArgument, "LSystem: max_length must be positive, got 0");
  for (const auto& [name, value] : options.constants) {
    bool ok = !name.empty() && is_ident_start(name[0]);
    for (char c : name) ok = ok && is_ident(c);
    if (!ok)
      throw Error(ErrorCode::InvalidArgument, "LSystem: constant name \"" + name + "\" is not an identifier");
    if (!std::isfinite(value))
      throw Error(ErrorCode::InvalidArgument, "LSystem: constant " + name + " must be finite, got " + num(value));
  }
  for (char c : options.ignore) {
    if (c == '[' || c == ']')
      throw Error(ErrorCode::InvalidArgument,
                  "LSystem: ignore must not contain brackets, got \"" + options.ignore + "\"");
    g->ignore[static_cast<unsigned char>(c)] = true;
  }
  g->axiom = parse_word(axiom, "axiom \"" + std::string(axiom) + "\"", &g->options);
  if (g->axiom.size() > options.max_length)
    throw Error(ErrorCode::InvalidArgument, "LSystem: axiom has " + std::to_string(g->axiom.size()) +
                                                " modules, more than max_length " + std::to_string(options.max_length));
  for (std::size_t r = 0; r < rules.size(); ++r)
    g->productions.push_back(parse_production(rules[r], static_cast<int>(r + 1), g->options));

  // Stochastic groups: same predecessor, contexts and condition.
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < g->productions.size(); ++i) {
    const LProduction& p = g->productions[i];
    const std::string key = pattern_text(p.left) + "<" + pattern_text({p.pred}) + ">" + pattern_text(p.right) +
                            ":" + p.info.condition;
    const auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) {
      keys.push_back(key);
      g->groups.push_back({{static_cast<int>(i)}, {}});
    } else {
      g->groups[static_cast<std::size_t>(it - keys.begin())].members.push_back(static_cast<int>(i));
    }
  }
  for (auto& grp : g->groups) {
    double total = 0.0;
    std::string list;
    for (int m : grp.members) {
      const auto& p = g->productions[static_cast<std::size_t>(m)];
      total += p.probability;
      grp.cumulative.push_back(total);
      list += (list.empty() ? "" : ", ") + std::to_string(p.number) + " (" + num(p.probability) + ")";
    }
    if (std::abs(total - 1.0) > 1e-9) {
      const auto& p0 = g->productions[static_cast<std::size_t>(grp.members[0])];
      std::string side = std::string(1, p0.pred.symbol);
      if (!p0.left.empty()) side = p0.info.left_context + " < " + side;
      if (!p0.right.empty()) side += " > " + p0.info.right_context;
      if (p0.has_condition) side += " : " + p0.info.condition;
      throw Error(ErrorCode::InvalidArgument,
                  "LSystem: the probabilities of the productions for '" + side + "' must sum to 1, got " +
                      num(total) + " (rules " + list + ")");
    }
    grp.cumulative.back() = 1.0;
  }
  // Trial order per symbol: context-sensitive groups first, then in order.
  for (int pass = 0; pass < 2; ++pass)
    for (std::size_t k = 0; k < g->groups.size(); ++k) {
      const auto& p0 = g->productions[static_cast<std::size_t>(g->groups[k].members[0])];
      const bool ctx = !p0.left.empty() || !p0.right.empty();
      if (ctx) g->has_context = true;
      if (ctx == (pass == 0)) g->by_symbol[static_cast<unsigned char>(p0.pred.symbol)].push_back(static_cast<int>(k));
    }
  word_ = g->axiom;
  grammar_ = std::move(g);
}

const LWord& LSystem::axiom() const noexcept { return grammar_->axiom; }
const LSystemOptions& LSystem::options() const noexcept { return grammar_->options; }

std::vector<LProductionInfo> LSystem::productions() const {
  std::vector<LProductionInfo> out;
  for (const auto& p : grammar_->productions) out.push_back(p.info);
  return out;
}

namespace {

/// Index of the module left of j for context matching, or -1.
std::ptrdiff_t context_left(const LWord& w, const LGrammar& g, const std::vector<std::ptrdiff_t>& match,
                            std::ptrdiff_t j) {
  for (--j; j >= 0; --j) {
    const char c = w.symbol(static_cast<std::size_t>(j));
    if (c == ']') {
      j = match[static_cast<std::size_t>(j)];  // to the '[' (then before it)
      if (j < 0) return -1;
    } else if (c != '[' && !g.ignore[static_cast<unsigned char>(c)]) {
      return j;
    }
  }
  return -1;
}

/// Index of the module right of j for context matching, or -1.
std::ptrdiff_t context_right(const LWord& w, const LGrammar& g, const std::vector<std::ptrdiff_t>& match,
                             std::ptrdiff_t j) {
  const auto n = static_cast<std::ptrdiff_t>(w.size());
  for (++j; j < n; ++j) {
    const char c = w.symbol(static_cast<std::size_t>(j));
    if (c == '[') {
      j = match[static_cast<std::size_t>(j)];  // to the ']' (then after it)
      if (j < 0) return -1;
    } else if (c == ']') {
      return -1;
    } else if (!g.ignore[static_cast<unsigned char>(c)]) {
      return j;
    }
  }
  return -1;
}

}  // namespace

namespace {

[[noreturn]] void throw_too_long(const LGrammar& g, std::uint64_t abs_step, std::size_t had) {
  throw Error(ErrorCode::InvalidArgument,
              "LSystem::derive: step " + std::to_string(abs_step + 1) + " makes a word longer than max_length " +
                  std::to_string(g.options.max_length) + " modules (the word had " + std::to_string(had) +
                  " modules; raise LSystemOptions::max_length or derive fewer steps)");
}

/// Rewrite modules [begin, end) of `cur` (one derivation step) into `out`;
/// sets *applied when a production applied.
/// Thrown by rewrite_range when the modules produced by all chunks of a step
/// exceed max_length (the caller then reports the length error).
struct LengthExceeded {};

/// Rewrite modules [begin, end) of `cur` (one derivation step) into `out`;
/// sets *applied when a production applied. Every module written is counted
/// in `produced` (in batches, and before any error is thrown, so that the
/// caller can tell deterministically whether the step was too long).
void rewrite_range(const LGrammar& g, const LWord& cur, const std::vector<std::ptrdiff_t>& match,
                   std::uint64_t abs_step, std::size_t begin, std::size_t end, LWord& out, bool* applied,
                   std::atomic<std::size_t>& produced) {
  std::vector<double> vars, stack, params;
  std::size_t flushed = 0;
  const auto flush = [&] {
    const std::size_t total = produced.fetch_add(out.size() - flushed) + (out.size() - flushed);
    flushed = out.size();
    return total;
  };
  for (std::size_t i = begin; i < end; ++i) {
    const char c = cur.symbol(i);
    const auto own = cur.params(i);
    const LProduction* chosen = nullptr;
    for (int gi : g.by_symbol[static_cast<unsigned char>(c)]) {
      const LGroup& grp = g.groups[static_cast<std::size_t>(gi)];
      const LProduction& p0 = g.productions[static_cast<std::size_t>(grp.members[0])];
      if (static_cast<int>(own.size()) != p0.pred.arity) continue;
      vars.assign(static_cast<std::size_t>(p0.num_vars), 0.0);
      // Slots: left context params in order, then the predecessor's, then the right context's.
      int left_slots = 0;
      for (const auto& m : p0.left) left_slots += m.arity;
      bool ok = true;
      std::ptrdiff_t j = static_cast<std::ptrdiff_t>(i);
      int slot_end = left_slots;
      for (std::size_t k = p0.left.size(); ok && k-- > 0;) {
        j = context_left(cur, g, match, j);
        const LPattern& m = p0.left[k];
        if (j < 0 || cur.symbol(static_cast<std::size_t>(j)) != m.symbol ||
            static_cast<int>(cur.params(static_cast<std::size_t>(j)).size()) != m.arity) {
          ok = false;
          break;
        }
        const auto ps = cur.params(static_cast<std::size_t>(j));
        slot_end -= m.arity;
        std::copy(ps.begin(), ps.end(), vars.begin() + slot_end);
      }
      if (!ok) continue;
      std::copy(own.begin(), own.end(), vars.begin() + left_slots);
      int slot = left_slots + p0.pred.arity;
      j = static_cast<std::ptrdiff_t>(i);
      for (const LPattern& m : p0.right) {
        j = context_right(cur, g, match, j);
        if (j < 0 || cur.symbol(static_cast<std::size_t>(j)) != m.symbol ||
            static_cast<int>(cur.params(static_cast<std::size_t>(j)).size()) != m.arity) {
          ok = false;
          break;
        }
        const auto ps = cur.params(static_cast<std::size_t>(j));
        std::copy(ps.begin(), ps.end(), vars.begin() + slot);
        slot += m.arity;
      }
      if (!ok) continue;
      if (p0.has_condition) {
        const double cv = p0.condition.eval(vars.data(), stack);
        if (cv == 0.0 || std::isnan(cv)) continue;  // false, or undefined (e.g. sqrt(-1))
      }
      std::size_t pick = 0;
      if (grp.members.size() > 1) {
        const double u = unit_random(g.options.seed, abs_step, i);
        while (pick + 1 < grp.members.size() && u >= grp.cumulative[pick]) ++pick;
      }
      chosen = &g.productions[static_cast<std::size_t>(grp.members[pick])];
      break;
    }
    if (!chosen) {
      out.push_back(c, own);
    } else {
      *applied = true;
      if (chosen->plain) {
        out.append_symbols(chosen->plain_symbols);
      } else {
        for (const auto& m : chosen->successor) {
        params.clear();
        for (const auto& e : m.params) {
          const double v = e.eval(vars.data(), stack);
          if (!std::isfinite(v)) {
            flush();
            throw Error(ErrorCode::InvalidArgument,
                        "LSystem::derive: rule " + std::to_string(chosen->number) + " \"" + chosen->text +
                            "\" gives a non-finite parameter (" + num(v) + ") for '" + m.symbol +
                            "' at module " + std::to_string(i) + " in step " + std::to_string(abs_step + 1));
          }
          params.push_back(v);
        }
        out.push_back(m.symbol, params);
        }
      }
    }
    if (out.size() - flushed >= 4096 && flush() > g.options.max_length) throw LengthExceeded{};
  }
  flush();
}

/// Modules per chunk of a parallel derivation step. Chunks depend only on the
/// word length, so the result (and the first error) is the same for any
/// number of threads.
constexpr std::size_t kChunk = std::size_t(1) << 15;

}  // namespace

LSystem LSystem::derive(int n) const {
  if (n < 0) throw Error(ErrorCode::InvalidArgument, "LSystem::derive: n must be >= 0, got " + std::to_string(n));
  if (n > std::numeric_limits<int>::max() - steps_)
    throw Error(ErrorCode::InvalidArgument, "LSystem::derive: n = " + std::to_string(n) + " overflows the step count " +
                                                std::to_string(steps_));
  const LGrammar& g = *grammar_;
  LWord cur;
  const LWord* now = &word_;  // the current word (word_ until the first step is done)
  std::vector<std::ptrdiff_t> match;
  for (int step = 0; step < n; ++step) {
    const LWord& cw = *now;
    const std::uint64_t abs_step = static_cast<std::uint64_t>(steps_ + step);
    if (g.has_context) {
      match.assign(cw.size(), -1);
      std::vector<std::size_t> open;
      for (std::size_t i = 0; i < cw.size(); ++i) {
        if (cw.symbol(i) == '[') {
          open.push_back(i);
        } else if (cw.symbol(i) == ']' && !open.empty()) {
          match[i] = static_cast<std::ptrdiff_t>(open.back());
          match[open.back()] = static_cast<std::ptrdiff_t>(i);
          open.pop_back();
        }
      }
    }
    LWord next;
    bool applied = false;
    std::atomic<std::size_t> produced{0};
    const std::size_t chunks = (cw.size() + kChunk - 1) / kChunk;
    if (chunks <= 1) {
      next.reserve(std::min(cw.size() * 2, g.options.max_length + 1), cw.num_params() * 2);
      std::exception_ptr error;
      try {
        rewrite_range(g, cw, match, abs_step, 0, cw.size(), next, &applied, produced);
      } catch (const LengthExceeded&) {
      } catch (...) {
        error = std::current_exception();
      }
      if (produced > g.options.max_length) throw_too_long(g, abs_step, cw.size());
      if (error) std::rethrow_exception(error);
    } else {
      // Chunks rewritten in parallel and joined in order. A step whose output
      // exceeds max_length reports that (all chunks stop early once the
      // shared count passes it); otherwise the earliest chunk's error wins.
      std::vector<LWord> parts(chunks);
      std::vector<std::exception_ptr> errors(chunks);
      std::vector<char> part_applied(chunks, 0);
      tbb::parallel_for(std::size_t(0), chunks, [&](std::size_t c) {
        if (produced.load(std::memory_order_relaxed) > g.options.max_length) return;
        try {
          bool a = false;
          rewrite_range(g, cw, match, abs_step, c * kChunk, std::min(cw.size(), (c + 1) * kChunk), parts[c], &a,
                        produced);
          part_applied[c] = a;
        } catch (const LengthExceeded&) {
        } catch (...) {
          errors[c] = std::current_exception();
        }
      });
      if (produced > g.options.max_length) throw_too_long(g, abs_step, cw.size());
      std::size_t total_params = 0;
      for (std::size_t c = 0; c < chunks; ++c) {
        if (errors[c]) std::rethrow_exception(errors[c]);
        total_params += parts[c].num_params();
        applied = applied || part_applied[c];
      }
      next.reserve(produced, total_params);
      for (auto& part : parts) {
        next.append(part);
        part = LWord();
      }
    }
    // No production applied: every later step gives the same word (matching
    // depends only on the word), so stop early.
    if (!applied) break;
    cur = std::move(next);
    now = &cur;
  }
  return LSystem(grammar_, now == &word_ ? word_ : std::move(cur), steps_ + n);
}

}  // namespace geom
