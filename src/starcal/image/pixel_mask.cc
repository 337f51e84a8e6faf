#include "starcal/image/pixel_mask.h"

#include <cmath>
#include <cstring>

#include "starcal/core/error.h"
#include "starcal/image/image_io.h"

namespace starcal::image {
namespace {
std::string MaskSizeText(int w, int h) { return std::to_string(w) + " x " + std::to_string(h); }
}  // namespace

PixelMask::PixelMask(int width_px, int height_px) : width_px_(width_px), height_px_(height_px) {
  if (width_px <= 0 || height_px <= 0) throw OptionsError("PixelMask: size " + MaskSizeText(width_px, height_px));
  bits_.assign((static_cast<size_t>(width_px) * height_px + 63) / 64, 0);
}

void PixelMask::Set(int x, int y) {
  const size_t i = static_cast<size_t>(y) * width_px_ + x;
  const uint64_t bit = uint64_t{1} << (i & 63);
  if (!(bits_[i >> 6] & bit)) {
    bits_[i >> 6] |= bit;
    ++count_;
  }
}

void PixelMask::Add(const PixelMask& other) {
  if (other.width_px_ == 0 && other.height_px_ == 0) return;
  if (width_px_ == 0 && height_px_ == 0) {
    *this = other;
    return;
  }
  if (other.width_px_ != width_px_ || other.height_px_ != height_px_)
    throw OptionsError("PixelMask: adding a " + MaskSizeText(other.width_px_, other.height_px_) + " mask to a " +
                       MaskSizeText(width_px_, height_px_) + " one");
  count_ = 0;
  for (size_t k = 0; k < bits_.size(); ++k) {
    bits_[k] |= other.bits_[k];
    count_ += __builtin_popcountll(bits_[k]);
  }
}

std::vector<std::pair<int, int>> PixelMask::Pixels() const {
  std::vector<std::pair<int, int>> out;
  out.reserve(static_cast<size_t>(count_));
  for (size_t k = 0; k < bits_.size(); ++k) {
    for (uint64_t word = bits_[k]; word != 0; word &= word - 1) {
      const size_t i = k * 64 + __builtin_ctzll(word);
      out.emplace_back(static_cast<int>(i % width_px_), static_cast<int>(i / width_px_));
    }
  }
  return out;
}

PixelMask ReadPixelMask(const std::string& path, int width_px, int height_px) {
  const Image image = ReadImage(path);
  if (image.width_px() != width_px || image.height_px() != height_px)
    throw InputError(path, "bad-pixel mask is " + MaskSizeText(image.width_px(), image.height_px()) + " px, the camera " +
                               MaskSizeText(width_px, height_px));
  PixelMask mask(width_px, height_px);
  for (int y = 0; y < height_px; ++y)
    for (int x = 0; x < width_px; ++x) {
      const double v = image.at(x, y);
      if (v != 0.0) mask.Set(x, y);  // NaN != 0 too: a blank pixel of a float mask is bad
    }
  return mask;
}

PixelMask NonFinitePixels(const Image& image) {
  if (image.is_integer() || image.empty()) return PixelMask();
  const int width = image.width_px(), height = image.height_px();
  PixelMask mask;
  for (int y = 0; y < height; ++y) {
    const float* row = image.f32_row(y);
    // Exponent bits all ones: NaN or +-Inf (a branch-free test the compiler vectorises).
    uint32_t any = 0;
    for (int x = 0; x < width; ++x) {
      uint32_t bits;
      std::memcpy(&bits, row + x, sizeof bits);
      any |= static_cast<uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
    }
    if (!any) continue;
    if (mask.width_px() == 0) mask = PixelMask(width, height);
    for (int x = 0; x < width; ++x)
      if (!std::isfinite(row[x])) mask.Set(x, y);
  }
  return mask;
}

}  // namespace starcal::image
