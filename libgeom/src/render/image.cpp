#include <geom/render/image.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <string>

#include <geom/core/error.hpp>

#include "core/atomic_file_impl.hpp"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#define STBI_WRITE_NO_STDIO
#include <stb/stb_image_write.h>

namespace geom {

namespace {

constexpr long long kMaxPixels = 1LL << 28;

void check_dims(const char* who, int width, int height, int channels, int min_ch,
                int max_ch) {
  if (width < 1 || height < 1 || static_cast<long long>(width) * height > kMaxPixels)
    throw Error(ErrorCode::InvalidArgument,
                std::string(who) + ": size must be at least 1x1 and at most 2^28 pixels (got " +
                    std::to_string(width) + "x" + std::to_string(height) + ")");
  if (channels < min_ch || channels > max_ch)
    throw Error(ErrorCode::InvalidArgument,
                std::string(who) + ": channels must be in [" + std::to_string(min_ch) + ", " +
                    std::to_string(max_ch) + "] (got " + std::to_string(channels) + ")");
}

void check_size(const char* who, std::size_t got, int width, int height, int channels) {
  const std::size_t want = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) *
                           static_cast<std::size_t>(channels);
  if (got != want)
    throw Error(ErrorCode::InvalidArgument,
                std::string(who) + ": expected width*height*channels = " +
                    std::to_string(want) + " bytes for " + std::to_string(width) + "x" +
                    std::to_string(height) + "x" + std::to_string(channels) + ", got " +
                    std::to_string(got));
}

// 8-bit sRGB decode table and a fine encode table (4096 entries, linear
// interpolation would be overkill: nearest entry is within 0.5/255).
const std::array<float, 256>& decode_table() {
  static const std::array<float, 256> t = [] {
    std::array<float, 256> a{};
    for (int i = 0; i < 256; ++i) a[static_cast<std::size_t>(i)] = static_cast<float>(srgb_decode(i / 255.0));
    return a;
  }();
  return t;
}

std::uint8_t quantize(double v) {
  const double c = std::clamp(v, 0.0, 1.0);
  return static_cast<std::uint8_t>(std::lround(c * 255.0));
}

}  // namespace

double srgb_encode(double x) noexcept {
  if (!(x > 0.0)) return 0.0;
  if (x >= 1.0) return 1.0;
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}

double srgb_decode(double x) noexcept {
  if (!(x > 0.0)) return 0.0;
  if (x >= 1.0) return 1.0;
  return x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4);
}

Image::Image(int width, int height, int channels, const vec4& fill)
    : width_(width), height_(height), channels_(channels) {
  check_dims("Image", width, height, channels, 3, 4);
  data_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) *
               static_cast<std::size_t>(channels));
  for (std::size_t i = 0; i < data_.size(); i += static_cast<std::size_t>(channels))
    for (int c = 0; c < channels; ++c) data_[i + static_cast<std::size_t>(c)] = static_cast<float>(fill[c]);
}

vec4 Image::at(int x, int y) const {
  if (x < 0 || y < 0 || x >= width_ || y >= height_)
    throw Error(ErrorCode::DomainError,
                "Image::at: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                    ") outside the " + std::to_string(width_) + "x" + std::to_string(height_) +
                    " image");
  const float* p = data_.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                                   static_cast<std::size_t>(x)) * static_cast<std::size_t>(channels_);
  return {p[0], p[1], p[2], channels_ == 4 ? p[3] : 1.0f};
}

void Image::set(int x, int y, const vec4& rgba) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_)
    throw Error(ErrorCode::DomainError,
                "Image::set: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                    ") outside the " + std::to_string(width_) + "x" + std::to_string(height_) +
                    " image");
  float* p = data_.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                             static_cast<std::size_t>(x)) * static_cast<std::size_t>(channels_);
  for (int c = 0; c < channels_; ++c) p[c] = static_cast<float>(rgba[c]);
}

Image Image::with_channels(int channels) const {
  if (channels != 3 && channels != 4)
    throw Error(ErrorCode::InvalidArgument,
                "Image::with_channels: channels must be 3 or 4 (got " + std::to_string(channels) + ")");
  if (channels == channels_) return *this;
  if (empty()) {
    Image r;
    r.channels_ = channels;
    return r;
  }
  Image r(width_, height_, channels, vec4(0, 0, 0, 1));
  const std::size_t n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
      r.data_[i * static_cast<std::size_t>(channels) + static_cast<std::size_t>(c)] =
          data_[i * static_cast<std::size_t>(channels_) + static_cast<std::size_t>(c)];
  return r;
}

std::vector<std::uint8_t> Image::to_bytes(ColorEncoding encoding) const {
  std::vector<std::uint8_t> out(data_.size());
  const std::size_t ch = static_cast<std::size_t>(channels_);
  for (std::size_t i = 0; i < data_.size(); ++i) {
    const double v = data_[i];
    const bool alpha = ch == 4 && i % ch == 3;
    out[i] = quantize(alpha || encoding == ColorEncoding::Linear ? v : srgb_encode(v));
  }
  return out;
}

Image Image::from_bytes(std::span<const std::uint8_t> bytes, int width, int height,
                        int channels, ColorEncoding encoding) {
  check_dims("Image::from_bytes", width, height, channels, 3, 4);
  check_size("Image::from_bytes", bytes.size(), width, height, channels);
  Image r(width, height, channels);
  const auto& table = decode_table();
  const std::size_t ch = static_cast<std::size_t>(channels);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const bool alpha = ch == 4 && i % ch == 3;
    r.data_[i] = alpha || encoding == ColorEncoding::Linear ? static_cast<float>(bytes[i] / 255.0)
                                                            : table[bytes[i]];
  }
  return r;
}

void write_png(std::span<const std::uint8_t> bytes, int width, int height, int channels,
               const std::string& path) {
  check_dims("write_png", width, height, channels, 1, 4);
  check_size("write_png", bytes.size(), width, height, channels);
  std::vector<std::uint8_t> encoded;
  auto sink = [](void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<std::uint8_t>*>(ctx);
    const auto* p = static_cast<const std::uint8_t*>(data);
    v->insert(v->end(), p, p + size);
  };
  const int ok = stbi_write_png_to_func(sink, &encoded, width, height, channels, bytes.data(),
                                        width * channels);
  if (!ok)
    throw Error(ErrorCode::Io, "write_png: cannot encode '" + path + "' (PNG encoder failed)");
  detail::write_file_atomic(path, encoded, "write_png");
}

void write_png(const Image& image, const std::string& path) {
  if (image.empty())
    throw Error(ErrorCode::InvalidArgument, "write_png: image must not be empty (got 0x0)");
  const auto bytes = image.to_bytes(ColorEncoding::Srgb);
  write_png(bytes, image.width(), image.height(), image.channels(), path);
}

void write_ppm(std::span<const std::uint8_t> rgb, int width, int height,
               const std::string& path) {
  check_dims("write_ppm", width, height, 3, 3, 3);
  check_size("write_ppm", rgb.size(), width, height, 3);
  const std::string header =
      "P6\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
  std::vector<std::uint8_t> file;
  file.reserve(header.size() + rgb.size());
  file.insert(file.end(), header.begin(), header.end());
  file.insert(file.end(), rgb.begin(), rgb.end());
  detail::write_file_atomic(path, file, "write_ppm");
}

void write_ppm(const Image& image, const std::string& path) {
  if (image.empty())
    throw Error(ErrorCode::InvalidArgument, "write_ppm: image must not be empty (got 0x0)");
  const Image rgb = image.channels() == 3 ? image : image.with_channels(3);
  write_ppm(rgb.to_bytes(ColorEncoding::Srgb), rgb.width(), rgb.height(), path);
}

Image read_ppm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::Io, "read_ppm: cannot open '" + path + "'");
  std::vector<char> file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::size_t pos = 0;
  auto bad = [&](const std::string& what) -> Error {
    return Error(ErrorCode::Io, "read_ppm: '" + path + "' is not a binary PPM (" + what + ")");
  };
  auto skip_space = [&] {
    while (pos < file.size()) {
      if (file[pos] == '#') {
        while (pos < file.size() && file[pos] != '\n') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(file[pos]))) {
        ++pos;
      } else {
        break;
      }
    }
  };
  auto number = [&](const char* name) {
    skip_space();
    long long v = 0;
    std::size_t start = pos;
    while (pos < file.size() && std::isdigit(static_cast<unsigned char>(file[pos])) && v < (1LL << 40))
      v = v * 10 + (file[pos++] - '0');
    if (pos == start) throw bad(std::string("missing ") + name);
    return v;
  };
  if (file.size() < 2 || file[0] != 'P' || file[1] != '6') throw bad("magic number is not P6");
  pos = 2;
  const long long w = number("width"), h = number("height"), maxval = number("max value");
  if (maxval != 255) throw bad("max value " + std::to_string(maxval) + " is not 255");
  if (w < 1 || h < 1 || w * h > kMaxPixels) throw bad("bad size " + std::to_string(w) + "x" + std::to_string(h));
  if (pos >= file.size() || !std::isspace(static_cast<unsigned char>(file[pos])))
    throw bad("no whitespace after the header");
  ++pos;
  const std::size_t need = static_cast<std::size_t>(w * h * 3);
  if (file.size() - pos != need)
    throw bad("expected " + std::to_string(need) + " pixel bytes, found " +
              std::to_string(file.size() - pos));
  std::span<const std::uint8_t> px(reinterpret_cast<const std::uint8_t*>(file.data() + pos), need);
  return Image::from_bytes(px, static_cast<int>(w), static_cast<int>(h), 3);
}

}  // namespace geom
