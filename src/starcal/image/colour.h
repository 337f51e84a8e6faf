#pragma once
// How the colour pixels of a PNG or TIFF (RGB, RGBA; alpha ignored) become the one channel of
// an Image. When every pixel has R = G = B (a grey frame written as colour, as much camera
// software writes 8-bit frames) the image is that grey value, in the integer format of the
// file's bit depth (exact, as a grey file). Otherwise it is the channel sum R + G + B (float32:
// all the light, the sum's noise is what the fit's weights assume); a pixel with any channel
// at the top code (255 / 65535) is stored as 3 x the top code, which is written as SATURATE, so
// detection leaves it out as saturated. Metadata CHANNELS states which ("grey (R = G = B)" or
// "sum R + G + B"). (JPEG: libjpeg's luminance Y, which is the grey value when R = G = B.)
#include "starcal/image/image.h"

namespace starcal::image {

// The stored value of one colour pixel: the sum, or 3 x top_code when a channel is at it;
// clears *all_equal unless r = g = b.
inline float CombineRgb(unsigned r, unsigned g, unsigned b, unsigned top_code, bool* all_equal) {
  *all_equal = *all_equal && r == g && g == b;
  if (r >= top_code || g >= top_code || b >= top_code) return 3.0f * static_cast<float>(top_code);
  return static_cast<float>(r + g + b);
}

// Finishes a colour image whose float pixels came from CombineRgb: converts it to the integer
// grey image when all_equal, else sets SATURATE; sets CHANNELS either way. bits: 8 or 16.
void FinishColourImage(int bits, bool all_equal, Image* image);

}  // namespace starcal::image
