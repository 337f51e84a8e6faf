#pragma once
// Options shared by the subcommands that identify frames (identify, calibrate, run, attitude,
// analyse), the detection options of image frames included.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "detect_args.h"
#include "starcal/pipeline/identify_frames.h"

namespace starcal::cli {

struct IdentifyArgs {
  int threads = 2;
  bool no_refraction = false, no_aberration = false, no_space_motion = false, chromatic = false;
  double tolerance_px = 3.0;
  bool quiet = false;
  DetectionArgs detection;  // detection of image frames (an error where frames are detections)
};

void AddIdentifyArgs(CLI::App* sub, IdentifyArgs* args);
pipeline::IdentifyOptions MakeIdentifyOptions(const IdentifyArgs& args);
nlohmann::json IdentifyArgsJson(const IdentifyArgs& args);

}  // namespace starcal::cli
