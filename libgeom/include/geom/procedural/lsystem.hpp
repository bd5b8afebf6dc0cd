#pragma once
/// @file
/// L-systems (Lindenmayer systems, after Prusinkiewicz & Lindenmayer, "The
/// Algorithmic Beauty of Plants", ABOP): words of modules, productions that
/// are stochastic, context-sensitive and parametric with conditions, parallel
/// derivation, a 3-D turtle interpretation into branch segments, and geometry
/// from the segments (swept tubes as a Mesh, a blobby Solid). The rule syntax
/// is documented in docs/procedural-lsystem.md.

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <geom/core/types.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/mesh/mesh.hpp>

namespace geom {

namespace detail {
struct LGrammar;
}  // namespace detail

/// One module of a word: a symbol (a printable, non-space ASCII character
/// other than the reserved `(` `)` `,` `<` `>` `:`) and its actual parameters.
struct LModule {
  char symbol = 0;
  std::vector<double> params;
  friend bool operator==(const LModule&, const LModule&) = default;
};

/// A word: a sequence of modules in flat storage (symbols, parameter
/// offsets, parameters), so that a word of ten million modules costs about
/// 5 bytes per module plus 8 per parameter.
class LWord {
 public:
  LWord() = default;
  /// Parse a word of modules whose parameters are constant expressions,
  /// e.g. "F(1.5,2)+(90/4)F". Spaces are ignored.
  /// @throws Error(InvalidArgument) naming the problem and the column.
  static LWord parse(std::string_view text);

  [[nodiscard]] std::size_t size() const noexcept { return symbols_.size(); }
  [[nodiscard]] bool empty() const noexcept { return symbols_.empty(); }
  [[nodiscard]] char symbol(std::size_t i) const noexcept { return symbols_[i]; }
  [[nodiscard]] std::span<const double> params(std::size_t i) const noexcept {
    return {params_.data() + offsets_[i], params_.data() + offsets_[i + 1]};
  }
  /// The symbols alone, "F+F" for "F(1)+(90)F(1)".
  [[nodiscard]] const std::string& symbols() const noexcept { return symbols_; }
  /// Total number of parameters of all modules.
  [[nodiscard]] std::size_t num_params() const noexcept { return params_.size(); }

  /// Append a module.
  void push_back(char symbol, std::span<const double> params = {});
  /// Append the modules of another word.
  void append(const LWord& other);
  /// Append modules without parameters, one per character of `symbols`.
  void append_symbols(std::string_view symbols);
  void reserve(std::size_t modules, std::size_t params);

  /// The word as text, parameters in shortest round-trip form: "F(1.5)+F".
  [[nodiscard]] std::string str() const;
  /// The modules as separate values.
  [[nodiscard]] std::vector<LModule> modules() const;

  friend bool operator==(const LWord&, const LWord&) = default;

 private:
  std::string symbols_;
  std::vector<std::uint32_t> offsets_{0};  // size() + 1 entries
  std::vector<double> params_;
};

/// A production as text with an optional explicit probability, which then
/// must not also be written in the text (see LSystem for the syntax).
struct LRule {
  LRule(std::string rule_text) : text(std::move(rule_text)) {}  // NOLINT: implicit by design
  LRule(const char* rule_text) : text(rule_text) {}              // NOLINT
  LRule(std::string rule_text, double p) : text(std::move(rule_text)), probability(p) {}
  std::string text;
  std::optional<double> probability;
};

/// Options of an LSystem.
struct LSystemOptions {
  /// Seed of the stochastic productions. The choice at module i of step k
  /// depends only on (seed, k, i) (a SplitMix64 hash), so results are the
  /// same on every platform and for any evaluation order.
  std::uint64_t seed = 0;
  /// Symbols skipped when matching contexts (e.g. "+-F"); brackets may not
  /// be in it.
  std::string ignore;
  /// Named constants usable in every expression (axiom, conditions,
  /// successors), e.g. {"R", 1.456}. Names are identifiers.
  std::map<std::string, double, std::less<>> constants;
  /// A derivation producing a longer word (in modules) throws instead of
  /// exhausting memory.
  std::size_t max_length = 10'000'000;
};

/// A production as parsed (for inspection; LSystem applies them).
struct LProductionInfo {
  char predecessor = 0;
  std::string left_context, right_context;  ///< symbols only, "" if none
  std::string condition;                    ///< text of the condition, "" if none
  std::string successor;                    ///< text of the successor
  double probability = 1.0;
};

/// A parametric, stochastic, context-sensitive L-system. Immutable: derive()
/// returns a new system sharing the grammar.
///
/// Rule syntax (spaces are ignored, except inside the arrow `->`):
///
///     [left <] predecessor [> right] [: condition] -> successor
///     [left <] predecessor [> right] [: condition] ->(probability) successor
///
/// - a module is a symbol optionally followed by a parameter list: in a
///   predecessor or context, formal parameter names `A(x,y)`; in a successor,
///   expressions `F(t-1)`; the symbols `<`, `>`, `:`, `(`, `)` and `,` are
///   reserved; an empty successor erases the module;
/// - a production applies to a module with the same symbol and the same
///   number of parameters whose contexts match and whose condition is
///   non-zero (and not NaN); context-sensitive productions are tried before
///   context-free ones, and otherwise in the order given; a module no
///   production applies to is copied;
/// - contexts skip the symbols of `ignore`; the left context skips whole
///   bracketed branches `[...]` to the left and steps out of the branch it is
///   in, the right context skips branches and fails at the end of its branch
///   (ABOP §1.8); contexts may not contain brackets;
/// - productions with the same predecessor, contexts and condition form a
///   stochastic group whose probabilities (default 1) must sum to 1;
/// - expressions: numbers, parameter and constant names, `pi`, + - * / ^
///   (power, right associative), unary - and !, < <= > >= == !=, && ||,
///   parentheses and the functions sin cos tan asin acos atan atan2 sqrt abs
///   exp log floor ceil min max pow (radians). Comparisons give 1 or 0.
class LSystem {
 public:
  /// @param axiom a word whose parameters are constant expressions.
  /// @throws Error(InvalidArgument) for a rule or axiom that does not parse
  /// (naming the rule, its text and the column), an unknown name, a bad
  /// probability or a stochastic group whose probabilities do not sum to 1.
  LSystem(std::string_view axiom, const std::vector<LRule>& rules,
          const LSystemOptions& options = {});

  /// The system after n more derivation steps (n >= 0). Cost O(length of
  /// the words) per step, run in parallel chunks of the word (TBB) with a
  /// result independent of the number of threads; a step in which no
  /// production applies ends the derivation early (a fixed point).
  /// @throws Error(InvalidArgument) if a word would exceed
  /// options.max_length modules or a parameter becomes non-finite.
  [[nodiscard]] LSystem derive(int n = 1) const;

  [[nodiscard]] const LWord& word() const noexcept { return word_; }
  /// Derivation steps applied since the axiom.
  [[nodiscard]] int steps() const noexcept { return steps_; }
  [[nodiscard]] const LWord& axiom() const noexcept;
  [[nodiscard]] const LSystemOptions& options() const noexcept;
  [[nodiscard]] std::vector<LProductionInfo> productions() const;

 private:
  LSystem(std::shared_ptr<const detail::LGrammar> g, LWord w, int steps)
      : grammar_(std::move(g)), word_(std::move(w)), steps_(steps) {}
  std::shared_ptr<const detail::LGrammar> grammar_;
  LWord word_;
  int steps_ = 0;
};

// --- turtle ----------------------------------------------------------------

/// Settings of the 3-D turtle. The turtle's frame is heading H, left L and up
/// U with H × L = U; by default H = +z (plants grow up), U = −y and L = −x,
/// so that 2-D drawings lie in the xz plane as seen from −y.
struct TurtleSettings {
  double angle = 90.0;        ///< turn angle of + - & ^ \ / without a parameter (degrees)
  double step = 1.0;          ///< length of F and f without a parameter
  double width = 0.1;         ///< initial width (diameter) of the segments, >= 0
  double width_factor = 0.7;  ///< `!` without a parameter multiplies the width by this (> 0)
  /// A segment's end radius becomes the start radius of the segment that
  /// continues it in the same branch (so `!` tapers the tubes); otherwise
  /// both ends have the width the segment was drawn with.
  bool taper = true;
  vec3 position{0.0};
  vec3 heading{0.0, 0.0, 1.0};
  vec3 up{0.0, -1.0, 0.0};  ///< made orthogonal to heading; must not be parallel to it
  /// Tropism (ABOP §2.2): after every drawn segment the heading bends
  /// towards `tropism` by the angle elasticity · |H × T| (radians) about
  /// H × T, e.g. gravity (0, 0, −1) with elasticity 0.2. Off when either is 0.
  vec3 tropism{0.0};
  double elasticity = 0.0;
  std::string draw = "F";   ///< symbols that move forward drawing a segment
  std::string move = "f";   ///< symbols that move forward without drawing
};

/// A drawn segment from a to b. `depth` is the branch nesting (number of
/// open `[`); `parent` is the index of the segment whose end this one starts
/// from (−1 at the root or after a move without drawing): the previous
/// segment of the same branch when depth equals the parent's depth, the
/// segment a branch grows from otherwise.
struct TurtleSegment {
  vec3 a{0.0}, b{0.0};
  double radius_a = 0.0, radius_b = 0.0;
  int depth = 0;
  std::int64_t parent = -1;
};

/// Interpret a word with the turtle (ABOP ch. 1):
///
/// | symbol | action (δ = angle, parameter replaces the default) |
/// |---|---|
/// | F (draw) | move forward by step (or the first parameter) drawing a segment |
/// | f (move) | move forward without drawing |
/// | + − | turn left / right by δ about U |
/// | & ^ | pitch down / up by δ about L |
/// | \ / | roll left / right by δ about H |
/// | \| | turn around (180° about U) |
/// | $ | roll so that L is horizontal |
/// | [ ] | push / pop the state (position, frame, width) |
/// | ! | multiply the width by width_factor, or set it to the parameter |
/// | { } | start / end a polygon (a leaf) |
/// | . | record the position as a vertex of the open polygon |
///
/// Between `{` and `}` (ABOP §1.7) the turtle's position at the `{` and after
/// every move (draw or move symbols, which then draw no segment) are the
/// polygon's vertices, as is the position at each `.`; repeated positions
/// are recorded once, and a polygon with fewer than 3 vertices is dropped.
/// Polygons nest (a `{` inside another starts a new one).
/// Other symbols do nothing. O(word length).
/// @throws Error(InvalidArgument) for bad settings, a `]` without its `[`,
/// a `}` without its `{`, a negative width or a non-finite parameter (naming
/// the module index).
[[nodiscard]] std::vector<TurtleSegment> interpret(const LWord& word,
                                                   const TurtleSettings& settings = {});

/// The segments and the polygons (vertex lists) of an interpretation.
struct TurtleResult {
  std::vector<TurtleSegment> segments;
  std::vector<std::vector<vec3>> polygons;
};
/// interpret() that also returns the polygons drawn with `{ . }`.
[[nodiscard]] TurtleResult interpret_all(const LWord& word, const TurtleSettings& settings = {});

// --- geometry --------------------------------------------------------------

/// Settings of tubes().
struct TubeSettings {
  int sides = 8;  ///< vertices per ring (>= 3)
  /// Consecutive segments of a branch are swept as one tube with mitred
  /// joints when they turn by at most this angle (degrees) and the mitre is
  /// shorter than half of both segments; otherwise a new tube starts.
  double max_joint_angle = 75.0;
};

/// Swept tubes along the segments: every branch chain (a segment and its
/// same-depth continuations) is one closed, outward-oriented, 2-manifold
/// tube with flat caps, rings in the bisector planes at the joints.
/// Tubes of different chains overlap at the branch points (they are separate
/// components); use branch_solid() for a single manifold. Segments of zero
/// length or zero radius are skipped. O(segments · sides).
/// @throws Error(InvalidArgument) if sides < 3 or the angle is not in (0, 180).
[[nodiscard]] Mesh tubes(std::span<const TurtleSegment> segments, const TubeSettings& settings = {});

/// Leaves: each polygon becomes a thin closed slab of the given thickness
/// (> 0) centred on its plane (the Newell normal): top and bottom fans from
/// the vertex centroid, exact for convex and star-shaped polygons, and side
/// quads. Every slab is closed and outward-oriented; polygons with zero area
/// are skipped. O(total vertices).
/// @throws Error(InvalidArgument) if thickness <= 0 or a vertex is not finite.
[[nodiscard]] Mesh leaves(std::span<const std::vector<vec3>> polygons, double thickness);

/// Settings of branch_solid().
struct BranchSolidSettings {
  /// Radii below this are raised to it, so thin twigs stay resolvable by a
  /// tessellation lattice (0: keep them).
  double min_radius = 0.0;
};

/// A blobby solid whose skeleton is the segments: each branch chain has the
/// Wyvill density F(min over its segments of dᵢ/Rᵢ) with Rᵢ = 2 rᵢ (rᵢ the
/// segment's mean radius), the chains' densities add, and the solid is where
/// the sum exceeds 1/2. Since F = 1/2 exactly at d = R/2, a lone chain has
/// exactly the segments' radii; branches blend smoothly into their parents,
/// so a connected plant is one closed manifold after tessellation. The sum
/// runs through a bounding-volume tree of select() nodes so that interval
/// pruning drops far-away branches (meshing cost grows with the surface,
/// not with surface × branches).
/// @throws Error(InvalidArgument) if there is no segment with positive
/// length and radius, or min_radius < 0.
[[nodiscard]] Solid branch_solid(std::span<const TurtleSegment> segments,
                                 const BranchSolidSettings& settings = {});

}  // namespace geom
