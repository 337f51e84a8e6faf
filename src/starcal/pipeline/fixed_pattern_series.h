#pragma once
// Fixed-pattern removal for a series (docs/detection.md, "Fixed pattern"): what is subtracted
// from every image frame before detection. camera.dark_frame (read with the manifest) when
// given; with FixedPatternMode::kMedian also the series' median frame: the per-pixel median of
// the frames (minus the dark frame when given; the sky moves between frames, the pattern does
// not) less its own spatial median level, so the frames keep their sky level. Used by
// DetectSeries (series_detection.h) for `starcal detect` and identify / calibrate / run.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "starcal/image/image.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

// Which series-level pattern is estimated from the frames themselves.
enum class FixedPatternMode { kNone, kMedian };

// "none", "median".
const char* FixedPatternModeName(FixedPatternMode mode);
// The mode named `name`; nullopt for anything else.
std::optional<FixedPatternMode> FixedPatternModeFromName(const std::string& name);

// The median frame needs at least this many frames (fewer cannot reject the moving stars).
constexpr int kMinMedianFrames = 5;

// How the series' pattern is estimated.
struct FixedPatternOptions {
  FixedPatternMode mode = FixedPatternMode::kNone;
  // At most this many frames enter the median, evenly spaced over the series' image frames.
  int max_median_frames = 25;
  // Memory for the median's stack of frame rows (bytes): rows of every median frame are held
  // as uint16 (integer frames without a dark frame) or float (else) for one band of rows at a
  // time; the band is as tall as this allows, and each frame is read once per band.
  long long median_memory_bytes = 256LL << 20;
  bool IsValid(std::string* error) const;
};

// What was subtracted, for detect.json and the console.
struct FixedPatternInfo {
  std::string dark_frame_path;        // camera.dark_frame (empty: none)
  bool median = false;                // the series median frame was subtracted
  std::vector<std::string> median_frame_ids;  // the frames of the median
  int median_bands = 0;               // bands of rows (each frame read this many times)
  long long median_stack_bytes = 0;   // the stack's peak size (bytes)
  double median_level_adu = 0.0;      // the median frame's spatial median (ADU), not subtracted
  double pattern_rms_adu = 0.0;       // RMS of the median frame about that level (ADU)
  // FIXED_PATTERN of the frames: "dark frame d.fits", "series median of 24 frames", both, or "".
  std::string description;
};

// A series' pattern: the float32 image subtracted from every frame (null: nothing), and what it is.
struct SeriesPattern {
  std::shared_ptr<const image::Image> pattern;
  FixedPatternInfo info;
};

// The pattern of `manifest` for `options`: none, the dark frame, the median frame, or the dark
// frame plus the median of the dark-subtracted frames. Image files are read with the manifest's
// channel; frames that cannot be read or are not of the camera's size are left out of the median
// (DetectSeries reports them). Throws InputError(manifest path, ...) when the median is asked
// for and fewer than kMinMedianFrames image frames can be read, OptionsError for bad options.
SeriesPattern BuildSeriesPattern(const series::Manifest& manifest, const FixedPatternOptions& options);

}  // namespace starcal::pipeline
