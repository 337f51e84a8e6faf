#pragma once
// How the colour pixels of a PNG, TIFF or JPEG (RGB, RGBA; alpha always ignored) become the one
// channel of an Image, for the channel chosen (`camera.channel` of the manifest, ReadOptions).
// kSum (the default): when every pixel has R = G = B (a grey frame written as colour, as much
// camera software writes 8-bit frames) the image is that grey value, in the integer format of
// the file's bit depth (exact, as a grey file). Otherwise it is the channel sum R + G + B
// (float32: all the light, the sum's noise is what the fit's weights assume); a pixel with any
// channel at the top code (255 / 65535) is stored as 3 x the top code, which is written as
// SATURATE, so detection leaves it out as saturated. kRed / kGreen / kBlue: that channel's codes
// as they are, in the integer format of the file's depth (the top code saturates as in a grey
// file). A grey file read with a channel asked for is the grey data (there is only one channel).
// Metadata CHANNELS states what was taken: "grey (R = G = B)", "sum R + G + B", "red", "green",
// "blue", or for a one-channel file with a channel asked "grey (one channel; red asked)".
// (JPEG with kSum: libjpeg's luminance Y, which is the grey value when R = G = B.)
#include <optional>
#include <string>

#include "starcal/image/image.h"

namespace starcal::image {

// Which channel of a colour image to read.
enum class ColourChannel { kSum, kRed, kGreen, kBlue };

// "sum", "red", "green", "blue".
const char* ColourChannelName(ColourChannel channel);

// The channel named `name` ("sum", "red", "green", "blue"); nullopt for anything else.
std::optional<ColourChannel> ColourChannelFromName(const std::string& name);

// How the readers turn a file into an Image.
struct ReadOptions {
  ColourChannel channel = ColourChannel::kSum;  // colour files: which channel (above)
};

// Sample index 0 / 1 / 2 of the chosen channel; -1 for kSum.
inline int ChannelIndex(ColourChannel channel) {
  switch (channel) {
    case ColourChannel::kRed: return 0;
    case ColourChannel::kGreen: return 1;
    case ColourChannel::kBlue: return 2;
    case ColourChannel::kSum: break;
  }
  return -1;
}

// The stored value of one colour pixel: the sum, or 3 x top_code when a channel is at it;
// clears *all_equal unless r = g = b.
inline float CombineRgb(unsigned r, unsigned g, unsigned b, unsigned top_code, bool* all_equal) {
  *all_equal = *all_equal && r == g && g == b;
  if (r >= top_code || g >= top_code || b >= top_code) return 3.0f * static_cast<float>(top_code);
  return static_cast<float>(r + g + b);
}

// The pixel format a colour file of `bits` (8 or 16) is read into for `channel`: float32 for
// the sum (converted to integer later when R = G = B), the integer format of the depth else.
PixelFormat ColourReadFormat(int bits, ColourChannel channel);

// Finishes a colour image read for `channel`. kSum (float pixels from CombineRgb): converts it
// to the integer grey image when all_equal, else sets SATURATE. A single channel (integer
// pixels): nothing to convert. Sets CHANNELS either way. bits: 8 or 16.
void FinishColourImage(int bits, bool all_equal, ColourChannel channel, Image* image);

// Sets CHANNELS on an image read from a one-channel (grey) file when a channel was asked for.
void NoteGreyChannel(ColourChannel channel, Image* image);

}  // namespace starcal::image
