#pragma once
// Star detection and centroiding on one frame.
#include <vector>

#include "starcal/detect/detect_options.h"
#include "starcal/detect/detection.h"
#include "starcal/image/image.h"
#include "starcal/image/pixel_mask.h"

namespace starcal::detect {

// Finds the stars of `image`: background and noise maps, 3x3 box-sum threshold at
// options.threshold_sigma, 8-connected components (size limits, several peaks -> deblended and
// flagged), hot-pixel / cosmic-ray rejection, centroid by options.centroid, saturation, edge,
// close-pair and elongation flags. Returns detections sorted by decreasing flux; x_px/y_px per
// SPEC section 3, flux in ADU, sigma_px the Cramer-Rao bound of the PSF fit. `summary` (may be
// null) gets counts and whether the frame is usable (an empty, cloudy or saturated frame is
// reported there, not thrown). Throws OptionsError when options are invalid or image is empty.
// Masked pixels: those of `bad_pixels` (null or empty: none; else of the image's size, or
// OptionsError) and the non-finite pixels of float data. They are filled from their unmasked
// neighbours in a working copy (detect/masked_pixels.h: a copy of the frame, made only when
// some pixel is masked; none with the overload below) so that the background, threshold, components and peaks never see
// them, and left out of every centroid (PSF fit, windowed, first moment); a star whose window
// held some is measured from the other pixels and flagged kFlagMaskedPixel. A frame with more
// than options.max_masked_fraction of its pixels masked is reported unusable ("masked: ...").
std::vector<Detection> DetectStars(const image::Image& image, const DetectOptions& options, DetectSummary* summary,
                                   const image::PixelMask* bad_pixels = nullptr);
// The same on a frame handed over (e.g. just read from its file): masked pixels are filled in
// `image` itself, without the copy (~6 ms of a 20 Mpx 16-bit frame); `image` is left filled.
std::vector<Detection> DetectStars(image::Image&& image, const DetectOptions& options, DetectSummary* summary,
                                   const image::PixelMask* bad_pixels = nullptr);

}  // namespace starcal::detect
