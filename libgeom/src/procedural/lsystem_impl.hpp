#pragma once
// Private parts of the L-system: the compiled expression programs, the
// parsed productions and the grammar shared by the LSystem values.
#include <cstdint>
#include <string>
#include <vector>

#include <geom/procedural/lsystem.hpp>

namespace geom::detail {

/// A compiled expression: postfix code over a value stack; variables are
/// slots of the production's formal parameters.
struct LProgram {
  enum class Op : std::uint8_t {
    Num, Var, Neg, Not, Add, Sub, Mul, Div, Pow,
    Lt, Le, Gt, Ge, Eq, Ne, And, Or, Fn1, Fn2
  };
  struct Instr {
    Op op;
    std::uint8_t fn = 0;  // function id for Fn1/Fn2
    std::uint32_t slot = 0;
    double value = 0.0;
  };
  std::vector<Instr> code;
  int max_stack = 0;
  /// Evaluate with the formal parameters `vars`; `stack` is scratch space.
  [[nodiscard]] double eval(const double* vars, std::vector<double>& stack) const;
};

/// A symbol and its number of formal parameters (predecessor, contexts).
struct LPattern {
  char symbol = 0;
  int arity = 0;
};

struct LSuccessorModule {
  char symbol = 0;
  std::vector<LProgram> params;
};

struct LProduction {
  int number = 0;  // 1-based position in the rule list
  std::string text;
  LPattern pred;
  std::vector<LPattern> left, right;
  int num_vars = 0;  // slots: left contexts' params, predecessor's, right contexts'
  bool has_condition = false;
  LProgram condition;
  std::vector<LSuccessorModule> successor;
  /// The successor's symbols when none of its modules has parameters (then
  /// it is appended in bulk), else empty with plain = false.
  bool plain = false;
  std::string plain_symbols;
  double probability = 1.0;
  LProductionInfo info;
};

/// Productions with the same left side; one of them is chosen at random
/// (cumulative probabilities) when the left side matches.
struct LGroup {
  std::vector<int> members;  // indices into productions
  std::vector<double> cumulative;
};

struct LGrammar {
  LSystemOptions options;
  LWord axiom;
  std::vector<LProduction> productions;
  std::vector<LGroup> groups;
  std::vector<std::vector<int>> by_symbol = std::vector<std::vector<int>>(256);  // group indices in trial order
  bool has_context = false;
  bool ignore[256] = {};
};

}  // namespace geom::detail
