#include "starcal/image/colour.h"

#include <string>

namespace starcal::image {

const char* ColourChannelName(ColourChannel channel) {
  switch (channel) {
    case ColourChannel::kRed: return "red";
    case ColourChannel::kGreen: return "green";
    case ColourChannel::kBlue: return "blue";
    case ColourChannel::kSum: break;
  }
  return "sum";
}

std::optional<ColourChannel> ColourChannelFromName(const std::string& name) {
  for (ColourChannel c : {ColourChannel::kSum, ColourChannel::kRed, ColourChannel::kGreen, ColourChannel::kBlue})
    if (name == ColourChannelName(c)) return c;
  return std::nullopt;
}

PixelFormat ColourReadFormat(int bits, ColourChannel channel) {
  if (channel == ColourChannel::kSum) return PixelFormat::kFloat32;
  return bits == 8 ? PixelFormat::kUint8 : PixelFormat::kUint16;
}

void FinishColourImage(int bits, bool all_equal, ColourChannel channel, Image* image) {
  if (channel != ColourChannel::kSum) {
    image->metadata()["CHANNELS"] = ColourChannelName(channel);
    return;
  }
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

void NoteGreyChannel(ColourChannel channel, Image* image) {
  if (channel == ColourChannel::kSum) return;
  image->metadata()["CHANNELS"] = std::string("grey (one channel; ") + ColourChannelName(channel) + " asked)";
}

}  // namespace starcal::image
