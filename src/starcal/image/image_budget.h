#pragma once
// The memory budget of one image: readers and the renderer check a file's or an option's
// dimensions against it before allocating anything (docs/robustness.md, hostile inputs).
#include <string>

namespace starcal::image {

// At most 2^26 pixels (8192 x 8192, beyond any star camera) ...
inline constexpr long long kMaxImagePixels = 1LL << 26;
// ... and at most 512 MiB for the pixels plus the decoder's or renderer's own buffers.
inline constexpr long long kMaxImageBytes = 512LL << 20;

// Throws InputError(source, "image of W x H px ...") when a width x height image needing
// `bytes_per_pixel` bytes per pixel (storage + decoding buffers) is empty or over the budget.
void CheckImageBudget(const std::string& source, long long width_px, long long height_px,
                      long long bytes_per_pixel);

}  // namespace starcal::image
