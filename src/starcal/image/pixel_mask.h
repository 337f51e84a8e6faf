#pragma once
// A map of a sensor's bad pixels (SPEC section 4, `camera.bad_pixel_mask`; the series hot-pixel
// map; non-finite pixels of float data): one bit per pixel, ~2.4 MB for 20 Mpx. Masked pixels
// never enter a background sample or a centroid (detect/detect.h).
#include <cstdint>
#include <string>
#include <vector>

#include "starcal/image/image.h"

namespace starcal::image {

class PixelMask {
 public:
  // No pixel masked, size 0 x 0 (matches any image: nothing to mask).
  PixelMask() = default;
  // A mask of width_px x height_px with no pixel masked; throws OptionsError unless both > 0.
  PixelMask(int width_px, int height_px);

  int width_px() const { return width_px_; }
  int height_px() const { return height_px_; }
  // Number of masked pixels; empty() when none (whatever the size).
  long long count() const { return count_; }
  bool empty() const { return count_ == 0; }
  // True when pixel (x, y) is masked; (x, y) must lie inside a mask of non-zero size.
  bool at(int x, int y) const {
    const size_t i = static_cast<size_t>(y) * width_px_ + x;
    return (bits_[i >> 6] >> (i & 63)) & 1u;
  }
  // Masks pixel (x, y) (inside the mask).
  void Set(int x, int y);
  // Masks every pixel masked in `other`; a 0 x 0 `other` adds nothing, any other size must
  // equal this one's (OptionsError otherwise). A 0 x 0 mask takes the size of `other`.
  void Add(const PixelMask& other);
  // The masked pixels (x, y) in row-major order.
  std::vector<std::pair<int, int>> Pixels() const;

 private:
  int width_px_ = 0, height_px_ = 0;
  long long count_ = 0;
  std::vector<uint64_t> bits_;
};

// Reads a bad-pixel mask file (FITS, PNG, or any format ReadImage reads): non-zero (and
// non-finite) pixels are bad. Throws InputError(path, ...) when it cannot be read or its size
// is not width_px x height_px (the sensor's).
PixelMask ReadPixelMask(const std::string& path, int width_px, int height_px);

// The non-finite pixels (NaN, the FITS blank, and +-Inf) of a float image, as a mask of its
// size; integer images have none (a 0 x 0 mask is returned).
PixelMask NonFinitePixels(const Image& image);

}  // namespace starcal::image
