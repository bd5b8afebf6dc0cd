#pragma once
/// @file
/// geom::Image: a linear-light float RGB or RGBA raster, its conversion to
/// 8-bit display values, and the PNG and binary PPM (P6) writers.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <geom/core/types.hpp>

namespace geom {

/// How 8-bit values relate to the linear floats of an Image.
enum class ColorEncoding {
  Srgb,    ///< sRGB transfer curve (what screens and PNG viewers expect)
  Linear,  ///< value = round(255 * clamp(x, 0, 1)), no curve
};

/// Raster of width × height pixels with 3 (RGB) or 4 (RGBA) float channels
/// in linear light, stored row by row from the top-left, channels
/// interleaved: channel c of pixel (x, y) is data()[(y * width + x) * channels + c].
/// Alpha, when present, is straight (not premultiplied) coverage in [0, 1].
/// A value type; pixels are mutable through set() and data() because images
/// are filled in place by the renderers (copying a 7-megasample buffer per
/// pixel write is not an option).
class Image {
 public:
  /// The empty 0×0 RGB image.
  Image() = default;
  /// width × height image with every pixel set to `fill` (alpha = fill.a when
  /// channels == 4). @throws Error(InvalidArgument) unless width, height >= 1,
  /// width * height <= 2^28 and channels is 3 or 4.
  Image(int width, int height, int channels = 3, const vec4& fill = vec4(0, 0, 0, 1));

  [[nodiscard]] int width() const noexcept { return width_; }
  [[nodiscard]] int height() const noexcept { return height_; }
  [[nodiscard]] int channels() const noexcept { return channels_; }
  [[nodiscard]] bool empty() const noexcept { return width_ == 0; }

  /// Pixel (x, y) as RGBA (alpha 1 for RGB images). @throws
  /// Error(DomainError) when (x, y) lies outside the image.
  [[nodiscard]] vec4 at(int x, int y) const;
  /// Sets pixel (x, y) (the alpha is ignored for RGB images).
  /// @throws Error(DomainError) when (x, y) lies outside the image.
  void set(int x, int y, const vec4& rgba);

  /// All samples, width * height * channels floats.
  [[nodiscard]] std::span<const float> data() const noexcept { return data_; }
  [[nodiscard]] std::span<float> data() noexcept { return data_; }

  /// The same picture with 3 channels (alpha dropped) or 4 (alpha = 1 added).
  [[nodiscard]] Image with_channels(int channels) const;

  /// 8-bit values, width * height * channels bytes in data() order, each
  /// channel clamped to [0, 1] and encoded with `encoding` (alpha is always
  /// stored linearly).
  [[nodiscard]] std::vector<std::uint8_t> to_bytes(
      ColorEncoding encoding = ColorEncoding::Srgb) const;
  /// Inverse of to_bytes: `bytes` holds width * height * channels values.
  /// @throws Error(InvalidArgument) on a size mismatch or bad dimensions.
  [[nodiscard]] static Image from_bytes(std::span<const std::uint8_t> bytes, int width,
                                        int height, int channels,
                                        ColorEncoding encoding = ColorEncoding::Srgb);

 private:
  int width_ = 0, height_ = 0, channels_ = 3;
  std::vector<float> data_;
};

/// sRGB transfer curve, linear → encoded, for x in [0, 1].
[[nodiscard]] double srgb_encode(double linear) noexcept;
/// sRGB transfer curve, encoded → linear, for x in [0, 1].
[[nodiscard]] double srgb_decode(double encoded) noexcept;

/// Writes `image` as an 8-bit PNG (RGB or RGBA, sRGB-encoded colors).
/// The file is written to a temporary file in the target folder and renamed,
/// so a failure never leaves a partial file behind.
/// @throws Error(InvalidArgument) for an empty image, Error(Io) when the file
/// cannot be written (message names the path and the system's reason).
void write_png(const Image& image, const std::string& path);
/// Writes 8-bit pixels (`bytes` = width * height * channels values, rows from
/// the top-left, channels 1 to 4) as a PNG, atomically.
/// @throws Error(InvalidArgument) on a size mismatch, Error(Io) as above.
void write_png(std::span<const std::uint8_t> bytes, int width, int height, int channels,
               const std::string& path);

/// Writes `image` as a binary PPM: "P6\n<width> <height>\n255\n" followed by
/// width * height RGB byte triplets row by row from the top-left (sRGB
/// encoded; an alpha channel is dropped). Atomic like write_png.
/// @throws Error(InvalidArgument) for an empty image, Error(Io) on failure.
void write_ppm(const Image& image, const std::string& path);
/// Writes 8-bit RGB pixels (`bytes` = width * height * 3) as a binary PPM.
void write_ppm(std::span<const std::uint8_t> rgb, int width, int height,
               const std::string& path);

/// Reads a binary PPM (P6, max value 255; comments allowed in the header)
/// into an RGB image (decoding sRGB).
/// @throws Error(Io) when the file cannot be read or is not a valid P6 file.
[[nodiscard]] Image read_ppm(const std::string& path);

}  // namespace geom
