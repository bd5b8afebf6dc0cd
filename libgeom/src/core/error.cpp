#include <geom/core/error.hpp>

#include <string>

namespace geom {

std::string_view to_string(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::InvalidArgument: return "InvalidArgument";
    case ErrorCode::DomainError: return "DomainError";
    case ErrorCode::InvalidTopology: return "InvalidTopology";
    case ErrorCode::Io: return "Io";
    case ErrorCode::Unsupported: return "Unsupported";
    case ErrorCode::Cancelled: return "Cancelled";
    case ErrorCode::Internal: return "Internal";
  }
  return "Unknown";
}

namespace detail {
void assertion_failed(const char* condition, const char* file, int line,
                      std::string_view message) {
  throw Error(ErrorCode::Internal,
              std::string("internal error: ") + std::string(message) + " (" +
                  condition + " failed at " + file + ":" + std::to_string(line) +
                  ")");
}
}  // namespace detail

}  // namespace geom
