#pragma once
// The whole calibration pipeline in memory: frames (with detections, an image, or the files
// that hold them) -> identification -> calibration (joint or stepwise) -> series analyses ->
// leave-one-frame-out hold-out, returning typed results. The CLI (`starcal calibrate|run`) only
// parses options, reads the manifest and the catalogue, calls Run and writes the files.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "starcal/analysis/analyses.h"
#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_io.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/calibrate/model_selection.h"
#include "starcal/catalog/catalog.h"
#include "starcal/pipeline/holdout.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/pipeline/parity.h"
#include "starcal/pipeline/resume.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {

// How the camera is calibrated (SPEC section 2).
enum class CalibrationMethod {
  kJoint,     // all frames at once: intrinsics + attitudes + distortion, robust loss, covariance
  kStepwise,  // the paper's steps 1-4 (Smetanin et al. 2017)
};
// "joint", "stepwise".
const char* CalibrationMethodName(CalibrationMethod method);
// Robust loss of the joint fit on whitened residuals.
enum class RobustLoss { kHuber, kCauchy, kNone };
// "huber", "cauchy", "none".
const char* RobustLossName(RobustLoss loss);
// The loss RobustLossName spells `name` (huber, cauchy, none); false for any other name.
bool RobustLossFromName(const std::string& name, RobustLoss* loss);
// Refraction of ground frames whose manifest has no site.
enum class RefractionMode {
  kNone,      // not modelled (space frames, or a site whose refraction the apparent places apply)
  kEstimate,  // one zenith and refraction law shared by all frames, fitted (joint method)
};

// Options of the calibration step. Options that cannot apply to the method are refused by
// IsValid, never ignored.
struct CalibrationOptions {
  CalibrationMethod method = CalibrationMethod::kJoint;
  int distortion_degree = 5;                 // 0: pinhole (joint only)
  std::optional<RobustLoss> loss;            // joint only; unset: Huber
  double outlier_sigma = 5.0;                // stars beyond this many robust sigmas are rejected
  std::optional<int> stepwise_iterations;    // stepwise only: repetitions of steps 3-4 (unset: 3)
  RefractionMode refraction = RefractionMode::kNone;
  // Where the zenith search starts (unit vector, ICRS axes); unset: searched blind.
  std::optional<Eigen::Vector3d> refraction_zenith_start_icrs;
  double sigma_floor_px = 0.0;               // joint only: per-star sigma floor (px)
  int pixel_phase_harmonics = 0;             // joint only: centroid pixel-phase harmonics per axis
  // Joint only: the distortion degree chosen by the data (calibrate/model_selection.h: K-fold
  // cross-validation over frames, an information criterion for few frames, capped by the stars
  // and the field fill) instead of distortion_degree; each hold-out fold chooses its own.
  bool select_degree = false;
  // With select_degree: also choose the ground models (sigma floor, pixel phase, and the
  // refraction estimate for frames without a site); sigma_floor_px, pixel_phase_harmonics and
  // refraction must then be left at their defaults.
  bool select_ground_models = false;
  // Threads of the selection's cross-validation folds and of the joint fit's per-frame sums
  // (results do not depend on it).
  int selection_threads = 1;
  bool IsValid(std::string* error) const;
};

// Options of Run.
struct RunOptions {
  IdentifyOptions identify;
  CalibrationOptions calibration;
  bool holdout = false;            // leave-one-frame-out cross-validation after the calibration
  bool analyses = false;           // the series analyses (analysis/analyses.h) after the calibration
  analysis::AnalysisOptions analysis;
  // Folder the analyses write their tables into (<folder>/analysis/...); required with analyses.
  std::string analysis_dir;
  // Memory the run may need (bytes, pipeline/memory_estimate.h), checked before any work: 0 =
  // the memory available now; < 0 = not checked.
  int64_t memory_budget_bytes = 0;
  bool IsValid(std::string* error) const;
};

// Hooks into a run: progress, resumption, and the identification outcome as soon as it is known.
struct RunHooks {
  Progress identify_progress;                 // (frames done, frames total)
  ResumeCache* resume = nullptr;              // per-frame identification cache (`run`), or null
  int resume_batch = 8;                       // frames identified between cache writes
  // Called once every frame is identified (before the calibration), e.g. to report skipped frames.
  std::function<void(const std::vector<calibrate::FrameReport>&)> on_identified;
  // A step without a frame count begins ("joint fit", "analyses"); the returned token lives for
  // the step (e.g. an elapsed-time display that ends when it is destroyed). May be empty.
  std::function<std::shared_ptr<void>(const std::string& step)> begin_step;
  Progress holdout_progress;                  // (folds done, folds total)
};

// What a run returns.
struct RunResult {
  // One report per manifest frame: identification, and the calibration outcome (solution;
  // status "rejected" with the reason for frames the fit did not use). A report that became a
  // calibration frame handed its identified stars to that frame (one copy of the series'
  // stars): read them through IdentifiedStars(i).
  std::vector<calibrate::FrameReport> reports;
  std::vector<calibrate::CalibrationFrame> frames;  // the identified frames the calibrator used
  std::vector<int> frame_of_report;                 // report i -> index in `frames`, or -1
  double focal_start_mm = 0.0;                      // f the calibration started from
  calibrate::CalibrationResult calibration;
  std::optional<analysis::AnalysisOutcome> analyses;
  std::optional<HoldoutSummary> holdout;
  // The model choice of the all-frames calibration (CalibrationOptions::select_degree).
  std::optional<calibrate::ModelSelection> model_selection;
  int distortion_degree = 0;                        // the degree calibrated (chosen or given)
  ParityResolution parity;                          // the readout parity calibrated with (parity.h)
  SeriesMasks masks;                                // bad pixels masked on image frames (hot-pixel map)
  std::vector<std::string> warnings;                // what was skipped or held, one line each
  // What identification found that the manifest did not give, one line each (e.g. "focal
  // length 25.03 mm identified in 8 frames" when camera.focal_length_mm is absent).
  std::vector<std::string> notes;

  // The identified stars of report i (in its calibration frame, or in the report).
  const std::vector<identify::StarObservation>& IdentifiedStars(size_t report) const;

  // calibration.json (SPEC section 5): the calibration with the analyses' temperature and
  // colour models, and `provenance`.
  nlohmann::json CalibrationJson(const nlohmann::json& provenance) const;
};

// The joint fit's options the calibration options describe (the degree given, not chosen).
calibrate::JointOptions JointOptionsFor(const CalibrationOptions& options);

// The calibrator the options describe, for frames of `manifest`'s camera starting at
// focal_start_mm. With select_degree every call chooses its model first; the first call's
// choice is kept in *first_selection (may be null). Throws OptionsError for options the
// manifest rules out (refraction estimate with a site).
Calibrator MakeCalibrator(const CalibrationOptions& options, const series::Manifest& manifest, double focal_start_mm,
                          std::shared_ptr<std::optional<calibrate::ModelSelection>> first_selection = nullptr);

// The identification reports with the calibration's outcome per frame (solution; status
// "rejected" with the reason for frames the fit did not use); pass them with std::move when
// they are not needed after (a long series' reports hold every identified star).
std::vector<calibrate::FrameReport> WithCalibrationOutcome(std::vector<calibrate::FrameReport> reports,
                                                           const calibrate::CalibrationResult& result,
                                                           const std::vector<int>& frame_of_report);

// Runs the pipeline on the frames of `manifest` (camera, site and frames; frames give
// in-memory detections or an image, or the files that hold them). Throws OptionsError on
// invalid options, SolveError when no frame can be calibrated; frame-level problems are
// reported per frame.
RunResult Run(const RunOptions& options, const series::Manifest& manifest, const catalog::Catalog& catalog,
              const RunHooks& hooks = {});

// Writes the files of a run into out_dir (atomically, each): calibration.json (with
// `provenance`), frames.csv, stars.csv, hot_pixels.csv when the series hot-pixel map was
// searched for (image frames), and with a hold-out holdout.csv, holdout.json,
// holdout_stars.csv. The analyses wrote analysis/ already. Returns the names written.
std::vector<std::string> WriteRunOutputs(const RunResult& result, const std::string& out_dir,
                                         const nlohmann::json& provenance, double pixel_pitch_um);

}  // namespace starcal::pipeline
