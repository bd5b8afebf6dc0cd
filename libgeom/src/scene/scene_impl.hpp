#pragma once
// Private pieces of the scene module: the expression parser's error, the
// JSON position index (JSON pointer -> line:column) and the scene document.
#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include <geom/implicit/expr.hpp>
#include <geom/scene/scene.hpp>

namespace geom {
namespace detail {

/// Thrown by parse_expression_at: 1-based column within the expression text.
struct ExpressionError {
  ExpressionError(std::size_t c, std::string m) : column(c), message(std::move(m)) {}
  std::size_t column;
  std::string message;
};
[[nodiscard]] Expr parse_expression_at(std::string_view text);

/// Line and column (1-based) of a byte offset.
struct TextPosition {
  std::size_t line = 1, column = 1;
};
[[nodiscard]] TextPosition position_of(std::string_view text, std::size_t offset);

/// Offsets of every value (and of every object member's key) of a JSON
/// text, by JSON pointer. Built by a scan of text nlohmann already accepted;
/// it rejects duplicate keys and nesting deeper than kMaxJsonDepth.
class JsonIndex {
 public:
  static constexpr int kMaxJsonDepth = 256;
  /// @throws Error(InvalidArgument) "source:line:col: /ptr: duplicate key ..." or too deep.
  JsonIndex(std::string_view text, const std::string& source);
  /// Offset of the value at `pointer`, or of its nearest indexed ancestor.
  [[nodiscard]] std::size_t value_offset(const std::string& pointer) const;
  /// Offset of the key of the member at `pointer` (the value's if not a member).
  [[nodiscard]] std::size_t key_offset(const std::string& pointer) const;

 private:
  void value(const std::string& pointer, int depth);
  void skip_ws();
  std::size_t string_end(std::size_t at) const;  // offset after the closing quote
  std::string decode_key(std::size_t begin, std::size_t end) const;

  std::string_view text_;
  const std::string& source_;
  std::size_t i_ = 0;
  std::map<std::string, std::size_t> values_, keys_;
};

/// JSON pointer escaping of one reference token (~ -> ~0, / -> ~1).
[[nodiscard]] std::string pointer_token(std::string_view key);

/// Limits of a "dag" node that the loader enforces (and Scene::add, so that
/// a saved scene loads again): distinct nodes, and the longest operand chain.
inline constexpr std::size_t kMaxExprNodes = 500000;
inline constexpr std::size_t kMaxDagDepth = 4000;

/// Expr DAG <-> the scene's "dag" node ({"nodes": [[op, operands..., constant?]...]}).
/// `depth`, when given, receives the longest chain of operands (x: 1).
[[nodiscard]] nlohmann::json expr_to_dag(const Expr& e, std::size_t* depth = nullptr);

}  // namespace detail

namespace detail {
/// Parse and check a scene document into `out` (see scene.hpp for the errors).
void load_scene(std::string_view text, const std::string& source, const std::string& base_dir, Scene::Impl& out);
}  // namespace detail

struct Scene::Impl {
  nlohmann::json document;     // cage paths stored absolute
  std::vector<std::string> cage_pointers;  // JSON pointers of cage path strings
  std::vector<std::string> cage_paths;     // their absolute paths
  std::vector<SceneObject> objects;
  std::string units = "mm";
};

}  // namespace geom
