#pragma once
// Fixed-pattern removal (docs/detection.md, "Fixed pattern"): a dark frame (`camera.dark_frame`)
// or a series' median frame is subtracted from a frame before detection. The result is float
// data: raw - pattern, except that a pixel saturated in the raw frame (>= its SATURATE - 0.5)
// keeps its raw value and SATURATE stays the raw frame's, so saturation is judged on the raw
// pixel; any other pixel is capped at SATURATE - 1, so a negative pattern cannot make it look
// saturated. Non-finite raw pixels stay non-finite (masked by detection).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "starcal/image/colour.h"
#include "starcal/image/image.h"

namespace starcal::image {

// Reads a dark frame (any format ReadImage reads, the channel of `options`) as float32.
// Throws InputError(path, ...) when it is not width_px x height_px ("dark frame is 10 x 12 px,
// the camera 1024 x 768") or holds a non-finite pixel.
Image ReadDarkFrame(const std::string& path, int width_px, int height_px, const ReadOptions& options = {});

// frame - pattern as float32, with the saturation rule above; the metadata is the frame's plus
// SATURATE (when the frame's is finite) and FIXED_PATTERN = `what`. Throws OptionsError when
// the sizes differ or `pattern` is not float32.
Image SubtractFixedPattern(const Image& frame, const Image& pattern, const std::string& what);

// Per-pixel median of `bands.size()` equal buffers of `count` values each (the same rows of
// the frames of a series), written to out[0 .. count): the middle value, the mean of the two
// middle ones for an even number. Non-finite values are left out of their pixel (NaN when no
// value is finite). At least one band.
void MedianOfBands(const std::vector<const uint16_t*>& bands, size_t count, float* out);
void MedianOfBands(const std::vector<const float*>& bands, size_t count, float* out);

// Median of the finite pixels of a float32 image, from at most ~1 M pixels on a regular grid
// (all of them when the image has fewer). NaN when none is finite.
double SpatialMedian(const Image& image);

}  // namespace starcal::image
