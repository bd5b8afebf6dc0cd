#pragma once
/// @file
/// The one exception type of libgeom and its error codes.

#include <stdexcept>
#include <string>
#include <string_view>

namespace geom {

/// What kind of failure an Error reports. Front ends map these: Python raises
/// ValueError for InvalidArgument, DomainError and InvalidTopology, OSError
/// for Io, and libgeom.GeomError otherwise; the CLI exits with status 1.
enum class ErrorCode {
  InvalidArgument,  ///< a parameter violates a documented condition
  DomainError,      ///< a parameter lies outside the domain (e.g. t outside [a, b])
  InvalidTopology,  ///< mesh or cage connectivity is not what the operation needs
  Io,               ///< a file could not be read or written, or is malformed
  Unsupported,      ///< valid input that this build or operation does not handle
  Cancelled,        ///< a CancelToken or progress callback stopped the operation
  Internal,         ///< a broken internal invariant (a bug in libgeom)
};

/// Name of a code, e.g. "InvalidArgument".
[[nodiscard]] std::string_view to_string(ErrorCode code) noexcept;

/// Thrown for invalid input and failed operations. The message names the
/// type or function, the violated condition and the offending values.
class Error : public std::runtime_error {
 public:
  Error(ErrorCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  [[nodiscard]] ErrorCode code() const noexcept { return code_; }

 private:
  ErrorCode code_;
};

namespace detail {
[[noreturn]] void assertion_failed(const char* condition, const char* file,
                                   int line, std::string_view message);
}  // namespace detail

}  // namespace geom

/// Internal invariant check (never for user input): throws Error(Internal)
/// naming the condition, file and line. Active in every build type.
#define LIBGEOM_ASSERT(condition, message)                                    \
  do {                                                                        \
    if (!(condition))                                                         \
      ::geom::detail::assertion_failed(#condition, __FILE__, __LINE__,        \
                                       (message));                            \
  } while (false)
