#include "starcal/detect/hot_pixel_map.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "starcal/core/csv.h"

namespace starcal::detect {

bool HotPixelMapOptions::IsValid(std::string* error) const {
  if (!(min_frame_fraction >= 0 && min_frame_fraction <= 1)) {
    if (error) *error = "hot-pixel map: min_frame_fraction must be in [0, 1]";
    return false;
  }
  if (min_frames < 1) {
    if (error) *error = "hot-pixel map: min_frames must be >= 1";
    return false;
  }
  return true;
}

int HotPixelMinFrames(int frames_searched, const HotPixelMapOptions& options) {
  return std::max(options.min_frames, static_cast<int>(std::ceil(options.min_frame_fraction * frames_searched - 1e-9)));
}

std::vector<HotPixel> StaticHotPixels(const std::vector<std::vector<PixelXY>>& candidates_per_frame,
                                      const HotPixelMapOptions& options) {
  const int frames = static_cast<int>(candidates_per_frame.size());
  const int needed = HotPixelMinFrames(frames, options);
  std::vector<HotPixel> out;
  if (frames < needed) return out;
  auto key = [](const PixelXY& p) { return (static_cast<uint64_t>(static_cast<uint32_t>(p.y_px)) << 32) | static_cast<uint32_t>(p.x_px); };
  std::unordered_map<uint64_t, int> seen;
  std::vector<uint64_t> frame_keys;
  for (const auto& candidates : candidates_per_frame) {
    frame_keys.clear();
    for (const PixelXY& p : candidates) frame_keys.push_back(key(p));
    std::sort(frame_keys.begin(), frame_keys.end());
    frame_keys.erase(std::unique(frame_keys.begin(), frame_keys.end()), frame_keys.end());
    for (uint64_t k : frame_keys) ++seen[k];
  }
  for (const auto& [k, count] : seen)
    if (count >= needed) out.push_back({static_cast<int>(k & 0xffffffffu), static_cast<int>(k >> 32), count});
  std::sort(out.begin(), out.end(),
            [](const HotPixel& a, const HotPixel& b) { return a.y_px != b.y_px ? a.y_px < b.y_px : a.x_px < b.x_px; });
  return out;
}

image::PixelMask HotPixelMask(const std::vector<HotPixel>& hot_pixels, int width_px, int height_px) {
  image::PixelMask mask(width_px, height_px);
  for (const HotPixel& p : hot_pixels)
    if (p.x_px >= 0 && p.y_px >= 0 && p.x_px < width_px && p.y_px < height_px) mask.Set(p.x_px, p.y_px);
  return mask;
}

std::string HotPixelsCsvText(const std::vector<HotPixel>& hot_pixels) {
  CsvWriter csv({"x_px", "y_px", "frames_seen"});
  for (const HotPixel& p : hot_pixels) {
    csv.Add(p.x_px).Add(p.y_px).Add(p.frames_seen);
    csv.EndRow();
  }
  return csv.text();
}

}  // namespace starcal::detect
