// 3MF reader and writer (lib3mf).
#include "io_impl.hpp"

namespace geom::detail {

Mesh read_3mf(const std::string& path, const std::string&) {
  throw Error(ErrorCode::Unsupported, "3MF reader: " + path + ": not built yet");
}
void write_3mf(const Mesh&, AtomicWriter&, const SaveOptions&) {
  throw Error(ErrorCode::Unsupported, "3MF writer: not built yet");
}

}  // namespace geom::detail
