#pragma once
// Model choice by the data for the joint fit (docs/calibration.md, "Model selection"): the
// distortion degree and, for frames without a site, the ground models (sigma floor, pixel phase,
// refraction estimate) are chosen by K-fold cross-validation over frames (each fold calibrates on
// the other folds' frames and fits only the attitudes of its own frames with that calibration
// held fixed), or by an information criterion when there are too few frames. What the data cannot
// determine is held and said so: the principal point from one frame, degrees beyond the stars and
// the field fill.
#include <Eigen/Core>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/camera/sensor_geometry.h"

namespace starcal::calibrate {

// How the candidates were scored.
enum class SelectionCriterion {
  kCrossValidation,       // pooled held-out residual RMS per axis (px), lower is better
  kInformationCriterion,  // BIC = n ln(chi2 / n) + p ln(n), n residuals, p parameters
};
// "cross_validation" | "information_criterion".
std::string SelectionCriterionName(SelectionCriterion criterion);

// One candidate model of the joint fit.
struct ModelCandidate {
  int distortion_degree = 0;
  double sigma_floor_px = 0.0;      // JointOptions::sigma_floor_px
  int pixel_phase_harmonics = 0;    // JointOptions::pixel_phase_harmonics
  bool refraction = false;          // JointOptions::refraction.estimate
};

// A candidate and its score.
struct CandidateScore {
  ModelCandidate model;
  bool ok = false;
  std::string reason;           // why it was not scored (fit failed in a fold)
  double score = 0.0;           // held-out RMS (px) or BIC, see SelectionCriterion
  int heldout_stars = 0;        // cross-validation: held-out stars kept over all folds
  double fit_rms_px = 0.0;      // information criterion: residual RMS per axis of the fit (px)
  int parameters = 0;           // information criterion: p
  double seconds = 0.0;         // time spent on this candidate (all folds)
};

struct ModelSelectionOptions {
  int min_degree = 1, max_degree = 6;     // degrees tried (before the caps below)
  int folds = 3;                          // K of the K-fold cross-validation over frames
  // Ceres iterations of a fold's refit, started from the all-frames solution of the degree.
  // Fewer bias the score low (the fold's camera stays nearer the all-frames one, which saw the
  // held-out frames): 1 iteration scored the real tetra3 degree 3 0.4 % lower than 5, enough to
  // change the ground models chosen inside the hold-out folds.
  int fold_max_iterations = 5;
  // JointOptions::function_tolerance of the all-frames continuation the folds start from (the
  // chosen model's final fit keeps the caller's).
  double continuation_function_tolerance = 1e-6;
  // Threads for the cross-validation folds (they run beside the all-frames continuation); each
  // fold is single-threaded and independent, so the choice and its scores do not depend on it.
  int num_threads = 1;
  int leave_one_out_max_frames = 10;      // up to this many frames: one fold per frame
  int min_frames_for_cross_validation = 4;  // fewer: the information criterion
  // A more complex candidate replaces a simpler one only when it lowers the held-out RMS by at
  // least this fraction (or the BIC by at least min_bic_drop).
  double min_relative_gain = 0.002;
  double min_bic_drop = 2.0;
  // Degree cap by the stars: residuals (2 per star) >= this many times the free distortion
  // coordinates of the degree.
  double residuals_per_distortion_coordinate = 20.0;
  // Degree cap by the field fill K_f (SPEC section 1: 20 x 20 cells) of the frames' stars, when
  // the caller gives it (NaN = unknown: no cap): below fill_for_any_degree the degree is at most
  // max_degree_small_field, below fill_for_cubic at most max_degree_tiny_field.
  double field_fill = NAN;
  double fill_for_any_degree = 0.9;
  int max_degree_small_field = 3;
  // Below fill_for_cubic (about one frame of a narrow field) the degree is at most
  // max_degree_tiny_field: a cubic fitted there extrapolates by ~2 px at the corners (measured on
  // one tetra3 frame, K_f 0.32: 1.92 px max vs the 8-frame calibration; degree 1: 0.88 px).
  double fill_for_cubic = 0.5;
  int max_degree_tiny_field = 1;
  // The SPEC's targets, named in the warnings when missed.
  double target_field_fill = 0.99;
  int target_points = 400;
  // Fewer frames than this: the principal point is held at the sensor centre (one frame cannot
  // separate it from the attitude and the distortion).
  int min_frames_free_principal_point = 2;
  // Ground-model candidates (frames without a site): tried, one after the other on top of the
  // chosen degree, when the residuals exceed their stated sigmas by this factor (unit-weight
  // sigma of the chosen fit: something unmodelled is left); refraction only when allowed.
  bool ground_models = true;
  bool refraction_allowed = false;        // the caller's frames have no site (ground or space)
  double ground_models_min_unit_weight_sigma = 1.5;
  double sigma_floor_candidate_px = 0.05;
  int pixel_phase_candidate_harmonics = 1;
  // The held-out attitude fit (as pipeline/holdout.h's defaults).
  double heldout_outlier_sigma = 5.0;
  double heldout_sigma_floor_px = 0.1;
  bool IsValid(std::string* error) const;
};

// What SelectJointModel chose and why.
struct ModelSelection {
  SelectionCriterion criterion = SelectionCriterion::kCrossValidation;
  int folds = 0;                          // cross-validation folds (0 for the criterion)
  int frames = 0, points = 0;             // input frames and identified stars
  int degree_cap = 0;                     // highest degree allowed by the stars and the fill
  JointOptions chosen;                    // the base options with the chosen model
  std::vector<CandidateScore> candidates; // every candidate scored, in the order tried
  int chosen_candidate = -1;              // index into candidates
  std::vector<std::string> warnings;      // targets missed, parameters held, caps applied
  double seconds = 0.0;                   // wall time of the selection
};

// Chooses the model of the joint fit for `frames`. `base` gives everything else (loss, outlier
// threshold, threads); its degree, floor, pixel phase and refraction are replaced by the choice.
// Throws OptionsError on invalid options, SolveError when no candidate can be fitted.
ModelSelection SelectJointModel(const std::vector<CalibrationFrame>& frames, const camera::SensorGeometry& sensor,
                                double nominal_focal_length_mm, const JointOptions& base,
                                const ModelSelectionOptions& options);

// calibration.json fit.model_selection: criterion, folds, caps, every candidate with its score,
// the chosen one, the warnings.
nlohmann::json ModelSelectionJson(const ModelSelection& selection);

// Human-readable lines (one per candidate, the chosen one marked, then the warnings).
std::vector<std::string> ModelSelectionLines(const ModelSelection& selection);

}  // namespace starcal::calibrate
