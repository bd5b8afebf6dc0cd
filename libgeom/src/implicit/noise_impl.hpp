#pragma once
// Kernels of the lattice noises, inlined into the tape evaluators: hashing of
// lattice points, value and gradient noise with their gradients, and interval
// enclosures over boxes. See geom/implicit/noise.hpp for the definitions and
// docs/procedural.md for the bounds.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

#include <geom/core/interval.hpp>
#include <geom/implicit/noise.hpp>

namespace geom::detail {

/// The noise parameters packed into an instruction's immediate (exact in a
/// double): kind · 2³² + seed.
inline double pack_noise(NoiseKind kind, std::uint32_t seed) noexcept {
  return static_cast<double>(static_cast<std::uint32_t>(kind)) * 4294967296.0 +
         static_cast<double>(seed);
}
inline NoiseKind noise_kind(double packed) noexcept {
  return packed >= 4294967296.0 ? NoiseKind::Gradient : NoiseKind::Value;
}
inline std::uint32_t noise_seed(double packed) noexcept {
  const double k = packed >= 4294967296.0 ? 4294967296.0 : 0.0;
  return static_cast<std::uint32_t>(packed - k);
}

/// Murmur3's 32-bit finaliser: a bijective mix with full avalanche.
inline std::uint32_t mix32(std::uint32_t h) noexcept {
  h ^= h >> 16;
  h *= 0x85ebca6bu;
  h ^= h >> 13;
  h *= 0xc2b2ae35u;
  h ^= h >> 16;
  return h;
}
/// Seed-dependent key mixed into every lattice hash.
inline std::uint32_t seed_key(std::uint32_t seed) noexcept { return mix32(seed * 0x9E3779B9u + 0x7f4a7c15u); }
/// Hash of lattice point (i, j, k), taken modulo the period.
inline std::uint32_t lattice_hash(std::int64_t i, std::int64_t j, std::int64_t k, std::uint32_t key) noexcept {
  const auto w = [](std::int64_t v) { return static_cast<std::uint32_t>(v & (kNoisePeriod - 1)); };
  return mix32((w(i) | (w(j) << 6) | (w(k) << 12)) ^ key);
}
/// Lattice value in [−1, 1).
inline double lattice_value(std::uint32_t h) noexcept {
  // Through int32 (exact: h >> 8 < 2^24) so that the conversion vectorizes.
  return static_cast<double>(static_cast<std::int32_t>(h >> 8)) * (2.0 / 16777216.0) - 1.0;
}
/// The 12 edge directions of the cube (16 entries: four repeated, as in
/// Perlin's improved noise, so that h & 15 picks one).
inline constexpr signed char kGrad[16][3] = {
    {1, 1, 0}, {-1, 1, 0}, {1, -1, 0}, {-1, -1, 0}, {1, 0, 1}, {-1, 0, 1}, {1, 0, -1}, {-1, 0, -1},
    {0, 1, 1}, {0, -1, 1}, {0, 1, -1}, {0, -1, -1}, {1, 1, 0}, {0, -1, 1}, {-1, 1, 0}, {0, -1, -1}};

/// Perlin's gradient selection without the table: the same 12 (16) edge
/// directions as kGrad[h & 15], dotted with (x, y, z), branch-free.
inline double grad_dot(std::uint32_t h, double x, double y, double z) noexcept {
  const std::uint32_t b = h & 15u;
  const double u = b < 8u ? x : y;
  const double v = b < 4u ? y : ((b == 12u || b == 14u) ? x : z);
  return ((b & 1u) ? -u : u) + ((b & 2u) ? -v : v);
}

inline double fade(double t) noexcept { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }
inline double fade_d(double t) noexcept { return 30.0 * t * t * (t - 1.0) * (t - 1.0); }

/// Noise at (x, y, z); with `grad`, also its gradient.
inline double noise_at(NoiseKind kind, std::uint32_t seed, double x, double y, double z,
                       double* grad = nullptr) noexcept {
  if (!(std::isfinite(x) && std::isfinite(y) && std::isfinite(z))) {
    if (grad) grad[0] = grad[1] = grad[2] = 0.0;
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double fx0 = std::floor(x), fy0 = std::floor(y), fz0 = std::floor(z);
  // Only the lattice index modulo the period matters: reduce it before the
  // integer conversion so that huge coordinates stay defined.
  const auto red = [](double f) {
    return static_cast<std::int64_t>(f - std::floor(f / kNoisePeriod) * kNoisePeriod);
  };
  const std::int64_t i = red(fx0), j = red(fy0), k = red(fz0);
  const double u = x - fx0, v = y - fy0, w = z - fz0;
  const std::uint32_t key = seed_key(seed);
  double c[8];  // corner terms, index bit0 = x, bit1 = y, bit2 = z
  if (kind == NoiseKind::Value) {
    for (int n = 0; n < 8; ++n)
      c[n] = lattice_value(lattice_hash(i + (n & 1), j + ((n >> 1) & 1), k + ((n >> 2) & 1), key));
  } else {
    for (int n = 0; n < 8; ++n) {
      const int bx = n & 1, by = (n >> 1) & 1, bz = (n >> 2) & 1;
      c[n] = grad_dot(lattice_hash(i + bx, j + by, k + bz, key), u - bx, v - by, w - bz);
    }
  }
  const bool perlin = kind == NoiseKind::Gradient;
  const double su = perlin ? fade(u) : u, sv = perlin ? fade(v) : v, sw = perlin ? fade(w) : w;
  // Trilinear interpolation along x, then y, then z.
  const double x00 = c[0] + su * (c[1] - c[0]), x10 = c[2] + su * (c[3] - c[2]);
  const double x01 = c[4] + su * (c[5] - c[4]), x11 = c[6] + su * (c[7] - c[6]);
  const double y0 = x00 + sv * (x10 - x00), y1 = x01 + sv * (x11 - x01);
  const double r = y0 + sw * (y1 - y0);
  if (grad) {
    const double du = perlin ? fade_d(u) : 1.0, dv = perlin ? fade_d(v) : 1.0,
                 dw = perlin ? fade_d(w) : 1.0;
    // Derivative of the weights (the interpolation part).
    const double ex0 = c[1] - c[0], ex1 = c[3] - c[2], ex2 = c[5] - c[4], ex3 = c[7] - c[6];
    const double dxw = du * ((1 - sw) * ((1 - sv) * ex0 + sv * ex1) + sw * ((1 - sv) * ex2 + sv * ex3));
    const double dyw = dv * ((1 - sw) * (x10 - x00) + sw * (x11 - x01));
    const double dzw = dw * (y1 - y0);
    grad[0] = dxw;
    grad[1] = dyw;
    grad[2] = dzw;
    if (perlin) {  // plus Σ weight · corner gradient
      for (int n = 0; n < 8; ++n) {
        const int bx = n & 1, by = (n >> 1) & 1, bz = (n >> 2) & 1;
        const double wt = (bx ? su : 1 - su) * (by ? sv : 1 - sv) * (bz ? sw : 1 - sw);
        const auto* g = kGrad[lattice_hash(i + bx, j + by, k + bz, key) & 15];
        grad[0] += wt * g[0];
        grad[1] += wt * g[1];
        grad[2] += wt * g[2];
      }
    }
  }
  return r;
}

/// Batch kernel of the point evaluator: out[i] = noise(xs[i], ys[i], zs[i]),
/// written so that the compiler vectorizes it (branch-free, 32-bit lattice
/// indices). A batch with a point beyond ±2³⁰ or not finite goes to the
/// scalar kernel.
template <bool Perlin>
inline void noise_batch(std::uint32_t seed, const double* xs, const double* ys, const double* zs, double* out,
                        std::size_t n) noexcept {
  // Far or non-finite points (rare) send the whole batch to the scalar
  // kernel; checked first because out may alias an input.
  bool any_far = false;
  for (std::size_t i = 0; i < n; ++i)
    any_far |= !(std::fabs(xs[i]) + std::fabs(ys[i]) + std::fabs(zs[i]) < 1073741824.0);
  if (any_far) {
    for (std::size_t i = 0; i < n; ++i)
      out[i] = noise_at(Perlin ? NoiseKind::Gradient : NoiseKind::Value, seed, xs[i], ys[i], zs[i]);
    return;
  }
  const std::uint32_t key = seed_key(seed);
#pragma GCC ivdep
  for (std::size_t i = 0; i < n; ++i) {
    const double x = xs[i], y = ys[i], z = zs[i];
    const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const double u = x - fx, v = y - fy, w = z - fz;
    const std::uint32_t ix = static_cast<std::uint32_t>(static_cast<std::int32_t>(fx)) & 63u;
    const std::uint32_t iy = static_cast<std::uint32_t>(static_cast<std::int32_t>(fy)) & 63u;
    const std::uint32_t iz = static_cast<std::uint32_t>(static_cast<std::int32_t>(fz)) & 63u;
    const std::uint32_t jx = (ix + 1u) & 63u, jy = ((iy + 1u) & 63u) << 6, jz = ((iz + 1u) & 63u) << 12;
    const std::uint32_t ky = iy << 6, kz = iz << 12;
    const std::uint32_t h0 = mix32((ix | ky | kz) ^ key), h1 = mix32((jx | ky | kz) ^ key);
    const std::uint32_t h2 = mix32((ix | jy | kz) ^ key), h3 = mix32((jx | jy | kz) ^ key);
    const std::uint32_t h4 = mix32((ix | ky | jz) ^ key), h5 = mix32((jx | ky | jz) ^ key);
    const std::uint32_t h6 = mix32((ix | jy | jz) ^ key), h7 = mix32((jx | jy | jz) ^ key);
    double c0, c1, c2, c3, c4, c5, c6, c7, su, sv, sw;
    if constexpr (Perlin) {
      const double u1 = u - 1.0, v1 = v - 1.0, w1 = w - 1.0;
      c0 = grad_dot(h0, u, v, w);
      c1 = grad_dot(h1, u1, v, w);
      c2 = grad_dot(h2, u, v1, w);
      c3 = grad_dot(h3, u1, v1, w);
      c4 = grad_dot(h4, u, v, w1);
      c5 = grad_dot(h5, u1, v, w1);
      c6 = grad_dot(h6, u, v1, w1);
      c7 = grad_dot(h7, u1, v1, w1);
      su = fade(u);
      sv = fade(v);
      sw = fade(w);
    } else {
      c0 = lattice_value(h0);
      c1 = lattice_value(h1);
      c2 = lattice_value(h2);
      c3 = lattice_value(h3);
      c4 = lattice_value(h4);
      c5 = lattice_value(h5);
      c6 = lattice_value(h6);
      c7 = lattice_value(h7);
      su = u;
      sv = v;
      sw = w;
    }
    const double x00 = c0 + su * (c1 - c0), x10 = c2 + su * (c3 - c2);
    const double x01 = c4 + su * (c5 - c4), x11 = c6 + su * (c7 - c6);
    const double y0 = x00 + sv * (x10 - x00), y1 = x01 + sv * (x11 - x01);
    out[i] = y0 + sw * (y1 - y0);
  }
}

/// Global range of a noise kind.
inline Interval noise_range(NoiseKind kind) noexcept {
  return kind == NoiseKind::Value ? Interval(-1.0, 1.0) : Interval(-kPerlinBound, kPerlinBound);
}

namespace noise_iv {
/// Range of a + t (b − a) over independent a ∈ A, b ∈ B, t ∈ T ⊂ [0, 1]: it
/// increases with a and b, and is linear in t.
inline Interval lerp(const Interval& a, const Interval& b, const Interval& t) noexcept {
  const double l0 = a.lo + t.lo * (b.lo - a.lo), l1 = a.lo + t.hi * (b.lo - a.lo);
  const double h0 = a.hi + t.lo * (b.hi - a.hi), h1 = a.hi + t.hi * (b.hi - a.hi);
  return {std::min(l0, l1), std::max(h0, h1)};
}
}  // namespace noise_iv

/// Enclosure of the noise over the part of a box inside one lattice cell:
/// (ci, cj, ck) the cell, [u0, u1] × ... the local coordinates in [0, 1].
inline Interval noise_cell(NoiseKind kind, std::uint32_t key, std::int64_t ci, std::int64_t cj,
                           std::int64_t ck, const double lo[3], const double hi[3]) noexcept {
  using noise_iv::lerp;
  const bool perlin = kind == NoiseKind::Gradient;
  Interval c[8];
  for (int n = 0; n < 8; ++n) {
    const int b[3] = {n & 1, (n >> 1) & 1, (n >> 2) & 1};
    const std::uint32_t h = lattice_hash(ci + b[0], cj + b[1], ck + b[2], key);
    if (!perlin) {
      c[n] = Interval(lattice_value(h));
      continue;
    }
    // g · (f − b) is linear: its range is the sum of the per-axis ranges.
    const auto* g = kGrad[h & 15];
    double s_lo = 0, s_hi = 0;
    for (int a = 0; a < 3; ++a) {
      const double p = g[a] * (lo[a] - b[a]), q = g[a] * (hi[a] - b[a]);
      s_lo += std::min(p, q);
      s_hi += std::max(p, q);
    }
    c[n] = Interval(s_lo, s_hi);
  }
  const Interval t[3] = {
      perlin ? Interval(fade(lo[0]), fade(hi[0])) : Interval(lo[0], hi[0]),
      perlin ? Interval(fade(lo[1]), fade(hi[1])) : Interval(lo[1], hi[1]),
      perlin ? Interval(fade(lo[2]), fade(hi[2])) : Interval(lo[2], hi[2])};
  const Interval x00 = lerp(c[0], c[1], t[0]), x10 = lerp(c[2], c[3], t[0]);
  const Interval x01 = lerp(c[4], c[5], t[0]), x11 = lerp(c[6], c[7], t[0]);
  return lerp(lerp(x00, x10, t[1]), lerp(x01, x11, t[1]), t[2]);
}

/// Conservative range of the noise over a box: the union of the per-cell
/// enclosures when the box meets at most 8 cells, else the global range; in
/// both cases intersected with the global range and widened outward to cover
/// rounding.
inline Interval noise_interval(NoiseKind kind, std::uint32_t seed, const Interval& x, const Interval& y,
                               const Interval& z) noexcept {
  if (x.is_empty() || y.is_empty() || z.is_empty()) return Interval::empty();
  const Interval global = noise_range(kind);
  const Interval box[3] = {x, y, z};
  double cell_lo[3], cell_count = 1;
  for (int a = 0; a < 3; ++a) {
    if (!(std::isfinite(box[a].lo) && std::isfinite(box[a].hi))) return global;
    cell_lo[a] = std::floor(box[a].lo);
    const double cells = std::floor(box[a].hi) - cell_lo[a] + 1.0;
    cell_count *= cells;
  }
  if (cell_count > 8.0) return global;
  const std::uint32_t key = seed_key(seed);
  const auto red = [](double f) {
    return static_cast<std::int64_t>(f - std::floor(f / kNoisePeriod) * kNoisePeriod);
  };
  Interval out = Interval::empty();
  for (double cz = cell_lo[2]; cz <= box[2].hi; cz += 1.0)
    for (double cy = cell_lo[1]; cy <= box[1].hi; cy += 1.0)
      for (double cx = cell_lo[0]; cx <= box[0].hi; cx += 1.0) {
        const double org[3] = {cx, cy, cz};
        double lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
          lo[a] = std::clamp(box[a].lo - org[a], 0.0, 1.0);
          hi[a] = std::clamp(box[a].hi - org[a], 0.0, 1.0);
        }
        const Interval r = noise_cell(kind, key, red(cx), red(cy), red(cz), lo, hi);
        out = Interval(std::min(out.lo, r.lo), std::max(out.hi, r.hi));
      }
  // Rounding: the point kernel evaluates the same polynomial in doubles;
  // a few ulps of the range's magnitude cover the difference.
  const double eps = 1e-12;
  out = Interval(out.lo - eps, out.hi + eps);
  return Interval(std::max(out.lo, global.lo), std::min(out.hi, global.hi));
}

}  // namespace geom::detail
