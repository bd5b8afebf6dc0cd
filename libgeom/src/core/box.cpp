#include <geom/core/box.hpp>

#include <cmath>

namespace geom {

bool Box3::is_finite() const noexcept {
  if (is_empty()) return false;
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(min[i]) || !std::isfinite(max[i])) return false;
  return true;
}

}  // namespace geom
