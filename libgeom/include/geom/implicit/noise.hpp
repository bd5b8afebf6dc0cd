#pragma once
/// @file
/// Solid noise: lattice value noise and gradient (Perlin) noise on a lattice
/// that repeats every 64 units along each axis, with the sums built from them
/// (turbulence, fractional Brownian motion). Deterministic for a seed.
///
/// Each function exists twice: as a scalar function of a point (for direct
/// use: terrain heights, colours) and as an expression node (noise(),
/// turbulence(), fbm() below), so that any field can use it and every tape
/// evaluator handles it: points, intervals (conservative bounds, see below)
/// and gradients (exact).
///
/// Bounds, proved in docs/procedural.md:
/// - value noise: trilinear interpolation of lattice values in [−1, 1], so its
///   range is [−1, 1] and it is Lipschitz with constant 2√3 (each partial
///   derivative is a difference of two interpolated values, at most 2);
/// - gradient noise (improved Perlin noise: quintic fade, the 12 edge
///   gradients of the cube): range within [−kPerlinBound, kPerlinBound] with
///   kPerlinBound = 1.5, Lipschitz constant at most kPerlinLipschitz.
/// Interval evaluation over a box uses interval arithmetic on the noise's
/// polynomial in each lattice cell the box touches (up to 8 cells; larger
/// boxes get the global range), intersected with the global range.

#include <cstdint>

#include <geom/core/types.hpp>
#include <geom/implicit/expr.hpp>

namespace geom {

/// The lattice noise functions.
enum class NoiseKind : std::uint8_t {
  Value = 0,     ///< random values at lattice points, trilinear interpolation
  Gradient = 1,  ///< improved Perlin noise: random gradients, quintic fade
};

/// Period of the lattice (both kinds): n(p + 64 e_i) = n(p).
inline constexpr int kNoisePeriod = 64;
/// Bound on |gradient noise| (proved; the largest value seen in sampling is about 1).
inline constexpr double kPerlinBound = 1.5;
/// Bound on the Lipschitz constant of gradient noise (proved; crude).
inline constexpr double kPerlinLipschitz = 11.5;
/// Lipschitz constant of value noise: 2√3.
inline constexpr double kValueNoiseLipschitz = 3.4641016151377544;

/// Noise at a point; in [−1, 1] (value) or [−kPerlinBound, kPerlinBound].
[[nodiscard]] double noise(const vec3& p, NoiseKind kind = NoiseKind::Gradient,
                           std::uint32_t seed = 0);
/// Noise and its exact gradient at a point.
[[nodiscard]] double noise(const vec3& p, vec3& gradient, NoiseKind kind = NoiseKind::Gradient,
                           std::uint32_t seed = 0);
/// Turbulence Σ_{k<octaves} |noise(2ᵏ p)| / 2ᵏ (Perlin's sum; range [0, 2B)).
/// @throws Error unless 1 <= octaves <= 30.
[[nodiscard]] double turbulence(const vec3& p, int octaves, NoiseKind kind = NoiseKind::Gradient,
                                std::uint32_t seed = 0);
/// Fractional Brownian motion Σ_{k<octaves} gainᵏ noise(lacunarityᵏ p).
/// @throws Error unless 1 <= octaves <= 30, lacunarity >= 1 and 0 < gain < 1.
[[nodiscard]] double fbm(const vec3& p, int octaves, double lacunarity = 2.0, double gain = 0.5,
                         NoiseKind kind = NoiseKind::Gradient, std::uint32_t seed = 0);

/// Expression node: noise of the point (px, py, pz) (any fields).
[[nodiscard]] Expr noise(const Expr& px, const Expr& py, const Expr& pz,
                         NoiseKind kind = NoiseKind::Gradient, std::uint32_t seed = 0);
/// Expression for turbulence of (px, py, pz): a sum of |noise| nodes.
[[nodiscard]] Expr turbulence(const Expr& px, const Expr& py, const Expr& pz, int octaves,
                              NoiseKind kind = NoiseKind::Gradient, std::uint32_t seed = 0);
/// Expression for fBm of (px, py, pz): a sum of scaled noise nodes.
[[nodiscard]] Expr fbm(const Expr& px, const Expr& py, const Expr& pz, int octaves,
                       double lacunarity = 2.0, double gain = 0.5,
                       NoiseKind kind = NoiseKind::Gradient, std::uint32_t seed = 0);

}  // namespace geom
