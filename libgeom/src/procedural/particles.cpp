// Reeves-style particle systems: emission, motion, death, PLY and metaballs.
#include <geom/procedural/particles.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>

#include <fmt/format.h>

#include <geom/core/error.hpp>

#include "mesh/io_impl.hpp"
#include "terrain_random_impl.hpp"

namespace geom {

namespace {

[[noreturn]] void fail(const std::string& what) { throw Error(ErrorCode::InvalidArgument, what); }

bool finite3(const vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

void check_finite(const char* name, double v) {
  if (!std::isfinite(v)) fail(fmt::format("ParticleSystem: {} must be finite ({} = {})", name, name, v));
}
void check_nonneg(const char* name, double v) {
  if (!(v >= 0.0) || !std::isfinite(v))
    fail(fmt::format("ParticleSystem: {} must be finite and >= 0 ({} = {})", name, name, v));
}
void check_vec(const char* name, const vec3& v) {
  if (!finite3(v)) fail(fmt::format("ParticleSystem: {} must be finite ({} = ({}, {}, {}))", name, name, v.x, v.y, v.z));
}
void check_positive_range(const char* what, double mean, double var) {
  const std::string m = fmt::format("{}_mean", what), v = fmt::format("{}_variance", what);
  check_nonneg(m.c_str(), mean);
  check_nonneg(v.c_str(), var);
  if (!(mean - var > 0.0))
    fail(fmt::format("ParticleSystem: {} - {} must be > 0 ({} = {}, {} = {})", m, v, m, mean, v, var));
}

double clamp01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }

// A uniform point in the unit ball by rejection from the cube (arithmetic only).
vec3 in_unit_ball(detail::SplitMix64& rng) {
  for (;;) {
    const vec3 p(rng.symmetric(), rng.symmetric(), rng.symmetric());
    if (glm::dot(p, p) <= 1.0) return p;
  }
}
vec2 in_unit_disc(detail::SplitMix64& rng) {
  for (;;) {
    const vec2 p(rng.symmetric(), rng.symmetric());
    if (glm::dot(p, p) <= 1.0) return p;
  }
}

}  // namespace

ParticleSystem::ParticleSystem(ParticleSettings s) : settings_(std::move(s)) {
  const ParticleSettings& p = settings_;
  const Emitter& e = p.emitter;
  if (e.shape > EmitterShape::Disc) fail(fmt::format("ParticleSystem: unknown emitter shape {}", int(e.shape)));
  check_vec("emitter.position", e.position);
  check_nonneg("emitter.radius", e.radius);
  check_vec("emitter.half_extents", e.half_extents);
  if (!(e.half_extents.x >= 0.0 && e.half_extents.y >= 0.0 && e.half_extents.z >= 0.0))
    fail(fmt::format("ParticleSystem: emitter.half_extents must be >= 0 (emitter.half_extents = ({}, {}, {}))",
                     e.half_extents.x, e.half_extents.y, e.half_extents.z));
  check_vec("emitter.normal", e.normal);
  if (e.shape == EmitterShape::Disc && glm::dot(e.normal, e.normal) == 0.0)
    fail("ParticleSystem: emitter.normal must be non-zero for a disc emitter");
  check_nonneg("births_mean", p.births_mean);
  check_nonneg("births_variance", p.births_variance);
  check_vec("direction", p.direction);
  if (glm::dot(p.direction, p.direction) == 0.0) fail("ParticleSystem: direction must be non-zero");
  if (!(p.direction_variance >= 0.0 && p.direction_variance < 1.0))
    fail(fmt::format("ParticleSystem: direction_variance must be in [0, 1) (direction_variance = {})",
                     p.direction_variance));
  check_nonneg("speed_mean", p.speed_mean);
  check_nonneg("speed_variance", p.speed_variance);
  check_positive_range("size", p.size_mean, p.size_variance);
  check_finite("size_growth", p.size_growth);
  check_vec("color_mean", p.color_mean);
  check_vec("color_variance", p.color_variance);
  if (!(p.color_variance.x >= 0.0 && p.color_variance.y >= 0.0 && p.color_variance.z >= 0.0))
    fail(fmt::format("ParticleSystem: color_variance must be >= 0 (color_variance = ({}, {}, {}))",
                     p.color_variance.x, p.color_variance.y, p.color_variance.z));
  check_positive_range("lifetime", p.lifetime_mean, p.lifetime_variance);
  check_vec("gravity", p.gravity);
  acceleration_ = p.gravity;
  for (std::size_t i = 0; i < p.accelerations.size(); ++i) {
    const std::string name = fmt::format("accelerations[{}]", i);
    check_vec(name.c_str(), p.accelerations[i]);
    acceleration_ += p.accelerations[i];
  }
  check_nonneg("drag", p.drag);
  if (!(p.max_distance > 0.0))
    fail(fmt::format("ParticleSystem: max_distance must be > 0 (max_distance = {})", p.max_distance));
  direction_ = glm::normalize(p.direction);
  if (e.shape == EmitterShape::Disc) {
    // Orthonormal basis of the disc's plane (Duff et al. 2017): arithmetic only.
    const vec3 n = glm::normalize(e.normal);
    const double sign = std::copysign(1.0, n.z);
    const double a = -1.0 / (sign + n.z), b = n.x * n.y * a;
    disc_u_ = vec3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    disc_v_ = vec3(b, sign + n.y * n.y * a, -n.y);
  }
  rng_state_ = detail::mix64(p.seed ^ 0x5EEDC0FFEE123457ULL);
}

void ParticleSystem::emit(std::size_t n) {
  const ParticleSettings& s = settings_;
  const Emitter& e = s.emitter;
  detail::SplitMix64 rng(rng_state_);
  for (std::size_t i = 0; i < n; ++i) {
    Particle q;
    q.id = next_id_++;
    switch (e.shape) {
      case EmitterShape::Point: q.position = e.position; break;
      case EmitterShape::Sphere: q.position = e.position + e.radius * in_unit_ball(rng); break;
      case EmitterShape::Box: {
        const vec3 u(rng.symmetric(), rng.symmetric(), rng.symmetric());
        q.position = e.position + u * e.half_extents;
        break;
      }
      case EmitterShape::Disc: {
        const vec2 d = in_unit_disc(rng);
        q.position = e.position + e.radius * (d.x * disc_u_ + d.y * disc_v_);
        break;
      }
    }
    vec3 dir = direction_;
    if (s.direction_variance > 0.0) dir = glm::normalize(dir + s.direction_variance * in_unit_ball(rng));
    const double speed = std::max(0.0, s.speed_mean + s.speed_variance * rng.symmetric());
    q.velocity = speed * dir;
    q.size = s.size_mean + s.size_variance * rng.symmetric();
    q.color = vec3(clamp01(s.color_mean.x + s.color_variance.x * rng.symmetric()),
                   clamp01(s.color_mean.y + s.color_variance.y * rng.symmetric()),
                   clamp01(s.color_mean.z + s.color_variance.z * rng.symmetric()));
    q.lifetime = s.lifetime_mean + s.lifetime_variance * rng.symmetric();
    q.age = 0.0;
    particles_.push_back(q);
  }
  rng_state_ = rng.state();
}

void ParticleSystem::step(double dt, int steps) {
  if (!(dt > 0.0) || !std::isfinite(dt))
    fail(fmt::format("ParticleSystem::step: dt must be finite and > 0 (dt = {})", dt));
  if (steps < 0) fail(fmt::format("ParticleSystem::step: steps must be >= 0 (steps = {})", steps));
  const ParticleSettings& s = settings_;
  const double k = s.drag;
  // Exact motion over dt for constant acceleration a and drag k.
  double decay = 1.0, reach = dt;  // v ← a_inf + (v − a_inf)·decay, p ← p + a_inf·dt + (v − a_inf)·reach
  if (k > 0.0) {
    const double em1 = std::expm1(-k * dt);
    decay = 1.0 + em1;
    reach = -em1 / k;
  }
  const vec3 a = acceleration_;
  const double r2 = s.max_distance * s.max_distance;
  for (int n = 0; n < steps; ++n) {
    std::size_t live = 0;
    for (Particle& q : particles_) {
      q.age += dt;
      if (k > 0.0) {
        const vec3 vinf = a / k;
        q.position += vinf * dt + (q.velocity - vinf) * reach;
        q.velocity = vinf + (q.velocity - vinf) * decay;
      } else {
        q.position += q.velocity * dt + (0.5 * dt * dt) * a;
        q.velocity += a * dt;
      }
      q.size += s.size_growth * dt;
      const vec3 d = q.position - s.emitter.position;
      const bool dead = !(q.age < q.lifetime) || !(q.size > 0.0) || glm::dot(d, d) > r2;
      if (dead)
        ++died_;
      else
        particles_[live++] = q;
    }
    particles_.resize(live);
    detail::SplitMix64 rng(rng_state_);
    const double x = s.births_mean + s.births_variance * rng.symmetric();
    rng_state_ = rng.state();
    std::size_t births = x > 0.0 ? static_cast<std::size_t>(std::floor(x + 0.5)) : 0;
    const std::size_t room = s.max_particles > live ? s.max_particles - live : 0;
    if (births > room) {
      dropped_ += births - room;
      births = room;
    }
    emit(births);
    last_births_ = births;
    time_ += dt;
    ++steps_;
  }
}

Solid ParticleSystem::solid(double influence, double iso) const {
  if (!(influence > 0.0) || !std::isfinite(influence))
    fail(fmt::format("ParticleSystem::solid: influence must be finite and > 0 (influence = {})", influence));
  if (!(iso > 0.0 && iso < 1.0)) fail(fmt::format("ParticleSystem::solid: iso must be in (0, 1) (iso = {})", iso));
  if (particles_.empty()) fail("ParticleSystem::solid: there are no live particles");
  std::vector<Skeleton> skeletons;
  skeletons.reserve(particles_.size());
  for (const Particle& q : particles_) skeletons.push_back(Skeleton::point(q.position, influence * q.size));
  return blobby(skeletons, Falloff::Wyvill, iso);
}

void ParticleSystem::write_ply(const std::string& path, PlyEncoding encoding) const {
  const bool binary = encoding == PlyEncoding::BinaryLittleEndian;
  detail::AtomicWriter out(path, "ParticleSystem::write_ply");
  out.put("ply\nformat ");
  out.put(binary ? "binary_little_endian" : "ascii");
  out.put(" 1.0\ncomment libgeom particle system\nelement vertex ");
  out.put_uint(particles_.size());
  out.put(
      "\nproperty double x\nproperty double y\nproperty double z\n"
      "property double vx\nproperty double vy\nproperty double vz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property double radius\nproperty double age\nproperty double lifetime\n"
      "property uint id\nend_header\n");
  auto byte = [](double c) { return static_cast<unsigned char>(std::lround(clamp01(c) * 255.0)); };
  for (const Particle& q : particles_) {
    const double d[6] = {q.position.x, q.position.y, q.position.z, q.velocity.x, q.velocity.y, q.velocity.z};
    const unsigned char rgb[3] = {byte(q.color.x), byte(q.color.y), byte(q.color.z)};
    const double t[3] = {q.size, q.age, q.lifetime};
    const auto id = static_cast<std::uint32_t>(q.id);
    if (binary) {
      for (double v : d) out.put_le(v);
      out.write(rgb, 3);
      for (double v : t) out.put_le(v);
      out.put_le(id);
    } else {
      for (double v : d) {
        out.put_double(v, 17);
        out.put(' ');
      }
      for (unsigned char c : rgb) {
        out.put_uint(c);
        out.put(' ');
      }
      for (double v : t) {
        out.put_double(v, 17);
        out.put(' ');
      }
      out.put_uint(id);
      out.put('\n');
    }
  }
  out.commit();
}

}  // namespace geom
