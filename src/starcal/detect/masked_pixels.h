#pragma once
// Masked pixels in detection (detect/detect.h): the working copy of a frame in which every
// masked pixel holds a value of its unmasked neighbourhood, so that no stage before the
// centroid (background samples, threshold, components, peaks, the hot-pixel test) sees the
// masked pixel's own value. The centroid windows then leave the masked pixels out.
#include "starcal/image/image.h"
#include "starcal/image/pixel_mask.h"

namespace starcal::detect {

// A copy of `image` (owning its pixels, metadata kept) in which every pixel masked in `mask`
// (same size) is set to the median of the unmasked pixels of its 5 x 5 neighbourhood when there
// are at least 3 of them, else to the median of a sample of the frame's unmasked pixels.
image::Image FillMaskedPixels(const image::Image& image, const image::PixelMask& mask);

// The same in place, on an image owning its pixels (not a view): no copy of the frame.
void FillMaskedPixelsInPlace(const image::PixelMask& mask, image::Image* image);

}  // namespace starcal::detect
