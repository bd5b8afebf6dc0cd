// Python bindings of the render module: render() for meshes and solids,
// save_image(), resize_image() and Camera.
#include <algorithm>
#include <cctype>
#include <string>

#include <geom/core/error.hpp>
#include <geom/implicit/solid.hpp>
#include <geom/mesh/mesh.hpp>
#include <geom/render/camera.hpp>
#include <geom/render/filter.hpp>
#include <geom/render/image.hpp>
#include <geom/render/render.hpp>
#include <geom/render/render_solid.hpp>

#include "py_common.hpp"

namespace py = pybind11;
using geom::Camera;
using geom::vec3;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string repr(const Camera& c) {
  using pygeom::num;
  const auto v = [](const vec3& p) { return "[" + num(p.x) + ", " + num(p.y) + ", " + num(p.z) + "]"; };
  return "Camera(eye=" + v(c.eye()) + ", center=" + v(c.center()) + ", up=" + v(c.up()) + ", fov=" + num(c.fov_y()) +
         ", projection='" + (c.projection() == geom::Projection::Perspective ? "perspective" : "orthographic") +
         "', ortho_height=" + num(c.ortho_height()) + ", near=" + num(c.near()) + ", far=" + num(c.far()) + ")";
}

vec3 color3(const py::handle& obj, const char* name) {
  const vec3 c = pygeom::to_vec3(obj, name);
  for (int i = 0; i < 3; ++i)
    if (!(c[i] >= 0.0 && c[i] <= 1.0))
      throw py::value_error(std::string(name) + ": expected 3 values in [0, 1], got (" + std::to_string(c.x) +
                            ", " + std::to_string(c.y) + ", " + std::to_string(c.z) + ")");
  return c;
}

// Mesh from a libgeom.Mesh (when the mesh module binds one), an object with
// `vertices` and `faces` (trimesh.Trimesh, ...) or a (vertices, faces) pair.
bool as_mesh(const py::handle& obj, geom::Mesh& out) {
  try {
    out = py::cast<geom::Mesh>(obj);
    return true;
  } catch (const py::cast_error&) {
  }
  py::object v, f;
  if (py::hasattr(obj, "vertices") && py::hasattr(obj, "faces")) {
    v = obj.attr("vertices");
    f = obj.attr("faces");
  } else if (py::isinstance<py::tuple>(obj) && py::len(obj) == 2) {
    v = obj[py::int_(0)];
    f = obj[py::int_(1)];
  } else {
    return false;
  }
  out.positions = pygeom::to_points(v, "vertices");
  auto faces = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(f);
  if (!faces || faces.ndim() != 2 || faces.shape(1) != 3)
    throw py::value_error("faces: expected shape (m, 3), got " +
                          (faces ? pygeom::shape_str(faces) : std::string("a non-array")));
  const long long* p = faces.data();
  const auto n = static_cast<long long>(out.positions.size());
  out.triangles.resize(static_cast<std::size_t>(faces.shape(0)));
  for (std::size_t t = 0; t < out.triangles.size(); ++t)
    for (std::size_t k = 0; k < 3; ++k) {
      const long long i = p[t * 3 + k];
      if (i < 0 || i >= n)
        throw py::value_error("faces: index out of range (faces[" + std::to_string(t) + "][" + std::to_string(k) +
                              "]=" + std::to_string(i) + " with " + std::to_string(n) + " vertices)");
      out.triangles[t][k] = static_cast<geom::index_t>(i);
    }
  return true;
}

std::vector<geom::Light> parse_lights(const py::handle& obj) {
  std::vector<geom::Light> lights;
  if (obj.is_none()) return lights;
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj))
    throw py::value_error("lights: expected a list of dicts, got " + std::string(py::str(py::type::of(obj))));
  int i = 0;
  for (const py::handle item : obj) {
    const std::string name = "lights[" + std::to_string(i++) + "]";
    if (!py::isinstance<py::dict>(item)) throw py::value_error(name + ": expected a dict");
    const py::dict d = py::reinterpret_borrow<py::dict>(item);
    geom::Light l;
    std::string type = "directional";
    for (const auto& [key, value] : d) {
      const std::string k = py::str(key);
      if (k == "type") {
        type = lower(py::str(value));
      } else if (k == "direction" || k == "position") {
        l.vector = pygeom::to_vec3(value, (name + "." + k).c_str());
      } else if (k == "color") {
        l.color = pygeom::to_vec3(value, (name + ".color").c_str());
      } else if (k == "intensity") {
        l.intensity = py::cast<double>(value);
      } else if (k == "space") {
        const std::string sp = lower(py::str(value));
        if (sp != "world" && sp != "camera")
          throw py::value_error(name + ".space: expected 'world' or 'camera', got '" + sp + "'");
        l.space = sp == "camera" ? geom::LightSpace::Camera : geom::LightSpace::World;
      } else {
        throw py::value_error(name + ": unknown key '" + k +
                              "' (expected type, direction, position, color, intensity, space)");
      }
    }
    if (type == "point") {
      if (!d.contains("position")) throw py::value_error(name + ": a point light needs 'position'");
      l.kind = geom::LightKind::Point;
    } else if (type == "directional") {
      if (!d.contains("direction")) throw py::value_error(name + ": a directional light needs 'direction'");
    } else {
      throw py::value_error(name + ".type: expected 'directional' or 'point', got '" + type + "'");
    }
    lights.push_back(l);
  }
  return lights;
}

py::array_t<std::uint8_t> to_array(const geom::Image& img) {
  auto bytes = img.to_bytes(geom::ColorEncoding::Srgb);
  return pygeom::adopt(std::move(bytes), {img.height(), img.width(), img.channels()});
}

// (H, W, 3|4) array of uint8 (or floats in [0, 1]) → bytes, width, height, channels.
std::vector<std::uint8_t> image_bytes(const py::handle& obj, int& w, int& h, int& c, bool allow_gray) {
  auto arr = py::array::ensure(obj);
  if (!arr) throw py::value_error("image: expected a numpy array");
  const bool gray = allow_gray && arr.ndim() == 2;
  if (!gray && !(arr.ndim() == 3 && (arr.shape(2) == 3 || arr.shape(2) == 4)))
    throw py::value_error(std::string("image: expected shape (H, W, 3) or (H, W, 4)") +
                          (allow_gray ? " or (H, W)" : "") + ", got " + pygeom::shape_str(arr));
  h = static_cast<int>(arr.shape(0));
  w = static_cast<int>(arr.shape(1));
  c = gray ? 1 : static_cast<int>(arr.shape(2));
  if (w < 1 || h < 1) throw py::value_error("image: expected at least 1x1 pixels, got " + pygeom::shape_str(arr));
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * static_cast<std::size_t>(c));
  if (arr.dtype().is(py::dtype::of<std::uint8_t>())) {
    auto a = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(arr);
    std::copy(a.data(), a.data() + out.size(), out.begin());
  } else if (arr.dtype().kind() == 'f') {
    auto a = pygeom::f64array::ensure(arr);
    for (std::size_t i = 0; i < out.size(); ++i) {
      const double v = a.data()[i];
      if (!(v >= 0.0 && v <= 1.0))
        throw py::value_error("image: float values must be in [0, 1] (got " + std::to_string(v) + ")");
      out[i] = static_cast<std::uint8_t>(std::lround(v * 255.0));
    }
  } else {
    throw py::value_error("image: expected dtype uint8 or float, got " + std::string(py::str(arr.dtype())));
  }
  return out;
}

}  // namespace

void bind_render(py::module_& m) {
  py::class_<Camera>(m, "Camera",
                     "Pinhole (perspective) or parallel (orthographic) camera looking from `eye` at "
                     "`center`; `fov` is the vertical field of view in degrees, `ortho_height` the "
                     "world height of an orthographic view. The world is z-up.")
      .def(py::init([](py::object eye, py::object center, py::object up, double fov, const std::string& projection,
                       double ortho_height, double near, double far) {
             return Camera(pygeom::to_vec3(eye, "eye"), pygeom::to_vec3(center, "center"), pygeom::to_vec3(up, "up"),
                           fov, geom::parse_projection(projection), ortho_height, near, far);
           }),
           py::arg("eye"), py::arg("center"), py::arg("up") = py::make_tuple(0.0, 0.0, 1.0), py::arg("fov") = 30.0,
           py::arg("projection") = "perspective", py::arg("ortho_height") = 2.0, py::arg("near") = 0.01,
           py::arg("far") = 1000.0)
      .def_static(
          "framing",
          [](py::object lo, py::object hi, const std::string& view, const std::string& projection, double aspect,
             double fov) {
            return Camera::framing(geom::Box3(pygeom::to_vec3(lo, "lo"), pygeom::to_vec3(hi, "hi")),
                                   geom::parse_view(view), geom::parse_projection(projection), aspect, fov);
          },
          py::arg("lo"), py::arg("hi"), py::arg("view") = "three-quarter", py::arg("projection") = "perspective",
          py::arg("aspect") = 4.0 / 3.0, py::arg("fov") = 30.0,
          "Camera looking at the box [lo, hi] from a standard view (front, back, left, right/side, top, "
          "bottom, iso, three-quarter), framing its bounding sphere for the aspect ratio width/height.")
      .def_property_readonly("eye", [](const Camera& c) { return pygeom::from_vec3(c.eye()); })
      .def_property_readonly("center", [](const Camera& c) { return pygeom::from_vec3(c.center()); })
      .def_property_readonly("up", [](const Camera& c) { return pygeom::from_vec3(c.up()); })
      .def_property_readonly("forward", [](const Camera& c) { return pygeom::from_vec3(c.forward()); })
      .def_property_readonly("fov", &Camera::fov_y)
      .def_property_readonly("projection", [](const Camera& c) {
        return c.projection() == geom::Projection::Perspective ? "perspective" : "orthographic";
      })
      .def_property_readonly("ortho_height", &Camera::ortho_height)
      .def_property_readonly("near", &Camera::near)
      .def_property_readonly("far", &Camera::far)
      .def(
          "project",
          [](const Camera& c, py::object points, int width, int height) {
            std::vector<vec3> p = pygeom::to_points(points, "points");
            for (auto& q : p) q = c.project(q, width, height);
            return pygeom::from_points(std::move(p));
          },
          py::arg("points"), py::arg("width"), py::arg("height"),
          "(n, 3) points → (n, 3) rows of (pixel x, pixel y, depth) for a width × height image "
          "(y down from the top-left corner).")
      .def("__repr__", [](const Camera& c) { return repr(c); });

  m.def(
      "render",
      [](py::object obj, int width, int height, const std::string& view, const std::string& projection, int samples,
         const std::string& filter, py::object background, py::object lights, bool wireframe, py::object camera,
         bool jitter, const std::string& shading, py::object color, bool cull_back_faces, bool ground_shadow,
         bool shadows, bool alpha, bool adaptive, int threads) {
        geom::RenderSettings s;
        s.width = width;
        s.height = height;
        s.samples = {samples, jitter ? geom::SampleLayout::Jittered : geom::SampleLayout::Regular, 0};
        s.filter = geom::parse_filter(filter);
        s.background = color3(background, "background");
        s.lights = parse_lights(lights);
        s.wireframe = wireframe;
        const std::string sh = lower(shading);
        if (sh != "phong" && sh != "flat")
          throw py::value_error("shading: expected 'phong' or 'flat', got '" + shading + "'");
        s.shading = sh == "flat" ? geom::Shading::Flat : geom::Shading::Phong;
        if (!color.is_none()) s.material.color = color3(color, "color");
        s.cull_back_faces = cull_back_faces;
        s.ground_shadow = ground_shadow;
        s.shadows = shadows;
        s.transparent_background = alpha;
        s.adaptive = adaptive;
        s.threads = threads;
        s.validate();
        const geom::View v = geom::parse_view(view);
        const geom::Projection p = geom::parse_projection(projection);
        const bool has_camera = !camera.is_none();
        Camera cam = has_camera ? py::cast<Camera>(camera) : Camera(vec3(0, -1, 0), vec3(0.0), vec3(0, 0, 1));
        geom::Image img;
        geom::Mesh mesh;
        try {
          const geom::Solid solid = py::cast<geom::Solid>(obj);
          py::gil_scoped_release release;
          img = has_camera ? geom::render(solid, cam, s) : geom::render(solid, s, v, p);
          return to_array(img);
        } catch (const py::cast_error&) {
        }
        if (!as_mesh(obj, mesh))
          throw py::type_error("render: expected a Mesh, a Solid, an object with vertices and faces, or a "
                               "(vertices, faces) pair, got " + std::string(py::str(py::type::of(obj))));
        {
          py::gil_scoped_release release;
          img = has_camera ? geom::render(mesh, cam, s) : geom::render(mesh, s, v, p);
        }
        return to_array(img);
      },
      py::arg("obj"), py::arg("width") = 800, py::arg("height") = 600, py::arg("view") = "iso",
      py::arg("projection") = "perspective", py::arg("samples") = 4, py::arg("filter") = "lanczos3",
      py::arg("background") = py::make_tuple(1.0, 1.0, 1.0), py::arg("lights") = py::none(),
      py::arg("wireframe") = false, py::kw_only(), py::arg("camera") = py::none(), py::arg("jitter") = false,
      py::arg("shading") = "phong", py::arg("color") = py::none(), py::arg("cull_back_faces") = false,
      py::arg("ground_shadow") = false, py::arg("shadows") = true, py::arg("alpha") = false,
      py::arg("adaptive") = true, py::arg("threads") = 0,
      R"doc(Preview picture of a mesh (rasterized) or a solid (ray cast) as an (H, W, 3) uint8 array
((H, W, 4) with alpha=True: the alpha channel is coverage).

obj: a libgeom Mesh or Solid, an object with `vertices` (n, 3) and `faces` (m, 3)
  (e.g. trimesh.Trimesh), or a (vertices, faces) pair.
view: front, back, left, right (side), top, bottom, iso, three-quarter; ignored with camera=.
projection: "perspective" or "orthographic"; ignored with camera=.
samples: k for k×k samples per pixel (1..16); jitter=True: stratified random positions.
filter: box, tent, catmull-rom, mitchell, lanczos3 (reconstruction filter).
background, color: sRGB values in [0, 1].
lights: None (a key and a fill light that follow the camera) or a list of dicts
  {"type": "directional" | "point", "direction" | "position": (x, y, z), "intensity": 1.0,
   "color": (r, g, b), "space": "world" | "camera"}.
wireframe: draw the triangle edges over the shading (meshes).
shading: "phong" (interpolated normals) or "flat". cull_back_faces: for closed meshes only.
ground_shadow: shadow of the first light on the plane below the object.
shadows: hard shadows by shadow rays (solids). adaptive: solids: supersample only pixels
  that differ from a neighbour. threads: 0 for all cores; the picture does not depend on it.)doc");

  m.def(
      "save_image",
      [](py::object image, const std::string& path) {
        int w = 0, h = 0, c = 0;
        std::string ext = lower(path.substr(path.find_last_of('.') == std::string::npos ? path.size()
                                                                                         : path.find_last_of('.')));
        if (ext != ".png" && ext != ".ppm")
          throw py::value_error("save_image: path must end in .png or .ppm, got '" + path + "'");
        const auto bytes = image_bytes(image, w, h, c, ext == ".png");
        py::gil_scoped_release release;
        if (ext == ".png") {
          geom::write_png(bytes, w, h, c, path);
        } else {
          if (c != 3) {
            py::gil_scoped_acquire acquire;
            throw py::value_error("save_image: PPM holds RGB only; expected shape (H, W, 3), got " +
                                  std::to_string(h) + "x" + std::to_string(w) + "x" + std::to_string(c));
          }
          geom::write_ppm(bytes, w, h, path);
        }
      },
      py::arg("image"), py::arg("path"),
      "Write an (H, W, 3) or (H, W, 4) uint8 image (floats in [0, 1] are scaled by 255; a PNG may "
      "also be (H, W) gray) as PNG or binary PPM (P6), chosen by the extension. Atomic: a temporary "
      "file in the target folder is renamed over the path.");

  m.def(
      "resize_image",
      [](py::object image, int width, int height, const std::string& filter) {
        int w = 0, h = 0, c = 0;
        const auto bytes = image_bytes(image, w, h, c, false);
        const geom::FilterKind f = geom::parse_filter(filter);
        geom::Image out;
        {
          py::gil_scoped_release release;
          out = geom::resize(geom::Image::from_bytes(bytes, w, h, c), width, height, f);
        }
        return to_array(out);
      },
      py::arg("image"), py::arg("width"), py::arg("height"), py::arg("filter") = "lanczos3",
      "Resample an (H, W, 3|4) uint8 sRGB image to height × width in linear light with one of the "
      "reconstruction filters (box, tent, catmull-rom, mitchell, lanczos3).");
}
