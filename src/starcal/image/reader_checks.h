#pragma once
// Internal helpers shared by the image readers (not part of the public API).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "starcal/core/error.h"
#include "starcal/image/image.h"
#include "starcal/image/image_budget.h"

namespace starcal::image::internal {

// Throws InputError unless the image fits the budget of image.h; `decoder_bytes_per_pixel`
// is what the reader allocates per pixel besides the Image (0 when it decodes in place).
inline void CheckImageSize(const std::string& path, long long width, long long height, PixelFormat format,
                           long long decoder_bytes_per_pixel = 0) {
  const long long storage = format == PixelFormat::kFloat32 ? 4 : 2;
  CheckImageBudget(path, width, height, storage + decoder_bytes_per_pixel);
}

// FITS marks a blank (missing) float pixel with NaN. Each NaN pixel is masked: set to the median
// of the finite pixels (a background value, so it never enters a detection) and counted in the
// metadata key MASKED_PIXELS. Throws InputError naming the first infinite pixel, or when no
// pixel is finite.
inline void MaskBlankPixels(const std::string& path, Image* image) {
  if (image->is_integer()) return;
  const int width = image->width_px(), height = image->height_px();
  long long blank = 0;
  std::vector<float> sample;  // every step-th finite pixel, for the median
  const long long step = std::max(1LL, static_cast<long long>(width) * height / (1 << 20));
  long long index = 0;
  for (int y = 0; y < height; ++y) {
    const float* row = image->f32_row(y);
    for (int x = 0; x < width; ++x, ++index) {
      if (std::isnan(row[x])) {
        ++blank;
      } else if (!std::isfinite(row[x])) {
        throw InputError(path, "infinite pixel value at (x=" + std::to_string(x) + ", y=" + std::to_string(y) + ")");
      } else if (index % step == 0) {
        sample.push_back(row[x]);
      }
    }
  }
  if (blank == 0) return;
  if (sample.empty()) throw InputError(path, "every pixel is blank (NaN)");
  std::nth_element(sample.begin(), sample.begin() + sample.size() / 2, sample.end());
  const float fill = sample[sample.size() / 2];
  for (int y = 0; y < height; ++y) {
    float* row = image->f32_row(y);
    for (int x = 0; x < width; ++x)
      if (std::isnan(row[x])) row[x] = fill;
  }
  image->metadata()["MASKED_PIXELS"] = std::to_string(blank);
}

}  // namespace starcal::image::internal
