#pragma once
// Atomic file output shared by the image writers and Scene::save (the mesh
// writers stream through AtomicWriter, mesh/io_impl.hpp).
#include <cstdint>
#include <span>
#include <string>

namespace geom::detail {

/// Writes `bytes` to a temporary file beside `path` and renames it over
/// `path`; on any failure the temporary file is removed and Error(Io) is
/// thrown naming `who`, the path and the system's reason.
void write_file_atomic(const std::string& path, std::span<const std::uint8_t> bytes,
                       const char* who);

}  // namespace geom::detail
