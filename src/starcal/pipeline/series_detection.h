#pragma once
// Star detection on every image frame of a series, in memory, with the series' bad pixels:
// camera.bad_pixel_mask (read with the manifest) is masked in every frame, and the series
// hot-pixel map (detect/hot_pixel_map.h) is built from the frames' single-pixel events and
// masked too (docs/detection.md, "Bad pixels"). One rule for `starcal detect` (DetectFrames,
// which writes the CSVs) and for identify / calibrate / run on image frames (IdentifyFrames).
// Frames whose file cannot be read or whose image is unusable are reported with the reason.
#include <string>
#include <vector>

#include "starcal/detect/detect.h"
#include "starcal/detect/detect_options.h"
#include "starcal/detect/hot_pixel_map.h"
#include "starcal/pipeline/fixed_pattern_series.h"
#include "starcal/pipeline/progress.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

struct DetectFramesOptions {
  detect::DetectOptions detect;  // detection and centroiding settings for every frame
  int num_threads = 0;           // worker threads; 0 = the machine's hardware concurrency
  // The series hot-pixel map: pixels that are single-pixel events in enough frames (`hot_pixels`)
  // are masked, with camera.bad_pixel_mask, in every frame. Frames are detected once; those in
  // which a map pixel lies within a star's window (or that were unusable) are detected again.
  bool hot_pixel_map = true;
  detect::HotPixelMapOptions hot_pixels;
  // The series median frame (fixed_pattern_series.h), subtracted with camera.dark_frame (always
  // subtracted when given) from every image frame before detection.
  FixedPatternOptions fixed_pattern;
  bool IsValid(std::string* error) const;
};

// The pixels masked in every frame of a series, for the outputs.
struct SeriesMasks {
  std::string given_mask_path;          // camera.bad_pixel_mask (empty: none given)
  long long given_mask_pixels = 0;      // its bad pixels
  bool hot_pixel_map = false;           // the map was searched for (options.hot_pixel_map)
  int frames_searched = 0;              // frames whose single-pixel events were counted
  int min_frames_seen = 0;              // a map pixel was an event in at least this many
  std::vector<detect::HotPixel> hot_pixels;  // the map
  long long masked_pixels = 0;          // the union of the given mask and the map
  int frames_redetected = 0;            // frames detected a second time, with the map
  std::string hot_pixels_csv;           // hot_pixels.csv written by the command ("" = none)
  FixedPatternInfo fixed_pattern;       // what was subtracted from every frame before detection
  std::string channel = "sum";          // camera.channel: the channel read from colour files
};

// Outcome of one frame.
struct FrameDetection {
  std::string frame_id;
  std::string image_path;       // input image (absolute), empty for frames given as detections
  std::string detections_path;  // CSV written (or the input CSV passed through), empty if none
  std::string status;           // "ok", "unusable" (image read, no usable stars), "unreadable"
  std::string reason;           // one line when status != "ok"
  detect::DetectSummary summary;  // counts, background and noise (ADU) of the frame
  double seconds = 0.0;         // wall time of reading + detecting the frame (s), both passes
  bool redetected = false;      // detected again with the series hot-pixel map
  std::string channels;         // the image's CHANNELS metadata (image/colour.h; "" for a grey file)
};

// One frame's outcome with its stars.
struct FrameStars {
  FrameDetection report;
  std::vector<detect::Detection> stars;  // the detections (empty unless detected and "ok")
  bool detected = false;                 // an image (file or in memory) was read and detected
};

// Every frame of a series, in manifest order, and the masks applied.
struct SeriesDetection {
  std::vector<FrameStars> frames;
  SeriesMasks masks;
};

// Detects every image frame of `manifest` (image files and in-memory images) with the given
// mask and, with options.hot_pixel_map, the series hot-pixel map. Frames that give detections
// are checked (a CSV must parse) and passed through (summary.stars = rows). progress(done,
// total) after each frame of the first pass. Throws OptionsError for bad options; frame
// problems are reported, not thrown.
SeriesDetection DetectSeries(const series::Manifest& manifest, const DetectFramesOptions& options,
                             const Progress& progress = nullptr);

// True when `manifest` has at least one frame given as an image (file or in memory).
bool HasImageFrames(const series::Manifest& manifest);

// True when the image frames of `manifest` are to be detected as a series (DetectSeries) before
// identification: it has image frames and the hot-pixel map, the median frame or a dark frame
// is asked for.
bool NeedsSeriesDetection(const series::Manifest& manifest, bool hot_pixel_map, const FixedPatternOptions& pattern);

// Writes <out_dir>/hot_pixels.csv (detect::HotPixelsCsvText) when the map was searched for and
// sets masks->hot_pixels_csv to its absolute path; returns whether it was written.
bool WriteHotPixelsCsv(const std::string& out_dir, SeriesMasks* masks);

// One line for the console: what the masks did (e.g. "bad pixels: 11 static hot pixels found
// in 8 frames (each seen in >= 4), masked; 3 frames detected again").
std::string SeriesMasksLine(const SeriesMasks& masks);

}  // namespace starcal::pipeline
