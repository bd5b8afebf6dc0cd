// Scalar noise functions and the expression builders for noise, turbulence
// and fBm (the kernels are in noise_impl.hpp, shared with the evaluators).
#include <geom/implicit/noise.hpp>

#include <cmath>
#include <string>
#include <vector>

#include <geom/core/error.hpp>

#include "noise_impl.hpp"
#include "core/format_impl.hpp"

namespace geom {

namespace {

void check_octaves(const char* what, int octaves) {
  if (octaves < 1 || octaves > 30)
    throw Error(ErrorCode::InvalidArgument, std::string(what) + ": octaves must be in [1, 30], got " +
                                                std::to_string(octaves));
}

void check_fbm(int octaves, double lacunarity, double gain) {
  check_octaves("fbm", octaves);
  if (!(lacunarity >= 1.0) || !std::isfinite(lacunarity))
    throw Error(ErrorCode::InvalidArgument,
                "fbm: lacunarity must be a finite number >= 1, got " + detail::num(lacunarity));
  if (!(gain > 0.0 && gain < 1.0))
    throw Error(ErrorCode::InvalidArgument, "fbm: gain must be in (0, 1), got " + detail::num(gain));
}

void check_kind(NoiseKind kind) {
  if (kind != NoiseKind::Value && kind != NoiseKind::Gradient)
    throw Error(ErrorCode::InvalidArgument,
                "noise: unknown kind " + std::to_string(static_cast<int>(kind)));
}

}  // namespace

double noise(const vec3& p, NoiseKind kind, std::uint32_t seed) {
  check_kind(kind);
  return detail::noise_at(kind, seed, p.x, p.y, p.z);
}

double noise(const vec3& p, vec3& gradient, NoiseKind kind, std::uint32_t seed) {
  check_kind(kind);
  double g[3];
  const double v = detail::noise_at(kind, seed, p.x, p.y, p.z, g);
  gradient = vec3(g[0], g[1], g[2]);
  return v;
}

double turbulence(const vec3& p, int octaves, NoiseKind kind, std::uint32_t seed) {
  check_octaves("turbulence", octaves);
  check_kind(kind);
  double sum = 0.0, f = 1.0;
  for (int k = 0; k < octaves; ++k, f *= 2.0)
    sum += std::fabs(detail::noise_at(kind, seed, f * p.x, f * p.y, f * p.z)) / f;
  return sum;
}

double fbm(const vec3& p, int octaves, double lacunarity, double gain, NoiseKind kind,
           std::uint32_t seed) {
  check_fbm(octaves, lacunarity, gain);
  check_kind(kind);
  double sum = 0.0, f = 1.0, a = 1.0;
  for (int k = 0; k < octaves; ++k, f *= lacunarity, a *= gain)
    sum += a * detail::noise_at(kind, seed, f * p.x, f * p.y, f * p.z);
  return sum;
}

Expr noise(const Expr& px, const Expr& py, const Expr& pz, NoiseKind kind, std::uint32_t seed) {
  check_kind(kind);
  const Expr ops[3] = {px, py, pz};
  return Expr::make(Op::Noise, ops, detail::pack_noise(kind, seed));
}

Expr turbulence(const Expr& px, const Expr& py, const Expr& pz, int octaves, NoiseKind kind,
                std::uint32_t seed) {
  check_octaves("turbulence", octaves);
  std::vector<Expr> terms;
  double f = 1.0;
  for (int k = 0; k < octaves; ++k, f *= 2.0)
    terms.push_back(abs(noise(px * f, py * f, pz * f, kind, seed)) * (1.0 / f));
  return sum(terms);
}

Expr fbm(const Expr& px, const Expr& py, const Expr& pz, int octaves, double lacunarity, double gain,
         NoiseKind kind, std::uint32_t seed) {
  check_fbm(octaves, lacunarity, gain);
  std::vector<Expr> terms;
  double f = 1.0, a = 1.0;
  for (int k = 0; k < octaves; ++k, f *= lacunarity, a *= gain)
    terms.push_back(noise(px * f, py * f, pz * f, kind, seed) * a);
  return sum(terms);
}

}  // namespace geom
