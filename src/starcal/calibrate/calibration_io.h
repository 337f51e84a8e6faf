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
#include "starcal/calibrate/frame_status.h"
#include "starcal/core/parity.h"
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
  // The chance that the identification's matches arose by accident: LisResult's for
  // lost-in-space frames, GuidedMatchFalseMatchProbability's for hinted ones; NaN when not
  // identified.
  double false_match_probability = NAN;
  // How the frame was identified: "hint" (guided match near the manifest's pointing_hint,
  // verified by its false-match probability, identify/guided_verify.h), "lost_in_space", or ""
  // when it was not identified.
  std::string identified_by;
  // Why a given pointing hint was not used (no roll_deg, or the hinted match failed or was not
  // verified): the frame then went to lost-in-space. Empty otherwise.
  std::string hint_note;
  Parity parity = Parity::kNormal;              // image parity found by identification
  double identification_ms = NAN;               // wall time of identification (detection excluded)
  FrameStatus status = FrameStatus::kOk;        // frames.csv spells it by FrameStatusName
  std::string reason;
};

// The identified stars of report `report`: those of its calibration frame when
// `calibration_frames` is given and frame_of_report[report] >= 0 (pipeline::Run hands a
// calibrated report's stars to its frame, so that a long series holds them once), else the
// report's own identification.stars.
const std::vector<identify::StarObservation>& IdentifiedStars(const std::vector<FrameReport>& reports, size_t report,
                                                              const std::vector<CalibrationFrame>* calibration_frames,
                                                              const std::vector<int>& frame_of_report);
// frames.csv text (cam_from_icrs quaternions, boresight, roll, residual RMS, 1-sigma per axis);
// the stars counted by IdentifiedStars.
std::string FramesCsv(const std::vector<FrameReport>& frames,
                      const std::vector<CalibrationFrame>* calibration_frames = nullptr,
                      const std::vector<int>& frame_of_report = {});
// Writes stars.csv to `path` (atomically, streamed in 1 MB pieces: a series of millions of
// stars is never held as text), the stars of each report by IdentifiedStars. `result` (may be
// null) gives the predictions, residuals and used flags; its stars must be in the order of the
// identified stars of the frames with a solution.
void WriteStarsCsv(const std::string& path, const std::vector<FrameReport>& frames, const CalibrationResult* result,
                   const std::vector<int>& result_frame_of_report,
                   const std::vector<CalibrationFrame>* calibration_frames = nullptr);
// calibration.json (SPEC section 5 keys). `provenance` carries version, options and checksums.
nlohmann::json CalibrationJson(const CalibrationResult& result,
                               const std::vector<CalibrationFrame>& frames,
                               const nlohmann::json& provenance);

}  // namespace starcal::calibrate
