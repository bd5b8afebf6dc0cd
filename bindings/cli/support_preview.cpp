// --preview of geom mesh / lsystem / terrain: a picture of the result (built with the render module).
#include <geom/render/image.hpp>
#include <geom/render/render.hpp>

#include "support.hpp"

namespace cli {

geom::Image render_preview(const geom::Mesh& mesh, int threads, const geom::CancelToken& cancel) {
  geom::RenderSettings rs;
  rs.width = 640;
  rs.height = 480;
  rs.threads = threads;
  rs.cancel = cancel;
  return geom::render(mesh, rs);
}

}  // namespace cli
