#pragma once
/// @file
/// Reconstruction filters for antialiasing and image resizing, the k×k
/// supersampling pattern, and the reconstruction of an image from samples.

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <string_view>

#include <geom/core/types.hpp>
#include <geom/render/image.hpp>

namespace geom {

/// Separable reconstruction filters, 1D kernels f(x) with x in pixels; the 2D
/// filter is f(x) f(y). Every kernel integrates to one.
enum class FilterKind {
  Box,         ///< 1 on [-1/2, 1/2): plain averaging; radius 0.5
  Tent,        ///< 1 - |x| (triangle, bilinear); radius 1
  CatmullRom,  ///< Mitchell-Netravali cubic with B = 0, C = 1/2 (interpolating); radius 2
  Mitchell,    ///< Mitchell-Netravali cubic with B = C = 1/3; radius 2
  Lanczos3,    ///< sinc(x) sinc(x/3), |x| < 3, scaled to unit integral; radius 3
};

/// Name as accepted by parse_filter: "box", "tent", "catmull-rom", "mitchell", "lanczos3".
[[nodiscard]] std::string_view to_string(FilterKind kind) noexcept;
/// Filter from its name (case-insensitive; "catmull_rom", "catmullrom",
/// "triangle" and "lanczos" are accepted too).
/// @throws Error(InvalidArgument) naming the unknown name and the valid ones.
[[nodiscard]] FilterKind parse_filter(std::string_view name);
/// Half-width of the support: f(x) = 0 for |x| >= radius.
[[nodiscard]] double filter_radius(FilterKind kind) noexcept;
/// Kernel value f(x).
[[nodiscard]] double filter_weight(FilterKind kind, double x) noexcept;

/// Where the samples of a pixel lie.
enum class SampleLayout {
  Regular,   ///< centres of a k×k grid of sub-cells
  Jittered,  ///< one uniformly random point per sub-cell (stratified), deterministic per seed
};

/// k×k samples per pixel. Sample (sx, sy) of the supersampled grid
/// (0 <= sx < width * k, 0 <= sy < height * k) lies at pixel coordinates
/// ((sx + jx) / k, (sy + jy) / k), x to the right and y down from the image's
/// top-left corner, with (jx, jy) = (1/2, 1/2) for Regular and a hash of
/// (sx, sy, seed) in [0, 1)² for Jittered. Pixel (x, y) covers [x, x+1) × [y, y+1)
/// and its centre is (x + 1/2, y + 1/2).
struct SamplePattern {
  int k = 4;
  SampleLayout layout = SampleLayout::Regular;
  std::uint64_t seed = 0;

  /// @throws Error(InvalidArgument) unless 1 <= k <= 16.
  void validate() const;
  /// Position of sample (sx, sy), in pixels.
  [[nodiscard]] vec2 position(long long sx, long long sy) const noexcept;
};

/// Reconstructs a width × height image from the supersampled values
/// `samples` (RGBA floats, (width*k) × (height*k) samples row by row from the
/// top-left, 4 floats each): pixel = Σ w_i c_i / Σ w_i over the samples within
/// the filter's radius of the pixel centre, w_i = f(dx) f(dy). Near the border
/// the missing samples are left out of both sums. Separable (two passes) for
/// the Regular layout, direct for Jittered. Parallel over rows.
/// @param channels 3 (alpha dropped) or 4.
/// @throws Error(InvalidArgument) on a size mismatch, bad size or channels.
[[nodiscard]] Image reconstruct(std::span<const float> samples, int width, int height,
                                const SamplePattern& pattern, FilterKind filter,
                                int channels = 3);

/// Samples `scene` (RGBA of a point given in pixel coordinates) with
/// `pattern` and reconstructs with `filter`. `scene` is called concurrently
/// from several threads. Cost: width * height * k² calls.
[[nodiscard]] Image supersample(const std::function<vec4(const vec2&)>& scene, int width,
                                int height, const SamplePattern& pattern, FilterKind filter,
                                int channels = 3);

/// Resamples `image` to width × height with `filter` (separable; when
/// shrinking, the kernel is widened by the scale factor so that it also
/// removes the frequencies the smaller image cannot hold). Channels are kept.
/// @throws Error(InvalidArgument) for an empty image or a bad size.
[[nodiscard]] Image resize(const Image& image, int width, int height,
                           FilterKind filter = FilterKind::Lanczos3);

}  // namespace geom
