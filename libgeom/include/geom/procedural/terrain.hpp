#pragma once
/// @file
/// Fractal terrain as triangle meshes: recursive midpoint displacement of
/// triangles (Fournier, Fussell and Carpenter 1982) and fBm displacement of a
/// regular grid, and the closing of a height-field mesh into a watertight
/// printable slab with a flat base and side walls.
///
/// Every terrain is a height field z = h(x, y) over a footprint in the xy
/// plane, its triangles counter-clockwise seen from above (+z). Results are
/// deterministic for a seed on every platform: random numbers come from a
/// fixed integer hash (splitmix64) and are turned into doubles by exact
/// arithmetic, never by std::*_distribution.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <geom/core/types.hpp>
#include <geom/implicit/noise.hpp>
#include <geom/mesh/mesh.hpp>

namespace geom {

/// Footprint of a midpoint-displacement terrain.
enum class TerrainShape : std::uint8_t {
  Square = 0,    ///< [−size/2, size/2]², split into two triangles along the diagonal y = x
  Triangle = 1,  ///< equilateral triangle of side `size`, centroid at the origin, apex on +y
};

/// Distribution of the random height displacements.
enum class Displacement : std::uint8_t {
  /// Unit-variance approximate Gaussian: the sum of 12 uniforms in [0, 1)
  /// minus 6 (Irwin–Hall; bounded by ±6, exact arithmetic only).
  Gaussian = 0,
  /// Uniform in [−1, 1).
  Uniform = 1,
};

/// Default limit on the number of triangles a terrain may have (2²⁴).
inline constexpr std::size_t kTerrainMaxTriangles = std::size_t(1) << 24;
/// The largest size and amplitude of a terrain: beyond, areas and volumes
/// (size² × height) overflow double precision. More is Error(InvalidArgument).
inline constexpr double kTerrainMaxExtent = 1e100;

/// Settings of midpoint_terrain() and midpoint_displace().
struct MidpointTerrainOptions {
  TerrainShape shape = TerrainShape::Square;  ///< footprint (midpoint_terrain only)
  double size = 1.0;       ///< side length of the footprint (> 0, <= kTerrainMaxExtent; midpoint_terrain only)
  int levels = 6;          ///< subdivision levels (>= 0); each multiplies the triangles by 4
  /// Factor by which the displacement scale shrinks per level, in (0, 1].
  /// roughness = 2^−H for a surface of Hurst exponent H (fractal dimension 3 − H);
  /// 0.5 halves the scale as the edges halve (H = 1, a smooth-looking terrain),
  /// values near 1 give rough, jagged terrain.
  double roughness = 0.5;
  /// Scale of the level-1 displacements (>= 0): standard deviation for
  /// Gaussian, half-width for Uniform. Level k uses amplitude·roughness^(k−1).
  double amplitude = 0.1;
  Displacement displacement = Displacement::Gaussian;
  std::uint64_t seed = 0;
  /// Refuse results with more triangles than this (a guard against typos).
  std::size_t max_triangles = kTerrainMaxTriangles;
};

/// What midpoint displacement did, per level k = 1..levels (index k − 1).
struct MidpointTerrainStats {
  std::vector<double> scale;        ///< displacement scale of the level
  std::vector<std::size_t> count;   ///< vertices inserted (one per edge)
  std::vector<double> rms;          ///< root mean square of their displacements
};

/// Terrain by recursive midpoint displacement of the footprint's triangles.
/// Each level inserts one vertex at the midpoint of every edge, raised by a
/// random amount of the level's scale, and splits every triangle into four.
/// The displacement is a function of (seed, level, the edge's two vertex
/// indices), computed once per edge, so the triangles on both sides of an
/// edge share its midpoint vertex: the mesh is crack-free by construction.
/// The footprint's corners stay at z = 0; the vertices of a coarser level
/// keep their heights at finer levels (the first vertices of the result are
/// the result of levels − 1).
/// Result: (2^L + 1)² vertices and 2·4^L triangles (Square), (2^L + 1)(2^L + 2)/2
/// vertices and 4^L triangles (Triangle); no normals. Cost O(4^L).
/// @throws Error(InvalidArgument) for size <= 0, levels < 0, roughness outside
/// (0, 1], amplitude < 0, a non-finite value, or more than max_triangles triangles
/// (the message gives the count that would result).
[[nodiscard]] Mesh midpoint_terrain(const MidpointTerrainOptions& options = {},
                                    MidpointTerrainStats* stats = nullptr);

/// Midpoint displacement of any triangle mesh (e.g. a grid of triangles):
/// the same refinement as midpoint_terrain() with heights added along z
/// (options.shape and options.size are ignored). Normals and uvs are dropped.
/// @throws Error(InvalidArgument) as midpoint_terrain(), or if `base` is empty
/// or fails Mesh::validate().
[[nodiscard]] Mesh midpoint_displace(const Mesh& base, const MidpointTerrainOptions& options = {},
                                     MidpointTerrainStats* stats = nullptr);

/// Settings of fbm_terrain().
struct FbmTerrainOptions {
  double size = 1.0;       ///< side of the square footprint [−size/2, size/2]² (> 0, <= kTerrainMaxExtent)
  int resolution = 64;     ///< cells per side (>= 1): (r + 1)² vertices, 2r² triangles
  double amplitude = 0.1;  ///< height scale (>= 0)
  double frequency = 4.0;  ///< noise lattice units per unit of length (> 0)
  int octaves = 6;         ///< 1..30
  double lacunarity = 2.0; ///< >= 1
  double gain = 0.5;       ///< in (0, 1)
  NoiseKind kind = NoiseKind::Gradient;
  std::uint32_t seed = 0;
  vec3 offset{0.0};        ///< added to the noise coordinates (moves the window)
  std::size_t max_triangles = kTerrainMaxTriangles;
};

/// Terrain by fBm displacement of a regular grid:
/// z(x, y) = amplitude · fbm((x, y, 0)·frequency + offset, octaves, lacunarity, gain, kind, seed).
/// Each grid cell is split along its diagonal (i, j)–(i+1, j+1). Cost O(r² · octaves).
/// @throws Error(InvalidArgument) for a parameter outside its range (see the
/// fields), a non-finite value, or more than max_triangles triangles.
[[nodiscard]] Mesh fbm_terrain(const FbmTerrainOptions& options = {});

/// Close a height-field mesh into a watertight slab: the terrain on top, a
/// flat base at z = base (a constrained Delaunay triangulation of the
/// boundary's projection, no vertex added) and vertical side walls stitched
/// to the boundary vertices. The result is closed, 2-manifold and oriented
/// outward, with volume ∫∫ (h − base) over the footprint; it passes
/// check_mesh() as a valid solid. The first vertices are the terrain's.
/// @throws Error(InvalidArgument) if base is not finite or not strictly below
/// the lowest vertex, the terrain is empty or invalid, or a triangle does not
/// face up (projected area <= 0); Error(InvalidTopology) if the boundary is not
/// one simple loop (an edge with more than two triangles, a hole, several
/// pieces).
[[nodiscard]] Mesh terrain_slab(const Mesh& terrain, double base);

}  // namespace geom
