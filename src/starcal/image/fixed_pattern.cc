#include "starcal/image/fixed_pattern.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "starcal/core/error.h"
#include "starcal/image/image_io.h"

namespace starcal::image {

Image ReadDarkFrame(const std::string& path, int width_px, int height_px, const ReadOptions& options) {
  const Image read = ReadImage(path, options);
  if (read.width_px() != width_px || read.height_px() != height_px)
    throw InputError(path, "dark frame is " + std::to_string(read.width_px()) + " x " +
                               std::to_string(read.height_px()) + " px, the camera " + std::to_string(width_px) +
                               " x " + std::to_string(height_px));
  Image dark(width_px, height_px, PixelFormat::kFloat32);
  long long non_finite = 0;
  for (int y = 0; y < height_px; ++y) {
    float* out = dark.f32_row(y);
    for (int x = 0; x < width_px; ++x) {
      out[x] = static_cast<float>(read.at(x, y));
      non_finite += !std::isfinite(out[x]);
    }
  }
  if (non_finite > 0)
    throw InputError(path, "dark frame has " + std::to_string(non_finite) + " non-finite pixels (NaN or Inf)");
  dark.metadata() = read.metadata();
  return dark;
}

Image SubtractFixedPattern(const Image& frame, const Image& pattern, const std::string& what) {
  if (pattern.format() != PixelFormat::kFloat32 || pattern.width_px() != frame.width_px() ||
      pattern.height_px() != frame.height_px())
    throw OptionsError("SubtractFixedPattern: the pattern must be a float32 image of the frame's size");
  const int width = frame.width_px(), height = frame.height_px();
  const double saturation = frame.saturation_adu();
  // Raw values at or above this are saturated (detection's test: >= saturation - 0.5).
  const float saturated_from = static_cast<float>(saturation - 0.5);
  const float cap = std::isfinite(saturation) ? static_cast<float>(saturation - 1.0) : std::numeric_limits<float>::max();
  Image out(width, height, PixelFormat::kFloat32);
  for (int y = 0; y < height; ++y) {
    const float* p = pattern.f32_row(y);
    float* o = out.f32_row(y);
    if (frame.is_integer()) {
      const uint16_t* in = frame.u16_row(y);
      for (int x = 0; x < width; ++x) {
        const float raw = in[x];
        o[x] = raw >= saturated_from ? raw : std::min(raw - p[x], cap);
      }
    } else {
      const float* in = frame.f32_row(y);
      for (int x = 0; x < width; ++x) {
        const float raw = in[x];  // NaN stays NaN (both comparisons false, NaN - p is NaN)
        o[x] = raw >= saturated_from ? raw : std::isfinite(raw) ? std::min(raw - p[x], cap) : raw;
      }
    }
  }
  out.metadata() = frame.metadata();
  if (std::isfinite(saturation)) out.metadata()["SATURATE"] = std::to_string(saturation);
  out.metadata()["FIXED_PATTERN"] = what;
  return out;
}

namespace {

template <typename T>
void MedianOfBandsImpl(const std::vector<const T*>& bands, size_t count, float* out) {
  const size_t k = bands.size();
  std::vector<float> values(k);
  for (size_t i = 0; i < count; ++i) {
    size_t n = 0;
    for (size_t b = 0; b < k; ++b) {
      const float v = static_cast<float>(bands[b][i]);
      if (std::isfinite(v)) values[n++] = v;
    }
    if (n == 0) {
      out[i] = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    const size_t half = n / 2;
    std::nth_element(values.begin(), values.begin() + half, values.begin() + n);
    float m = values[half];
    if (n % 2 == 0) m = 0.5f * (m + *std::max_element(values.begin(), values.begin() + half));
    out[i] = m;
  }
}

}  // namespace

void MedianOfBands(const std::vector<const uint16_t*>& bands, size_t count, float* out) {
  MedianOfBandsImpl(bands, count, out);
}
void MedianOfBands(const std::vector<const float*>& bands, size_t count, float* out) {
  MedianOfBandsImpl(bands, count, out);
}

double SpatialMedian(const Image& image) {
  const long long pixels = static_cast<long long>(image.width_px()) * image.height_px();
  const int step = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(pixels) / 1e6))));
  std::vector<float> samples;
  samples.reserve(static_cast<size_t>(pixels / (static_cast<long long>(step) * step) + image.width_px() + 1));
  for (int y = 0; y < image.height_px(); y += step)
    for (int x = 0; x < image.width_px(); x += step) {
      const double v = image.at(x, y);
      if (std::isfinite(v)) samples.push_back(static_cast<float>(v));
    }
  if (samples.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t half = samples.size() / 2;
  std::nth_element(samples.begin(), samples.begin() + half, samples.end());
  return samples[half];
}

}  // namespace starcal::image
