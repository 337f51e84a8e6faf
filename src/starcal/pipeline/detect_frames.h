#pragma once
// Star detection on every image frame of a manifest (`starcal detect`), in parallel across
// cores: one detections CSV per frame (SPEC section 4 columns), a per-frame summary, and a new
// manifest whose frames point at the CSVs so that calibration can start from it. Frames whose
// file cannot be read or whose image is unusable (empty, cloudy, saturated) are reported with
// the reason and left out of the new manifest; they never stop the others.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/detect/detect_options.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

struct DetectFramesOptions {
  detect::DetectOptions detect;  // detection and centroiding settings for every frame
  int num_threads = 0;           // worker threads; 0 = the machine's hardware concurrency
  bool IsValid(std::string* error) const;
};

// Outcome of one frame.
struct FrameDetection {
  std::string frame_id;
  std::string image_path;       // input image (absolute), empty for frames given as detections
  std::string detections_path;  // CSV written (or the input CSV passed through), empty if none
  std::string status;           // "ok", "unusable" (image read, no usable stars), "unreadable"
  std::string reason;           // one line when status != "ok"
  detect::DetectSummary summary;  // counts, background and noise (ADU) of the frame
  double seconds = 0.0;         // wall time of reading + detecting the frame (s)
};

// Detects every image frame of `manifest` and writes <out_dir>/frames/<id>.csv. Frames that
// already give detections are passed through (status "ok", summary.stars = rows read).
// Results are in manifest order. Throws OptionsError for bad options, Error if out_dir cannot
// be written; frame problems are reported, not thrown.
std::vector<FrameDetection> DetectFrames(const series::Manifest& manifest, const DetectFramesOptions& options,
                                         const std::string& out_dir, const Progress& progress = nullptr);

// The input manifest with only the "ok" frames, each pointing at its detections CSV.
series::Manifest DetectedManifest(const series::Manifest& manifest, const std::vector<FrameDetection>& frames);

// detect.json body: totals and one entry per frame (id, status, reason, stars, background_adu,
// noise_adu, the gain of the fit and its source (gain_e_per_adu, gain_sigma_e_per_adu, gain_source:
// "keyword", "estimated", "none (too few stars)", ...), flag counts, seconds).
nlohmann::json DetectionSummaryJson(const std::vector<FrameDetection>& frames);

}  // namespace starcal::pipeline
