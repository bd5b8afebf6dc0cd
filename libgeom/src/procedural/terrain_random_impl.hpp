#pragma once
// Random numbers for terrain and particles that are the same on every
// platform: splitmix64 (Steele, Lea and Flood 2014) as a stream and as a
// stateless hash, doubles from the top 53 bits by exact scaling, an
// approximate Gaussian by the Irwin–Hall sum of 12 uniforms (additions only;
// no libm call whose last bit may differ between C libraries).

#include <cstdint>

namespace geom::detail {

/// The splitmix64 output function (a bijective 64-bit mixer).
constexpr std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Uniform double in [0, 1) from 64 random bits (exact: k · 2⁻⁵³).
constexpr double unit_double(std::uint64_t bits) noexcept {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

/// splitmix64 stream: a 64-bit counter advanced by the golden-ratio gamma.
class SplitMix64 {
 public:
  constexpr explicit SplitMix64(std::uint64_t seed) noexcept : state_(seed) {}
  constexpr std::uint64_t next() noexcept {
    state_ += 0x9E3779B97F4A7C15ULL;
    return mix64(state_);
  }
  /// Uniform in [0, 1).
  constexpr double uniform() noexcept { return unit_double(next()); }
  /// Uniform in [−1, 1).
  constexpr double symmetric() noexcept { return 2.0 * uniform() - 1.0; }
  /// Uniform in [lo, hi).
  constexpr double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Mean 0, variance 1, within [−6, 6]: Σ₁₂ U[0,1) − 6.
  constexpr double gaussian() noexcept {
    double s = 0.0;
    for (int i = 0; i < 12; ++i) s += uniform();
    return s - 6.0;
  }
  [[nodiscard]] constexpr std::uint64_t state() const noexcept { return state_; }

 private:
  std::uint64_t state_;
};

}  // namespace geom::detail
