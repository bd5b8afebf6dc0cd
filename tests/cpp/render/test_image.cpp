#include <geom/render/image.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "support/test_support.hpp"

using geom::ColorEncoding;
using geom::Image;
using geom::vec4;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("libgeom_render_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::vector<unsigned char> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

int files_in(const fs::path& dir) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace

TEST_CASE("Image: construction, fill and pixel access", "[render]") {
  Image img(4, 3, 4, vec4(0.25, 0.5, 0.75, 0.5));
  CHECK(img.width() == 4);
  CHECK(img.height() == 3);
  CHECK(img.channels() == 4);
  CHECK(img.data().size() == 48);
  CHECK(img.at(3, 2) == vec4(0.25, 0.5, 0.75, 0.5));
  img.set(1, 2, vec4(1, 0, 0, 1));
  CHECK(img.at(1, 2) == vec4(1, 0, 0, 1));
  // Row-major from the top-left, channels interleaved.
  CHECK(img.data()[(2 * 4 + 1) * 4 + 0] == 1.0f);
  const Image rgb = img.with_channels(3);
  CHECK(rgb.channels() == 3);
  CHECK(rgb.at(1, 2) == vec4(1, 0, 0, 1));
  CHECK(rgb.with_channels(4).at(0, 0) == vec4(0.25, 0.5, 0.75, 1.0));
  CHECK(Image().empty());
}

TEST_CASE("Image: invalid arguments are rejected with a message", "[render]") {
  CHECK_GEOM_ERROR(Image(0, 3), InvalidArgument, "size must be at least 1x1");
  CHECK_GEOM_ERROR(Image(3, -1), InvalidArgument, "got 3x-1");
  CHECK_GEOM_ERROR(Image(3, 3, 2), InvalidArgument, "channels must be in [3, 4] (got 2)");
  const Image img(2, 2);
  CHECK_GEOM_ERROR((void)img.at(2, 0), DomainError, "pixel (2, 0) outside the 2x2 image");
  Image m(2, 2);
  CHECK_GEOM_ERROR(m.set(0, -1, vec4(0)), DomainError, "pixel (0, -1) outside");
  CHECK_GEOM_ERROR((void)img.with_channels(5), InvalidArgument, "channels must be 3 or 4 (got 5)");
  const std::vector<std::uint8_t> few(5);
  CHECK_GEOM_ERROR((void)Image::from_bytes(few, 2, 2, 3), InvalidArgument,
                   "expected width*height*channels = 12 bytes for 2x2x3, got 5");
}

TEST_CASE("Image: sRGB transfer curve", "[render]") {
  // Reference values of the IEC 61966-2-1 curve.
  CHECK(geom::srgb_encode(0.0) == 0.0);
  CHECK(geom::srgb_encode(1.0) == 1.0);
  CHECK(geom::srgb_encode(0.5) == Approx(0.73535698305).epsilon(1e-9));
  CHECK(geom::srgb_encode(0.002) == Approx(0.02584).epsilon(1e-9));
  for (double x : test::linspace(0.0, 1.0, 101))
    CHECK(geom::srgb_decode(geom::srgb_encode(x)) == Approx(x).margin(1e-12));
}

TEST_CASE("Image: 8-bit conversion round trip", "[render]") {
  std::vector<std::uint8_t> bytes(5 * 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>((i * 37) % 256);
  for (auto enc : {ColorEncoding::Srgb, ColorEncoding::Linear}) {
    const Image img = Image::from_bytes(bytes, 5, 3, 4, enc);
    CHECK(img.to_bytes(enc) == bytes);
  }
  Image img(1, 1, 4, vec4(2.0, -1.0, 0.5, 0.5));
  const auto b = img.to_bytes(ColorEncoding::Srgb);
  CHECK(b[0] == 255);  // clamped
  CHECK(b[1] == 0);
  CHECK(b[2] == 188);  // 255 * 0.7353569... = 187.5 -> 188
  CHECK(b[3] == 128);  // alpha stays linear
}

TEST_CASE("write_ppm: P6 layout exactly", "[render]") {
  Image img(4, 3, 3, vec4(0, 0, 0, 1));
  img.set(0, 0, vec4(1, 0, 0, 1));
  img.set(3, 2, vec4(0, 0, 1, 1));
  img.set(1, 0, vec4(0.5, 0.5, 0.5, 1));
  const fs::path p = scratch("a.ppm");
  geom::write_ppm(img, p.string());
  const auto f = slurp(p);
  const std::string header = "P6\n4 3\n255\n";
  REQUIRE(f.size() == header.size() + 4 * 3 * 3);
  CHECK(std::string(f.begin(), f.begin() + static_cast<long>(header.size())) == header);
  const auto* px = f.data() + header.size();
  CHECK((px[0] == 255 && px[1] == 0 && px[2] == 0));         // top-left first
  CHECK((px[3] == 188 && px[4] == 188 && px[5] == 188));     // then to the right
  CHECK((px[33] == 0 && px[34] == 0 && px[35] == 255));      // bottom-right last
  const Image back = geom::read_ppm(p.string());
  CHECK(back.width() == 4);
  CHECK(back.height() == 3);
  CHECK(back.to_bytes() == img.to_bytes());
  // RGBA input: the alpha is dropped.
  geom::write_ppm(Image(2, 1, 4, vec4(1, 1, 1, 0.2)), p.string());
  CHECK(slurp(p).size() == std::string("P6\n2 1\n255\n").size() + 6);
}

TEST_CASE("write_png: PNG signature and atomic replacement", "[render]") {
  const fs::path p = scratch("b.png");
  { std::ofstream(p) << "old contents"; }
  geom::write_png(Image(8, 6, 4, vec4(0.2, 0.4, 0.6, 1.0)), p.string());
  const auto f = slurp(p);
  const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  REQUIRE(f.size() > 8);
  CHECK(std::equal(sig, sig + 8, f.begin()));
  // IHDR: width 8, height 6, bit depth 8, color type 6 (RGBA).
  CHECK(f[16 + 3] == 8);
  CHECK(f[20 + 3] == 6);
  CHECK(f[24] == 8);
  CHECK(f[25] == 6);
  geom::write_png(Image(8, 6, 3), p.string());
  CHECK(slurp(p)[25] == 2);  // RGB
  // Only the target is left in the folder: no temporary files.
  CHECK(files_in(p.parent_path()) >= 1);
  for (const auto& e : fs::directory_iterator(p.parent_path()))
    CHECK(e.path().string().find(".tmp-") == std::string::npos);
}

TEST_CASE("write_png, write_ppm: errors for unwritable paths and bad input", "[render]") {
  const std::string missing = "/nonexistent-libgeom-dir/x.png";
  CHECK_GEOM_ERROR(geom::write_png(Image(2, 2), missing), Io,
                   "write_png: cannot write '/nonexistent-libgeom-dir/x.png' (cannot create temporary file");
  CHECK_GEOM_ERROR(geom::write_ppm(Image(2, 2), "/nonexistent-libgeom-dir/x.ppm"), Io,
                   "write_ppm: cannot write '/nonexistent-libgeom-dir/x.ppm'");
  const fs::path dir = scratch("subdir");
  fs::create_directories(dir);
  CHECK_GEOM_ERROR(geom::write_png(Image(2, 2), dir.string()), Io, "target is a directory");
  CHECK_GEOM_ERROR(geom::write_png(Image(2, 2), ""), Io, "empty path");
  CHECK_GEOM_ERROR(geom::write_png(Image(), "x.png"), InvalidArgument, "image must not be empty");
  CHECK_GEOM_ERROR(geom::write_ppm(Image(), "x.ppm"), InvalidArgument, "image must not be empty");
  const std::vector<std::uint8_t> bytes(10);
  CHECK_GEOM_ERROR(geom::write_png(bytes, 2, 2, 3, "x.png"), InvalidArgument,
                   "expected width*height*channels = 12 bytes");
  CHECK_GEOM_ERROR(geom::write_png(bytes, 2, 2, 5, "x.png"), InvalidArgument, "channels must be in [1, 4]");
  CHECK_GEOM_ERROR(geom::write_ppm(bytes, 2, 2, "x.ppm"), InvalidArgument, "expected width*height*channels = 12");
}

TEST_CASE("read_ppm: rejects malformed files", "[render]") {
  const fs::path p = scratch("bad.ppm");
  { std::ofstream(p, std::ios::binary) << "P3\n1 1\n255\n1 2 3\n"; }
  CHECK_GEOM_ERROR((void)geom::read_ppm(p.string()), Io, "magic number is not P6");
  { std::ofstream(p, std::ios::binary) << "P6\n# comment\n2 1\n65535\n"; }
  CHECK_GEOM_ERROR((void)geom::read_ppm(p.string()), Io, "max value 65535 is not 255");
  { std::ofstream(p, std::ios::binary) << "P6\n2 1\n255\nabc"; }
  CHECK_GEOM_ERROR((void)geom::read_ppm(p.string()), Io, "expected 6 pixel bytes, found 3");
  { std::ofstream(p, std::ios::binary) << "P6\n# c\n1 1\n255\nabc"; }
  CHECK(geom::read_ppm(p.string()).width() == 1);
  CHECK_GEOM_ERROR((void)geom::read_ppm("/nonexistent-libgeom-dir/x.ppm"), Io, "cannot open");
}
