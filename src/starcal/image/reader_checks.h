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

// FITS marks a blank (missing) float pixel with NaN. Non-finite pixels (NaN, +-Inf) are kept as
// they are: detection masks them (image/pixel_mask.h NonFinitePixels, detect/detect.h), so they
// never enter a background sample or a centroid. Their number goes to the metadata key
// MASKED_PIXELS. Throws InputError when no pixel is finite.
inline void CountBlankPixels(const std::string& path, Image* image) {
  if (image->is_integer()) return;
  const int width = image->width_px(), height = image->height_px();
  long long blank = 0;
  for (int y = 0; y < height; ++y) {
    const float* row = image->f32_row(y);
    for (int x = 0; x < width; ++x) blank += !std::isfinite(row[x]);
  }
  if (blank == 0) return;
  if (blank == static_cast<long long>(width) * height) throw InputError(path, "every pixel is blank (NaN or Inf)");
  image->metadata()["MASKED_PIXELS"] = std::to_string(blank);
}

}  // namespace starcal::image::internal
