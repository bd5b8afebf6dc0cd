#pragma once
/// @file
/// Direct rendering of implicit solids by ray casting their compiled tape.

#include <geom/core/box.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/render/camera.hpp>
#include <geom/render/image.hpp>
#include <geom/render/render.hpp>

namespace geom {

/// Hit functions of the surface f = 0 of `solid` inside `bounds`: the field
/// is compiled once; each function made for a region runs the tape
/// shortened to that region (min/max branches decided there are cut) with
/// its own evaluators. First hit along a ray segment: interval root
/// isolation (a segment whose interval enclosure excludes zero holds no
/// surface; others are halved, front to back), then bisection on the sign
/// change to `tolerance` (absolute length); the normal is the normalised
/// gradient (forward-mode differentiation). A segment that starts inside the
/// solid reports a hit at its start.
/// @throws Error(InvalidArgument) for empty or infinite bounds or tolerance <= 0.
[[nodiscard]] HitFunctionFactory solid_hits(const Solid& solid, const Box3& bounds, double tolerance);

/// Ray casts `solid` as seen by `camera` (see render_hits), with hits
/// accurate to settings.hit_tolerance times the diagonal of its bounds
/// (solid_bounds()).
/// @throws Error(InvalidArgument) for invalid settings or an unbounded solid.
[[nodiscard]] Image render(const Solid& solid, const Camera& camera,
                           const RenderSettings& settings = {});
/// The same with Camera::framing(solid bounds, view, projection).
[[nodiscard]] Image render(const Solid& solid, const RenderSettings& settings = {},
                           View view = View::ThreeQuarter,
                           Projection projection = Projection::Perspective);

/// Bounds of a solid for rendering: solid_bounds(), required to be finite.
/// An empty solid gives an empty box.
/// @throws Error(InvalidArgument) when the solid is unbounded.
[[nodiscard]] Box3 render_bounds(const Solid& solid);

}  // namespace geom
