#pragma once
// The detection options of the subcommands that detect stars on image frames (detect,
// identify, calibrate, run, attitude, analyse): one definition, the same names everywhere.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "starcal/detect/detect_options.h"
#include "starcal/pipeline/fixed_pattern_series.h"

namespace starcal::cli {

struct DetectionArgs {
  detect::DetectOptions options;           // the values, starting at the library's defaults
  bool no_hot_pixel_map = false;           // --no-hot-pixel-map: no series hot-pixel map
  std::string fixed_pattern = "none";      // --fixed-pattern: none | median
  std::vector<CLI::Option*> added;         // the options as registered (to tell which were given)
};

// Adds --threshold-sigma, --fwhm-px, --gain, --min-snr, --no-hot-pixel-map and
// --fixed-pattern to `sub`.
void AddDetectionArgs(CLI::App* sub, DetectionArgs* args);
// The series fixed-pattern options of --fixed-pattern.
pipeline::FixedPatternOptions FixedPatternOptionsOf(const DetectionArgs& args);
// The names of the detection options given on the command line ("--threshold-sigma", ...).
std::vector<std::string> GivenDetectionArgs(const DetectionArgs& args);
// Provenance of the values: threshold_sigma, fwhm_px, gain_e_per_adu, min_snr, hot_pixel_map,
// fixed_pattern.
nlohmann::json DetectionArgsJson(const DetectionArgs& args);

}  // namespace starcal::cli
