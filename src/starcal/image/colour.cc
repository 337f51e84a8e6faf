#include "starcal/image/colour.h"

#include <string>

namespace starcal::image {

void FinishColourImage(int bits, bool all_equal, Image* image) {
  const unsigned top_code = bits == 8 ? 255u : 65535u;
  if (!all_equal) {
    image->metadata()["CHANNELS"] = "sum R + G + B";
    image->metadata()["SATURATE"] = std::to_string(3 * top_code);
    return;
  }
  Image grey(image->width_px(), image->height_px(), bits == 8 ? PixelFormat::kUint8 : PixelFormat::kUint16);
  for (int y = 0; y < image->height_px(); ++y) {
    const float* in = image->f32_row(y);
    uint16_t* out = grey.u16_row(y);
    // Sums of three equal codes (a saturated pixel is 3 x top code too): exact in float.
    for (int x = 0; x < image->width_px(); ++x) out[x] = static_cast<uint16_t>(in[x] / 3.0f + 0.5f);
  }
  grey.metadata() = image->metadata();
  grey.metadata()["CHANNELS"] = "grey (R = G = B)";
  *image = std::move(grey);
}

}  // namespace starcal::image
