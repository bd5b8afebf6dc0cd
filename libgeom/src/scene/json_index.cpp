// Position index of a JSON text: a second, minimal pass over text that
// nlohmann::json already accepted, recording where every value starts so
// that errors can name line and column.
#include <fmt/format.h>

#include <geom/core/error.hpp>

#include "scene_impl.hpp"

namespace geom::detail {

TextPosition position_of(std::string_view text, std::size_t offset) {
  TextPosition p;
  const std::size_t end = std::min(offset, text.size());
  for (std::size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++p.line;
      p.column = 1;
    } else if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) {
      ++p.column;  // count UTF-8 code points, not continuation bytes
    }
  }
  return p;
}

std::string pointer_token(std::string_view key) {
  std::string out;
  for (const char c : key) {
    if (c == '~')
      out += "~0";
    else if (c == '/')
      out += "~1";
    else
      out += c;
  }
  return out;
}

JsonIndex::JsonIndex(std::string_view text, const std::string& source) : text_(text), source_(source) {
  skip_ws();
  value("", 0);
}

void JsonIndex::skip_ws() {
  while (i_ < text_.size()) {
    const char c = text_[i_];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r')
      ++i_;
    else
      break;
  }
}

std::size_t JsonIndex::string_end(std::size_t at) const {
  std::size_t j = at + 1;
  while (j < text_.size() && text_[j] != '"') j += text_[j] == '\\' ? 2 : 1;
  return std::min(j + 1, text_.size());
}

std::string JsonIndex::decode_key(std::size_t begin, std::size_t end) const {
  // The key between the quotes, decoded by nlohmann (escapes, \u sequences).
  try {
    return nlohmann::json::parse(text_.substr(begin, end - begin)).get<std::string>();
  } catch (const std::exception&) {
    return std::string(text_.substr(begin + 1, end - begin - 2));
  }
}

void JsonIndex::value(const std::string& pointer, int depth) {
  if (depth > kMaxJsonDepth) {
    const TextPosition p = position_of(text_, i_);
    throw Error(ErrorCode::InvalidArgument,
                fmt::format("{}:{}:{}: {}: nesting deeper than {} levels", source_, p.line, p.column,
                            pointer.empty() ? "/" : pointer, kMaxJsonDepth));
  }
  values_.emplace(pointer, i_);
  if (i_ >= text_.size()) return;
  const char c = text_[i_];
  if (c == '{') {
    ++i_;
    skip_ws();
    if (i_ < text_.size() && text_[i_] == '}') {
      ++i_;
      return;
    }
    while (i_ < text_.size()) {
      skip_ws();
      const std::size_t key_begin = i_;
      const std::size_t key_end = string_end(i_);
      const std::string child = pointer + "/" + pointer_token(decode_key(key_begin, key_end));
      if (keys_.count(child)) {
        const TextPosition p = position_of(text_, key_begin);
        throw Error(ErrorCode::InvalidArgument,
                    fmt::format("{}:{}:{}: {}: duplicate key", source_, p.line, p.column, child));
      }
      keys_.emplace(child, key_begin);
      i_ = key_end;
      skip_ws();
      if (i_ < text_.size() && text_[i_] == ':') ++i_;
      skip_ws();
      value(child, depth + 1);
      skip_ws();
      if (i_ < text_.size() && text_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < text_.size() && text_[i_] == '}') ++i_;
      return;
    }
    return;
  }
  if (c == '[') {
    ++i_;
    skip_ws();
    if (i_ < text_.size() && text_[i_] == ']') {
      ++i_;
      return;
    }
    for (std::size_t k = 0; i_ < text_.size(); ++k) {
      skip_ws();
      value(pointer + "/" + std::to_string(k), depth + 1);
      skip_ws();
      if (i_ < text_.size() && text_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < text_.size() && text_[i_] == ']') ++i_;
      return;
    }
    return;
  }
  if (c == '"') {
    i_ = string_end(i_);
    return;
  }
  // number, true, false, null
  while (i_ < text_.size()) {
    const char d = text_[i_];
    if (d == ',' || d == ']' || d == '}' || d == ' ' || d == '\t' || d == '\n' || d == '\r') break;
    ++i_;
  }
}

std::size_t JsonIndex::value_offset(const std::string& pointer) const {
  std::string p = pointer;
  for (;;) {
    const auto it = values_.find(p);
    if (it != values_.end()) return it->second;
    const auto slash = p.find_last_of('/');
    if (slash == std::string::npos || p.empty()) return 0;
    p = p.substr(0, slash);
  }
}

std::size_t JsonIndex::key_offset(const std::string& pointer) const {
  const auto it = keys_.find(pointer);
  return it != keys_.end() ? it->second : value_offset(pointer);
}

}  // namespace geom::detail
