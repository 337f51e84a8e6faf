#pragma once
// Star detection on every image frame of a manifest (`starcal detect`), in parallel across
// cores: one detections CSV per frame (SPEC section 4 columns), a per-frame summary, and a new
// manifest whose frames point at the CSVs so that calibration can start from it. Frames whose
// file cannot be read or whose image is unusable (empty, cloudy, saturated) are reported with
// the reason and left out of the new manifest; they never stop the others.
// Bad pixels: camera.bad_pixel_mask (read with the manifest) is masked in every frame; with
// options.hot_pixel_map the series hot-pixel map (detect/hot_pixel_map.h) is built from the
// frames' single-pixel events and masked too (docs/detection.md, "Bad pixels").
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/detect/detect_options.h"
#include "starcal/detect/hot_pixel_map.h"
#include "starcal/pipeline/identify_frames.h"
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
  std::string hot_pixels_csv;           // <out_dir>/hot_pixels.csv when the map was searched for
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
};

// Detects every image frame of `manifest` and writes <out_dir>/frames/<id>.csv (and
// <out_dir>/hot_pixels.csv with options.hot_pixel_map). Frames that already give detections are
// passed through (status "ok", summary.stars = rows read). Results are in manifest order;
// `masks` (may be null) gets the masks applied. Throws OptionsError for bad options, Error if
// out_dir cannot be written; frame problems are reported, not thrown.
std::vector<FrameDetection> DetectFrames(const series::Manifest& manifest, const DetectFramesOptions& options,
                                         const std::string& out_dir, const Progress& progress = nullptr,
                                         SeriesMasks* masks = nullptr);

// The input manifest with only the "ok" frames, each pointing at its detections CSV.
series::Manifest DetectedManifest(const series::Manifest& manifest, const std::vector<FrameDetection>& frames);

// detect.json body: totals, the masks (`masks`, may be null: key "bad_pixels" left out) and one
// entry per frame (id, status, reason, stars, background_adu, noise_adu, the gain of the fit and
// its source (gain_e_per_adu, gain_sigma_e_per_adu, gain_source: "keyword", "estimated", "none
// (too few stars)", ...), flag counts, masked pixels, seconds).
nlohmann::json DetectionSummaryJson(const std::vector<FrameDetection>& frames, const SeriesMasks* masks = nullptr);

}  // namespace starcal::pipeline
