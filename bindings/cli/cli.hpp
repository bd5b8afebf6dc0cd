#pragma once
// Shared pieces of the geom tool: the context every subcommand gets, exit
// codes, and output helpers (progress bar, summary, JSON report).

#include <cmath>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace cli {

/// Exit statuses of the geom tool.
/// kInterrupted (128 + SIGINT, the shell convention) after Ctrl-C.
enum Exit : int { kOk = 0, kFailure = 1, kUsage = 2, kDefects = 3, kInterrupted = 130 };

/// Options common to all subcommands and the action chosen.
struct Context {
  bool quiet = false;   ///< no progress bar, no summary line
  bool json = false;    ///< machine-readable report on stdout
  /// The selected subcommand's action, returning an exit status.
  std::function<int()> action;
};

/// Rejects a number that is not finite ("nan", "inf"): CLI11's range and
/// sign checks let NaN through (every comparison with it is false).
inline const CLI::Validator kFinite(
    [](std::string& text) -> std::string {
      char* end = nullptr;
      const double d = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || !std::isfinite(d)) return "'" + text + "' is not a finite number";
      return {};
    },
    "FINITE");

/// An unsigned 64-bit integer written in decimal digits: CLI11 would turn
/// -1 or 2^64 into 2^64 - 1 without a word, so that three seeds gave one terrain.
inline const CLI::Validator kSeed(
    [](std::string& text) -> std::string {
      const bool digits = !text.empty() && text.size() <= 20 && text.find_first_not_of("0123456789") == std::string::npos;
      if (!digits || (text.size() == 20 && text > "18446744073709551615"))
        return "must be an integer in [0, 2^64 - 1], got '" + text + "'";
      return {};
    },
    "SEED");

/// A validator of finite numbers for which `ok` holds, saying "must be
/// <what>, got '<text>'" otherwise (CLI11's PositiveNumber prints its range,
/// 0 to 1.8e308, in full).
inline CLI::Validator number_where(bool (*ok)(double), const std::string& what, const std::string& name) {
  return CLI::Validator(
      [ok, what](std::string& text) -> std::string {
        char* end = nullptr;
        const double d = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0' || !std::isfinite(d) || !ok(d))
          return "must be " + what + ", got '" + text + "'";
        return {};
      },
      name);
}
/// A finite number > 0.
inline const CLI::Validator kPositive = number_where([](double d) { return d > 0.0; }, "a positive number", "POSITIVE");
/// A finite number >= 0.
inline const CLI::Validator kNonNegative =
    number_where([](double d) { return d >= 0.0; }, "a number >= 0", "NONNEGATIVE");

}  // namespace cli
