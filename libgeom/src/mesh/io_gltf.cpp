// glTF 2.0 reader and writer (tinygltf).
#include "io_impl.hpp"

namespace geom::detail {

Mesh read_gltf(const std::string& path, const std::string&, bool) {
  throw Error(ErrorCode::Unsupported, "glTF reader: " + path + ": not built yet");
}
void write_gltf(const Mesh&, AtomicWriter&, bool, const SaveOptions&) {
  throw Error(ErrorCode::Unsupported, "glTF writer: not built yet");
}

}  // namespace geom::detail
