// geom mesh --preview: a picture of the result (built with the render module).
#include <geom/render/image.hpp>
#include <geom/render/render.hpp>

#include "support.hpp"

namespace cli {

void write_preview(const geom::Mesh& mesh, const std::string& path, int threads) {
  geom::RenderSettings rs;
  rs.width = 640;
  rs.height = 480;
  rs.threads = threads;
  geom::write_png(geom::render(mesh, rs), path);
}

}  // namespace cli
