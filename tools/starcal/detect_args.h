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
  std::vector<CLI::Option*> added;         // the options as registered (to tell which were given)
};

// Adds --threshold-sigma, --fwhm-px, --gain and --min-snr to `sub`, writing into args->options.
void AddDetectionArgs(CLI::App* sub, DetectionArgs* args);
// The names of the detection options given on the command line ("--threshold-sigma", ...).
std::vector<std::string> GivenDetectionArgs(const DetectionArgs& args);
// Provenance of the four values: threshold_sigma, fwhm_px, gain_e_per_adu, min_snr.
nlohmann::json DetectionArgsJson(const DetectionArgs& args);

}  // namespace starcal::cli
