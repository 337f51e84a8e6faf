#pragma once
// Star detection on every image frame of a manifest (`starcal detect`), in parallel across
// cores: one detections CSV per frame (SPEC section 4 columns), a per-frame summary, and a new
// manifest whose frames point at the CSVs so that calibration can start from it. Frames whose
// file cannot be read or whose image is unusable (empty, cloudy, saturated) are reported with
// the reason and left out of the new manifest; they never stop the others.
// The detection itself, with the series' bad pixels, is DetectSeries (series_detection.h).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/pipeline/series_detection.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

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
// (too few stars)", ...), flag counts, masked pixels, the image's CHANNELS, seconds); with `masks`
// also "channel" (camera.channel) and "fixed_pattern" (what was subtracted before detection).
nlohmann::json DetectionSummaryJson(const std::vector<FrameDetection>& frames, const SeriesMasks* masks = nullptr);

}  // namespace starcal::pipeline
