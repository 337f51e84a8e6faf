#pragma once
// Output files of SPEC section 5: calibration.json, frames.csv, stars.csv.
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/identify/observations.h"

namespace starcal::calibrate {

// What frames.csv and stars.csv say about one frame (identification and, when calibrated,
// the calibration's solution).
struct FrameReport {
  std::string frame_id, series, time_utc;
  double exposure_ms = 0;
  std::map<std::string, double> temperatures_c;
  int stars_detected = 0;
  double identification_rms_um = NAN;           // residual RMS of the identification fit (um)
  identify::IdentifiedFrame identification;     // stars and attitude from identification
  std::optional<FrameSolution> solution;        // calibration outcome
  // Lost-in-space frames: the chance that the pattern match arose by accident (LisResult); NaN
  // for frames identified from a pointing hint, or taken from a resume cache.
  double false_match_probability = NAN;
  // Readout parity the frame was identified with (the camera's, or what lost-in-space found).
  Parity parity = Parity::kNormal;
  std::string status = "ok";                    // ok | rejected | unidentified | unreadable
  std::string reason;
};

// frames.csv text (cam_from_icrs quaternions, boresight, roll, residual RMS, 1-sigma per axis).
std::string FramesCsv(const std::vector<FrameReport>& frames);
// stars.csv text. `result` (may be null) gives the predictions, residuals and used flags; its
// stars must be in the order of the identified stars of the frames with a solution.
std::string StarsCsv(const std::vector<FrameReport>& frames, const CalibrationResult* result,
                     const std::vector<int>& result_frame_of_report);
// calibration.json (SPEC section 5 keys). `provenance` carries version, options and checksums.
nlohmann::json CalibrationJson(const CalibrationResult& result,
                               const std::vector<CalibrationFrame>& frames,
                               const nlohmann::json& provenance);

}  // namespace starcal::calibrate
