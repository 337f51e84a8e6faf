#pragma once
// Attitudes with a fixed calibration (`starcal attitude`) and leave-one-frame-out
// cross-validation (`starcal calibrate|run --holdout`): for each frame k, calibrate on the
// other frames, then fit only frame k's attitude with that calibration held fixed and measure
// its residuals on stars the calibration never saw.
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/calibrate/fixed_camera_attitudes.h"
#include "starcal/camera/camera_model.h"

namespace starcal::pipeline {

// The fixed-camera attitude fit of the held-out frames (and `starcal attitude`).
using calibrate::SolveAttitudesWithFixedCamera;

// Calibrates a set of frames (joint or stepwise, chosen by the caller).
using Calibrator =
    std::function<calibrate::CalibrationResult(const std::vector<calibrate::CalibrationFrame>&)>;

struct HoldoutOptions {
  double outlier_sigma = 5.0;   // rejection in the held-out frame's attitude fit (0 = none)
  double sigma_floor_px = 0.1;  // per-star sigma floor of the held-out attitude fit (px)
  int min_training_frames = 2;  // a fold needs at least this many frames to calibrate on
  bool IsValid(std::string* error) const;
};

// One fold: calibration on every frame but `frame_id`, tested on `frame_id`.
struct HoldoutFold {
  int fold = 0;                     // index of the held-out frame in the input
  std::string frame_id;
  bool ok = false;
  std::string reason;               // why the fold failed, when !ok
  double f_mm = 0.0;                // focal length calibrated without this frame (mm)
  double x0_px = 0.0, y0_px = 0.0;  // principal point calibrated without this frame (px)
  double training_rms_px = 0.0;     // per-axis residual RMS of the training fit (px)
  double heldout_rms_px = 0.0;      // per-axis residual RMS of the held-out frame (px)
  int stars = 0;                    // held-out stars kept
  int stars_rejected = 0;           // held-out stars beyond outlier_sigma
  // Refraction estimated by the fold's calibration (estimated = false without); it is applied to
  // the held-out frame's star directions before its attitude fit.
  calibrate::RefractionEstimate refraction;
  Eigen::Quaterniond cam_from_icrs = Eigen::Quaterniond::Identity();  // held-out attitude
  std::vector<calibrate::StarSolution> heldout_stars;  // per-star outcome, frame = fold
};

struct HoldoutSummary {
  std::vector<HoldoutFold> folds;
  int folds_ok = 0;
  double heldout_rms_px = 0.0;      // per-axis RMS pooled over the kept stars of all folds (px)
  double f_mean_mm = 0.0;           // mean of the folds' focal lengths (mm)
  double f_spread_px = 0.0;         // max - min of the folds' f, in pixels (f / pitch)
  double x0_spread_px = 0.0, y0_spread_px = 0.0;  // max - min principal point (px)
};

// Runs one fold per frame. Throws OptionsError on invalid options; fold failures (a calibrator
// SolveError, a failed attitude fit) are reported in the fold, not thrown.
HoldoutSummary RunHoldout(const std::vector<calibrate::CalibrationFrame>& frames,
                          const Calibrator& calibrator, const HoldoutOptions& options = {});

// holdout.csv: fold, frame_id, f_mm, x0_px, y0_px, heldout_rms_px, stars, and the extra
// columns training_rms_px, stars_rejected, status, reason.
std::string HoldoutCsv(const HoldoutSummary& summary);
// Summary as JSON (the folds and the pooled figures).
nlohmann::json HoldoutJson(const HoldoutSummary& summary);
// Held-out stars as CSV: fold, frame_id, catalog_id, x_px, y_px, x_pred_px, y_pred_px,
// dx_px, dy_px (residual corrected - predicted, px), used, ra_apparent_deg, dec_apparent_deg (the
// star's apparent direction of the frame, ICRS axes, before any estimated refraction; x_px, y_px
// are the measured centroids before any pixel-phase correction).
std::string HoldoutStarsCsv(const HoldoutSummary& summary,
                            const std::vector<calibrate::CalibrationFrame>& frames,
                            double pixel_pitch_um);

}  // namespace starcal::pipeline
