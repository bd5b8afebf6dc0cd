// libFuzzer target for the scene loader: any input must load or throw
// geom::Error (never crash, never another exception, never Internal).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include <geom/core/error.hpp>
#include <geom/scene/scene.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const geom::Scene scene = geom::Scene::parse(text, "fuzz.json", LIBGEOM_FUZZ_BASE_DIR);
    // A loaded scene also saves and loads back.
    (void)geom::Scene::parse(scene.to_json(), "fuzz-saved.json", LIBGEOM_FUZZ_BASE_DIR);
  } catch (const geom::Error& e) {
    if (e.code() == geom::ErrorCode::Internal) std::abort();
  }
  return 0;
}
