#pragma once
/// @file
/// Particle systems after Reeves (1983): an emitter that creates particles
/// each step with attributes drawn from means and variances, constant
/// accelerations and drag, death by age or distance, and output per frame as
/// a PLY point cloud with attributes or as a metaball solid for meshing.
///
/// Every "mean ± variance" attribute is drawn uniformly from
/// [mean − variance, mean + variance] (Reeves' MeanX + Rand()·VarX with
/// Rand() uniform in [−1, 1]). Random numbers come from splitmix64 turned
/// into doubles by exact arithmetic, and directions and region samples use
/// only +, −, ×, ÷ and √ (correctly rounded in IEEE arithmetic), so a seed
/// gives the same particles on every platform (motion under drag also calls
/// std::exp once per step).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <geom/core/types.hpp>
#include <geom/implicit/solid.hpp>

namespace geom {

/// Where particles are born.
enum class EmitterShape : std::uint8_t {
  Point = 0,   ///< at `position`
  Sphere = 1,  ///< uniformly in the ball of `radius` around `position`
  Box = 2,     ///< uniformly in the box `position` ± `half_extents`
  Disc = 3,    ///< uniformly in the disc of `radius` around `position`, perpendicular to `normal`
};

/// The emitter's region.
struct Emitter {
  EmitterShape shape = EmitterShape::Point;
  vec3 position{0.0};
  double radius = 0.0;        ///< Sphere, Disc (>= 0)
  vec3 half_extents{0.0};     ///< Box (each >= 0)
  vec3 normal{0.0, 0.0, 1.0}; ///< Disc axis (non-zero)
};

/// Settings of a ParticleSystem. Means and variances per step (births) or
/// per particle (the rest).
struct ParticleSettings {
  Emitter emitter;
  double births_mean = 10.0;      ///< particles born per step (>= 0)
  double births_variance = 0.0;   ///< births = round(U[mean − var, mean + var]) clamped at 0 (>= 0)
  /// Mean direction of the initial velocity (non-zero; normalised).
  vec3 direction{0.0, 0.0, 1.0};
  /// Spread of the direction: the unit direction plus a uniform random
  /// vector in the ball of this radius, normalised (0: exact; 1: up to 90°).
  /// Must be in [0, 1) so that the sum never vanishes.
  double direction_variance = 0.0;
  double speed_mean = 1.0, speed_variance = 0.0;   ///< >= 0 each; speed clamped at 0
  double size_mean = 0.05, size_variance = 0.0;    ///< radius; mean − variance > 0
  double size_growth = 0.0;       ///< d(size)/dt; a particle whose size reaches 0 dies
  vec3 color_mean{1.0}, color_variance{0.0};       ///< RGB in [0, 1] per channel, clamped
  double lifetime_mean = 1.0, lifetime_variance = 0.0;  ///< mean − variance > 0
  vec3 gravity{0.0};              ///< constant acceleration
  std::vector<vec3> accelerations;  ///< further constant accelerations (wind, buoyancy), summed with gravity
  /// Linear drag k: dv/dt = a − k v (>= 0; 0: none). Motion is integrated
  /// exactly for constant a and k, so the step size does not matter.
  double drag = 0.0;
  /// A particle farther than this from emitter.position dies (> 0; infinity: never).
  double max_distance = 1e300;
  /// Births beyond this many live particles are dropped (counted in
  /// ParticleSystem::dropped()).
  std::size_t max_particles = std::size_t(1) << 20;
  std::uint64_t seed = 0;
};

/// One live particle.
struct Particle {
  std::uint64_t id = 0;  ///< 0, 1, 2, ... in birth order
  vec3 position{0.0};
  vec3 velocity{0.0};
  double size = 0.0;     ///< radius
  vec3 color{1.0};       ///< RGB in [0, 1]
  double age = 0.0;      ///< time since birth; always < lifetime for a live particle
  double lifetime = 0.0;
};

/// PLY encodings of ParticleSystem::write_ply().
enum class PlyEncoding : std::uint8_t { Ascii = 0, BinaryLittleEndian = 1 };

/// A particle system. Unlike libgeom's geometry types it is a simulation
/// state that step() advances in place; copy it to keep a frame.
/// Deterministic: the same settings and the same sequence of step() calls
/// give identical particles, bit for bit.
class ParticleSystem {
 public:
  /// @throws Error(InvalidArgument) naming the setting for a negative or
  /// non-finite mean or variance, a mean − variance that is not > 0 for
  /// size and lifetime, direction_variance outside [0, 1), a zero direction
  /// or disc normal, or max_distance <= 0.
  explicit ParticleSystem(ParticleSettings settings);

  /// Advance by dt (> 0): the live particles age by dt and move (exact
  /// ballistic motion, with drag exact exponential decay); those whose age
  /// reaches their lifetime, whose size shrinks to 0 or who leave
  /// max_distance die; then the step's births appear at the emitter with
  /// age 0. Cost O(live + births). @throws Error(InvalidArgument) unless dt
  /// is finite and > 0, or steps < 0.
  void step(double dt, int steps = 1);

  [[nodiscard]] const ParticleSettings& settings() const noexcept { return settings_; }
  [[nodiscard]] std::span<const Particle> particles() const noexcept { return particles_; }
  [[nodiscard]] std::size_t size() const noexcept { return particles_.size(); }
  [[nodiscard]] double time() const noexcept { return time_; }
  [[nodiscard]] std::uint64_t steps() const noexcept { return steps_; }
  [[nodiscard]] std::uint64_t born() const noexcept { return next_id_; }  ///< all births so far
  [[nodiscard]] std::uint64_t died() const noexcept { return died_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }
  /// Births of the last step (after dropping).
  [[nodiscard]] std::size_t last_births() const noexcept { return last_births_; }

  /// The solid of the live particles as metaballs: a blobby point skeleton
  /// per particle with radius of influence influence·size (Wyvill falloff).
  /// With the defaults (influence 2, iso 0.5) an isolated particle is
  /// exactly a ball of radius `size`; particles closer than about twice
  /// their sizes merge smoothly. @throws Error(InvalidArgument) if there is
  /// no live particle, influence <= 0 or iso not in (0, 1).
  [[nodiscard]] Solid solid(double influence = 2.0, double iso = 0.5) const;

  /// Write the live particles as a PLY point cloud: per vertex
  /// x y z vx vy vz (double), red green blue (uchar), radius age lifetime
  /// (double), id (uint, the low 32 bits). Written to a temporary file
  /// beside `path` and renamed over it, so a failure leaves no partial file.
  /// @throws Error(Io) if the file cannot be written.
  void write_ply(const std::string& path, PlyEncoding encoding = PlyEncoding::BinaryLittleEndian) const;

 private:
  void emit(std::size_t n);
  ParticleSettings settings_;
  std::vector<Particle> particles_;
  std::uint64_t rng_state_ = 0;
  vec3 acceleration_{0.0};
  vec3 direction_{0.0, 0.0, 1.0};
  vec3 disc_u_{1.0, 0.0, 0.0}, disc_v_{0.0, 1.0, 0.0};
  double time_ = 0.0;
  std::uint64_t steps_ = 0, next_id_ = 0, died_ = 0, dropped_ = 0;
  std::size_t last_births_ = 0;
};

}  // namespace geom
