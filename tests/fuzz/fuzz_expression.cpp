// libFuzzer target for the scene expression parser.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <geom/core/error.hpp>
#include <geom/scene/scene.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const geom::Expr e = geom::parse_expression(std::string_view(reinterpret_cast<const char*>(data), size));
    (void)e.evaluate(geom::vec3(0.5, -0.25, 1.0));
  } catch (const geom::Error& e) {
    if (e.code() == geom::ErrorCode::Internal) std::abort();
  }
  return 0;
}
