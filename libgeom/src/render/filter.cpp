#include <geom/render/filter.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <geom/core/error.hpp>

namespace geom {

namespace {

double sinc(double x) noexcept {
  if (std::fabs(x) < 1e-8) return 1.0;
  const double px = std::numbers::pi * x;
  return std::sin(px) / px;
}

double lanczos3_raw(double x) noexcept {
  return std::fabs(x) < 3.0 ? sinc(x) * sinc(x / 3.0) : 0.0;
}

// The windowed sinc does not integrate exactly to one (about 0.99706); the
// kernel is divided by its integral (composite Simpson, 6000 panels, error
// far below 1e-12) so that a constant image stays constant under resizing
// without relying on the discrete normalisation alone.
double lanczos3_scale() noexcept {
  static const double scale = [] {
    const int n = 6000;
    const double h = 6.0 / n;
    double s = lanczos3_raw(-3.0) + lanczos3_raw(3.0);
    for (int i = 1; i < n; ++i) s += (i % 2 ? 4.0 : 2.0) * lanczos3_raw(-3.0 + i * h);
    return 1.0 / (s * h / 3.0);
  }();
  return scale;
}

double mitchell_netravali(double x, double b, double c) noexcept {
  x = std::fabs(x);
  if (x < 1.0)
    return ((12 - 9 * b - 6 * c) * x * x * x + (-18 + 12 * b + 6 * c) * x * x + (6 - 2 * b)) / 6.0;
  if (x < 2.0)
    return ((-b - 6 * c) * x * x * x + (6 * b + 30 * c) * x * x + (-12 * b - 48 * c) * x +
            (8 * b + 24 * c)) /
           6.0;
  return 0.0;
}

std::uint64_t splitmix(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double unit(std::uint64_t bits) noexcept { return static_cast<double>(bits >> 11) * 0x1p-53; }

void check_image_size(const char* who, int width, int height) {
  if (width < 1 || height < 1 || static_cast<long long>(width) * height > (1LL << 28))
    throw Error(ErrorCode::InvalidArgument,
                std::string(who) + ": size must be at least 1x1 and at most 2^28 pixels (got " +
                    std::to_string(width) + "x" + std::to_string(height) + ")");
}

void check_channels(const char* who, int channels) {
  if (channels != 3 && channels != 4)
    throw Error(ErrorCode::InvalidArgument, std::string(who) + ": channels must be 3 or 4 (got " +
                                                std::to_string(channels) + ")");
}

// Weights of one output coordinate over a contiguous run of inputs.
struct Taps {
  std::vector<int> first;       // first input index per output
  std::vector<int> count;       // number of inputs per output
  std::vector<float> weights;   // normalised, `stride` per output
  int stride = 0;
};

// Output o (centre at (o + 1/2) * out_step in a common unit) from inputs
// i with centres in_pos(i) = (i + in_offset) * in_step; kernel scaled by `scale`.
Taps make_taps(int outputs, int inputs, double out_step, double in_step, double in_offset,
               FilterKind filter, double scale) {
  Taps t;
  const double radius = filter_radius(filter) * scale;
  t.stride = static_cast<int>(std::ceil(2.0 * radius / in_step)) + 2;
  t.first.resize(static_cast<std::size_t>(outputs));
  t.count.resize(static_cast<std::size_t>(outputs));
  t.weights.assign(static_cast<std::size_t>(outputs) * static_cast<std::size_t>(t.stride), 0.0f);
  for (int o = 0; o < outputs; ++o) {
    const double c = (o + 0.5) * out_step;
    int lo = static_cast<int>(std::floor((c - radius) / in_step - in_offset));
    int hi = static_cast<int>(std::ceil((c + radius) / in_step - in_offset));
    lo = std::max(lo, 0);
    hi = std::min(hi, inputs - 1);
    std::vector<double> w;
    double sum = 0.0;
    int first = -1;
    for (int i = lo; i <= hi; ++i) {
      const double v = filter_weight(filter, ((i + in_offset) * in_step - c) / scale);
      if (first < 0 && v == 0.0) continue;
      if (first < 0) first = i;
      w.push_back(v);
      sum += v;
    }
    while (!w.empty() && w.back() == 0.0) w.pop_back();
    if (first < 0 || std::fabs(sum) < 1e-12) {
      // No input under the kernel (cannot happen for the sizes allowed, but
      // keep the output defined): take the nearest input.
      first = std::clamp(static_cast<int>(c / in_step - in_offset), 0, inputs - 1);
      w.assign(1, 1.0);
      sum = 1.0;
    }
    LIBGEOM_ASSERT(static_cast<int>(w.size()) <= t.stride, "filter tap overflow");
    t.first[static_cast<std::size_t>(o)] = first;
    t.count[static_cast<std::size_t>(o)] = static_cast<int>(w.size());
    for (std::size_t j = 0; j < w.size(); ++j)
      t.weights[static_cast<std::size_t>(o) * static_cast<std::size_t>(t.stride) + j] =
          static_cast<float>(w[j] / sum);
  }
  return t;
}

// Separable filtering of a `in_w` × `in_h` buffer with `nc` floats per
// element to `out_w` × `out_h` with output `out_c` channels (copying the
// first min(nc, out_c) channels; a missing alpha becomes 1).
Image separable(std::span<const float> in, int in_w, int in_h, int nc, const Taps& tx,
                const Taps& ty, int out_w, int out_h, int out_c) {
  // Horizontal pass: in_h rows of out_w elements.
  std::vector<float> mid(static_cast<std::size_t>(in_h) * static_cast<std::size_t>(out_w) *
                         static_cast<std::size_t>(nc));
  tbb::parallel_for(tbb::blocked_range<int>(0, in_h, 16), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      const float* row = in.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(in_w) * static_cast<std::size_t>(nc);
      float* out = mid.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(out_w) * static_cast<std::size_t>(nc);
      for (int x = 0; x < out_w; ++x) {
        const float* w = tx.weights.data() + static_cast<std::size_t>(x) * static_cast<std::size_t>(tx.stride);
        const float* src = row + static_cast<std::size_t>(tx.first[static_cast<std::size_t>(x)]) * static_cast<std::size_t>(nc);
        const int n = tx.count[static_cast<std::size_t>(x)];
        if (nc == 4) {  // the supersample buffers: a fixed width vectorizes
          float a0 = 0, a1 = 0, a2 = 0, a3 = 0;
          for (int j = 0; j < n; ++j) {
            const float wj = w[j];
            const float* q = src + j * 4;
            a0 += wj * q[0];
            a1 += wj * q[1];
            a2 += wj * q[2];
            a3 += wj * q[3];
          }
          out[x * 4 + 0] = a0;
          out[x * 4 + 1] = a1;
          out[x * 4 + 2] = a2;
          out[x * 4 + 3] = a3;
          continue;
        }
        float acc[4] = {0, 0, 0, 0};
        for (int j = 0; j < n; ++j)
          for (int c = 0; c < nc; ++c) acc[c] += w[j] * src[j * nc + c];
        for (int c = 0; c < nc; ++c) out[x * nc + c] = acc[c];
      }
    }
  });
  Image result(out_w, out_h, out_c);
  std::span<float> dst = result.data();
  tbb::parallel_for(tbb::blocked_range<int>(0, out_h, 8), [&](const tbb::blocked_range<int>& r) {
    std::vector<float> acc(static_cast<std::size_t>(out_w) * static_cast<std::size_t>(nc));
    for (int y = r.begin(); y < r.end(); ++y) {
      std::fill(acc.begin(), acc.end(), 0.0f);
      const float* w = ty.weights.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(ty.stride);
      const int n = ty.count[static_cast<std::size_t>(y)];
      const int first = ty.first[static_cast<std::size_t>(y)];
      for (int j = 0; j < n; ++j) {
        const float* src = mid.data() + static_cast<std::size_t>(first + j) * static_cast<std::size_t>(out_w) * static_cast<std::size_t>(nc);
        const float wj = w[j];
        for (std::size_t i = 0; i < acc.size(); ++i) acc[i] += wj * src[i];
      }
      float* out = dst.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(out_w) * static_cast<std::size_t>(out_c);
      for (int x = 0; x < out_w; ++x)
        for (int c = 0; c < out_c; ++c)
          out[x * out_c + c] = c < nc ? acc[static_cast<std::size_t>(x * nc + c)] : 1.0f;
    }
  });
  return result;
}

}  // namespace

std::string_view to_string(FilterKind kind) noexcept {
  switch (kind) {
    case FilterKind::Box: return "box";
    case FilterKind::Tent: return "tent";
    case FilterKind::CatmullRom: return "catmull-rom";
    case FilterKind::Mitchell: return "mitchell";
    case FilterKind::Lanczos3: return "lanczos3";
  }
  return "?";
}

FilterKind parse_filter(std::string_view name) {
  std::string s;
  for (char ch : name) s += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  if (s == "box") return FilterKind::Box;
  if (s == "tent" || s == "triangle") return FilterKind::Tent;
  if (s == "catmull-rom" || s == "catmull_rom" || s == "catmullrom") return FilterKind::CatmullRom;
  if (s == "mitchell") return FilterKind::Mitchell;
  if (s == "lanczos3" || s == "lanczos") return FilterKind::Lanczos3;
  throw Error(ErrorCode::InvalidArgument,
              "parse_filter: unknown filter '" + std::string(name) +
                  "' (expected box, tent, catmull-rom, mitchell or lanczos3)");
}

double filter_radius(FilterKind kind) noexcept {
  switch (kind) {
    case FilterKind::Box: return 0.5;
    case FilterKind::Tent: return 1.0;
    case FilterKind::CatmullRom:
    case FilterKind::Mitchell: return 2.0;
    case FilterKind::Lanczos3: return 3.0;
  }
  return 0.0;
}

double filter_weight(FilterKind kind, double x) noexcept {
  switch (kind) {
    case FilterKind::Box: return x >= -0.5 && x < 0.5 ? 1.0 : 0.0;
    case FilterKind::Tent: return std::max(0.0, 1.0 - std::fabs(x));
    case FilterKind::CatmullRom: return mitchell_netravali(x, 0.0, 0.5);
    case FilterKind::Mitchell: return mitchell_netravali(x, 1.0 / 3.0, 1.0 / 3.0);
    case FilterKind::Lanczos3: return lanczos3_raw(x) * lanczos3_scale();
  }
  return 0.0;
}

void SamplePattern::validate() const {
  if (k < 1 || k > 16)
    throw Error(ErrorCode::InvalidArgument,
                "SamplePattern: samples per axis k must be in [1, 16] (got " + std::to_string(k) + ")");
}

vec2 SamplePattern::position(long long sx, long long sy) const noexcept {
  double jx = 0.5, jy = 0.5;
  if (layout == SampleLayout::Jittered) {
    const std::uint64_t h = splitmix(splitmix(seed ^ (static_cast<std::uint64_t>(sx) * 0x100000001B3ull)) ^
                                     static_cast<std::uint64_t>(sy));
    jx = unit(h);
    jy = unit(splitmix(h));
  }
  return {(static_cast<double>(sx) + jx) / k, (static_cast<double>(sy) + jy) / k};
}

Image reconstruct(std::span<const float> samples, int width, int height,
                  const SamplePattern& pattern, FilterKind filter, int channels) {
  check_image_size("reconstruct", width, height);
  check_channels("reconstruct", channels);
  pattern.validate();
  const int k = pattern.k;
  const std::size_t sw = static_cast<std::size_t>(width) * static_cast<std::size_t>(k);
  const std::size_t sh = static_cast<std::size_t>(height) * static_cast<std::size_t>(k);
  if (samples.size() != sw * sh * 4)
    throw Error(ErrorCode::InvalidArgument,
                "reconstruct: expected (width*k)*(height*k)*4 = " + std::to_string(sw * sh * 4) +
                    " floats for " + std::to_string(width) + "x" + std::to_string(height) +
                    " pixels with k=" + std::to_string(k) + ", got " + std::to_string(samples.size()));
  if (pattern.layout == SampleLayout::Regular) {
    // Sample centres at (i + 1/2) / k pixels, output centres at o + 1/2.
    const Taps tx = make_taps(width, static_cast<int>(sw), 1.0, 1.0 / k, 0.5, filter, 1.0);
    const Taps ty = make_taps(height, static_cast<int>(sh), 1.0, 1.0 / k, 0.5, filter, 1.0);
    return separable(samples, static_cast<int>(sw), static_cast<int>(sh), 4, tx, ty, width,
                     height, channels);
  }
  Image result(width, height, channels);
  std::span<float> dst = result.data();
  const double radius = filter_radius(filter);
  // Each sample is weighed for every pixel within the radius (lanczos3 with
  // k = 4: 625 per pixel): the windowed sinc from a table (linear
  // interpolation, 16384 steps over [0, 3]: within 1e-7 of it; the weights
  // are normalised by their sum, so a constant still stays constant), the
  // others (polynomials and steps) exactly.
  constexpr int kSteps = 16384;
  std::vector<double> table;
  if (filter == FilterKind::Lanczos3) {
    table.resize(kSteps + 2);
    for (int i = 0; i <= kSteps + 1; ++i) table[static_cast<std::size_t>(i)] = filter_weight(filter, 3.0 * i / kSteps);
  }
  const auto weight = [&](double x) {
    if (table.empty()) return filter_weight(filter, x);
    const double u = std::fabs(x) * (kSteps / 3.0);
    if (!(u < kSteps)) return 0.0;
    const auto i = static_cast<std::size_t>(u);
    const double f = u - static_cast<double>(i);
    return table[i] + f * (table[i + 1] - table[i]);
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, height, 4), [&](const tbb::blocked_range<int>& r) {
    // The sample positions of the rows this block reads, computed once (each
    // is read for about (2 radius)^2 pixels).
    const long long by0 = std::max(0LL, static_cast<long long>(std::floor((r.begin() + 0.5 - radius) * k)));
    const long long by1 =
        std::min(static_cast<long long>(sh) - 1, static_cast<long long>(std::ceil((r.end() - 0.5 + radius) * k)));
    std::vector<vec2> pos(static_cast<std::size_t>(by1 - by0 + 1) * sw);
    for (long long sy = by0; sy <= by1; ++sy)
      for (std::size_t sx = 0; sx < sw; ++sx)
        pos[static_cast<std::size_t>(sy - by0) * sw + sx] = pattern.position(static_cast<long long>(sx), sy);
    for (int y = r.begin(); y < r.end(); ++y)
      for (int x = 0; x < width; ++x) {
        const double cx = x + 0.5, cy = y + 0.5;
        // Jittered sample (sx, sy) lies in [sx, sx+1)/k: scan the sub-cells
        // that can reach within `radius` of the centre.
        const long long x0 = std::max(0LL, static_cast<long long>(std::floor((cx - radius) * k)));
        const long long x1 = std::min(static_cast<long long>(sw) - 1, static_cast<long long>(std::ceil((cx + radius) * k)));
        const long long y0 = std::max(0LL, static_cast<long long>(std::floor((cy - radius) * k)));
        const long long y1 = std::min(static_cast<long long>(sh) - 1, static_cast<long long>(std::ceil((cy + radius) * k)));
        double acc[4] = {0, 0, 0, 0};
        double wsum = 0.0;
        for (long long sy = y0; sy <= y1; ++sy)
          for (long long sx = x0; sx <= x1; ++sx) {
            const vec2 p = pos[static_cast<std::size_t>(sy - by0) * sw + static_cast<std::size_t>(sx)];
            const double wy = weight(p.y - cy);
            if (wy == 0.0) continue;
            const double w = weight(p.x - cx) * wy;
            if (w == 0.0) continue;
            const float* s = samples.data() + (static_cast<std::size_t>(sy) * sw + static_cast<std::size_t>(sx)) * 4;
            for (int c = 0; c < 4; ++c) acc[c] += w * s[c];
            wsum += w;
          }
        float* out = dst.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * static_cast<std::size_t>(channels);
        for (int c = 0; c < channels; ++c)
          out[c] = std::fabs(wsum) > 1e-12 ? static_cast<float>(acc[c] / wsum) : 0.0f;
      }
  });
  return result;
}

Image supersample(const std::function<vec4(const vec2&)>& scene, int width, int height,
                  const SamplePattern& pattern, FilterKind filter, int channels) {
  check_image_size("supersample", width, height);
  check_channels("supersample", channels);
  pattern.validate();
  const long long sw = static_cast<long long>(width) * pattern.k;
  const long long sh = static_cast<long long>(height) * pattern.k;
  std::vector<float> samples(static_cast<std::size_t>(sw * sh * 4));
  tbb::parallel_for(tbb::blocked_range<long long>(0, sh, 8), [&](const tbb::blocked_range<long long>& r) {
    for (long long sy = r.begin(); sy < r.end(); ++sy)
      for (long long sx = 0; sx < sw; ++sx) {
        const vec4 c = scene(pattern.position(sx, sy));
        float* s = samples.data() + static_cast<std::size_t>(sy * sw + sx) * 4;
        for (int i = 0; i < 4; ++i) s[i] = static_cast<float>(c[i]);
      }
  });
  return reconstruct(samples, width, height, pattern, filter, channels);
}

Image resize(const Image& image, int width, int height, FilterKind filter) {
  if (image.empty())
    throw Error(ErrorCode::InvalidArgument, "resize: image must not be empty (got 0x0)");
  check_image_size("resize", width, height);
  // Common unit: output pixels. Input pixel i has its centre at (i + 1/2) * sx.
  const double sx = static_cast<double>(width) / image.width();
  const double sy = static_cast<double>(height) / image.height();
  // Kernel in output pixels; when enlarging, widen it to one input pixel.
  const Taps tx = make_taps(width, image.width(), 1.0, sx, 0.5, filter, std::max(1.0, sx));
  const Taps ty = make_taps(height, image.height(), 1.0, sy, 0.5, filter, std::max(1.0, sy));
  return separable(image.data(), image.width(), image.height(), image.channels(), tx, ty, width,
                   height, image.channels());
}

}  // namespace geom
