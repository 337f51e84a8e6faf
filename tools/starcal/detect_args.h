#pragma once
// The detection options of the subcommands that detect stars on image frames (detect,
// identify, calibrate, run, attitude, analyse): one definition, the same names everywhere.
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "starcal/detect/detect_options.h"

namespace starcal::cli {

struct DetectionArgs {
  detect::DetectOptions options;           // the values, starting at the library's defaults
  bool no_hot_pixel_map = false;           // --no-hot-pixel-map: no series hot-pixel map
  std::vector<CLI::Option*> added;         // the options as registered (to tell which were given)
};

// Adds --threshold-sigma, --fwhm-px, --gain, --min-snr and --no-hot-pixel-map to `sub`.
void AddDetectionArgs(CLI::App* sub, DetectionArgs* args);
// The names of the detection options given on the command line ("--threshold-sigma", ...).
std::vector<std::string> GivenDetectionArgs(const DetectionArgs& args);
// Provenance of the values: threshold_sigma, fwhm_px, gain_e_per_adu, min_snr, hot_pixel_map.
nlohmann::json DetectionArgsJson(const DetectionArgs& args);

}  // namespace starcal::cli
