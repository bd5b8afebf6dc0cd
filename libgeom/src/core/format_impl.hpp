#pragma once
// Numbers in messages.

#include <charconv>
#include <string>

namespace geom::detail {

/// The shortest text that reads back as v: 0.1, not 0.100000 (std::to_string)
/// or 0.10000000000000001 (%.17g); 1e-09, inf, nan.
inline std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace geom::detail
