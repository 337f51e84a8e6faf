#pragma once
// The series hot-pixel map (issue 17): pixels that are single-pixel events in most frames of a
// series while the sky moves are static hot pixels of the sensor; masked in every frame of the
// series, they never enter a centroid. Built from what detection already finds per frame
// (DetectSummary::hot_pixel_candidates), so it costs no pass of its own over the pixels.
#include <string>
#include <vector>

#include "starcal/detect/detect_options.h"
#include "starcal/image/pixel_mask.h"

namespace starcal::detect {

// When a pixel counts as static hot.
struct HotPixelMapOptions {
  // Seen in at least max(min_frames, ceil(min_frame_fraction x frames searched)) frames.
  double min_frame_fraction = 0.5;
  int min_frames = 3;
  bool IsValid(std::string* error) const;
};

// A static hot pixel and the number of frames it was a candidate in.
struct HotPixel {
  int x_px = 0, y_px = 0;
  int frames_seen = 0;
};

// How many frames a pixel must be seen in, out of `frames_searched`.
int HotPixelMinFrames(int frames_searched, const HotPixelMapOptions& options);

// The static hot pixels of a series from each frame's candidates (a pixel counted at most once
// per frame), sorted by row then column. Fewer frames than options.min_frames give none.
std::vector<HotPixel> StaticHotPixels(const std::vector<std::vector<PixelXY>>& candidates_per_frame,
                                      const HotPixelMapOptions& options);

// The hot pixels as a mask of width_px x height_px (pixels outside are ignored).
image::PixelMask HotPixelMask(const std::vector<HotPixel>& hot_pixels, int width_px, int height_px);

// hot_pixels.csv: header x_px,y_px,frames_seen, one row per hot pixel.
std::string HotPixelsCsvText(const std::vector<HotPixel>& hot_pixels);

}  // namespace starcal::detect
