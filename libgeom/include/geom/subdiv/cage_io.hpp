#pragma once
/// @file
/// Reading subdivision control cages from files.

#include <string>

#include <geom/subdiv/subdivision_surface.hpp>

namespace geom {

/// Read a control cage from an OBJ, OFF or PLY polygon file (by extension),
/// faces kept as they are. Vertices at bit-identical positions are welded
/// (readers split them along uv seams) and OBJ uvs become face-varying.
///
/// OBJ files may carry OpenSubdiv's tag lines (0-based indices of the `v`
/// lines and faces, in file order):
/// - `t crease n/1/0 v0 ... v(n-1) s` (or `n/(n-1)/0` with one sharpness per
///   edge): edges (v0, v1), (v1, v2), ... get sharpness s;
/// - `t corner n/1/0 v0 ... s` (or `n/n/0`): vertex sharpness;
/// - `t hole n/0/0 f0 ...`: faces left out of the surface.
///
/// @throws Error(Io) naming the file and line for a missing, empty or
/// malformed file or tag (the message of the mesh module's readers otherwise).
[[nodiscard]] SubdivCage load_cage(const std::string& path);

}  // namespace geom
