#pragma once
/// @file
/// Self-similar curves by segment substitution: the von Koch curve and
/// snowflake to any level, general polyline generators, and the
/// self-similarity (Hausdorff for the open-set condition) dimension
/// D = log a / log(1/s) of a generator of a pieces of scale s.

#include <cstddef>
#include <span>
#include <vector>

#include <geom/core/types.hpp>

namespace geom {

/// log 4 / log 3: the similarity dimension of the von Koch curve and snowflake.
inline constexpr double kKochDimension = 1.2618595071429148;
/// Default limit on the number of segments of a substitution result (2²⁴).
inline constexpr std::size_t kMaxPolylineSegments = std::size_t(1) << 24;

/// The von Koch generator from (0, 0) to (1, 0): 4 segments of length 1/3,
/// the middle two forming a spike of height √3/6 on the left (+y).
[[nodiscard]] std::vector<vec2> koch_generator();

/// Replace, `level` times, every segment of `polyline` by a copy of
/// `generator` mapped by the similarity (rotation, uniform scale,
/// translation) that sends its first point to the segment's start and its
/// last point to the segment's end; the generator's left (+y of the chord
/// from first to last point) goes to the segment's left. With `mirror`,
/// the generator is reflected across its chord first (its left goes right).
/// A polyline of m segments and a generator of g segments give m·g^level
/// segments; the polyline's own points are kept and closure is preserved.
/// Cost O(m·g^level).
/// @param polyline n >= 2 points; @param generator k >= 2 points with
/// distinct first and last points.
/// @throws Error(InvalidArgument) if a point is not finite, polyline or
/// generator has fewer than 2 points, the generator's endpoints coincide,
/// level < 0, or the result would exceed max_segments (the message gives the count).
[[nodiscard]] std::vector<vec2> substitute(std::span<const vec2> polyline, std::span<const vec2> generator,
                                           int level, bool mirror = false,
                                           std::size_t max_segments = kMaxPolylineSegments);

/// The von Koch curve from a to b at `level`: 4^level segments of length
/// |b − a|/3^level, 4^level + 1 points, spikes on the left of a → b.
/// @throws Error(InvalidArgument) if a == b, a value is not finite, level < 0
/// or 4^level > max_segments.
[[nodiscard]] std::vector<vec2> koch_curve(int level, const vec2& a = vec2(0.0, 0.0),
                                           const vec2& b = vec2(1.0, 0.0),
                                           std::size_t max_segments = kMaxPolylineSegments);

/// The von Koch snowflake at `level`: the Koch curve on each side of an
/// equilateral triangle of side `side` (centroid at the origin, a vertex on
/// +y), spikes outward. Closed polyline, counter-clockwise: 3·4^level
/// segments, 3·4^level + 1 points (the last repeats the first), perimeter
/// 3·side·(4/3)^level, area (√3/4)·side²·(8/5 − (3/5)(4/9)^level).
/// @throws Error(InvalidArgument) if side <= 0 or not finite, level < 0 or
/// 3·4^level > max_segments.
[[nodiscard]] std::vector<vec2> koch_snowflake(int level, double side = 1.0,
                                               std::size_t max_segments = kMaxPolylineSegments);

/// D = log a / log(1/s): the dimension of a self-similar set made of a
/// copies of itself scaled by s (Koch: a = 4, s = 1/3 → kKochDimension).
/// @throws Error(InvalidArgument) unless a >= 1 and 0 < s < 1 (finite).
[[nodiscard]] double similarity_dimension(double pieces, double scale);

/// The D with Σ sᵢ^D = 1 (Moran's equation) for pieces of scales sᵢ in (0, 1);
/// equals log a / log(1/s) when all a scales are s. Bisection to 1e-15.
/// @throws Error(InvalidArgument) if scales is empty or a scale is not in (0, 1).
[[nodiscard]] double similarity_dimension(std::span<const double> scales);

/// Dimension of the limit curve of a polyline generator: Moran's equation for
/// its segment lengths relative to its chord (each piece must be shorter
/// than the chord). @throws Error(InvalidArgument) as substitute() for a
/// bad generator, or if a segment is not shorter than the chord or has zero length.
[[nodiscard]] double generator_dimension(std::span<const vec2> generator);

/// Sum of the segment lengths of a polyline.
[[nodiscard]] double polyline_length(std::span<const vec2> polyline) noexcept;

}  // namespace geom
