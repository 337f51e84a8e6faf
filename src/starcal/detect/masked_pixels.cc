#include "starcal/detect/masked_pixels.h"

#include <algorithm>
#include <cstring>
#include <vector>

namespace starcal::detect {
namespace {

// The median of the frame's unmasked pixels from ~1M samples (every step-th pixel).
double UnmaskedMedian(const image::Image& image, const image::PixelMask& mask) {
  const long long n = static_cast<long long>(image.width_px()) * image.height_px();
  const long long step = std::max(1LL, n / (1 << 20));
  std::vector<double> sample;
  for (long long i = 0; i < n; i += step) {
    const int x = static_cast<int>(i % image.width_px()), y = static_cast<int>(i / image.width_px());
    if (!mask.at(x, y)) sample.push_back(image.at(x, y));
  }
  if (sample.empty()) return 0.0;
  std::nth_element(sample.begin(), sample.begin() + sample.size() / 2, sample.end());
  return sample[sample.size() / 2];
}

}  // namespace

void FillMaskedPixelsInPlace(const image::PixelMask& mask, image::Image* image) {
  const int width = image->width_px(), height = image->height_px();
  double frame_median = 0.0;
  bool frame_median_known = false;
  std::vector<double> near;
  // Only unmasked pixels are read, so the values written never feed another masked pixel.
  for (const auto& [x, y] : mask.Pixels()) {
    near.clear();
    for (int v = std::max(0, y - 2); v <= std::min(height - 1, y + 2); ++v)
      for (int u = std::max(0, x - 2); u <= std::min(width - 1, x + 2); ++u)
        if (!mask.at(u, v)) near.push_back(image->at(u, v));
    double value;
    if (near.size() >= 3) {
      std::nth_element(near.begin(), near.begin() + near.size() / 2, near.end());
      value = near[near.size() / 2];
    } else {
      if (!frame_median_known) {
        frame_median = UnmaskedMedian(*image, mask);
        frame_median_known = true;
      }
      value = frame_median;
    }
    image->set(x, y, value);
  }
}

image::Image FillMaskedPixels(const image::Image& image, const image::PixelMask& mask) {
  const int width = image.width_px(), height = image.height_px();
  // An owning image is copied in one pass; a view's pixels are copied into a new image.
  image::Image out = image.is_view() ? image::Image(width, height, image.format()) : image;
  if (image.is_view()) {
    for (int y = 0; y < height; ++y) {
      if (image.is_integer()) {
        std::memcpy(out.u16_row(y), image.u16_row(y), width * sizeof(uint16_t));
      } else {
        std::memcpy(out.f32_row(y), image.f32_row(y), width * sizeof(float));
      }
    }
    out.metadata() = image.metadata();
  }
  FillMaskedPixelsInPlace(mask, &out);
  return out;
}

}  // namespace starcal::detect
