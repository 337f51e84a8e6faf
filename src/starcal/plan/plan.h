#pragma once
// Campaign planning (`starcal plan`, SPEC section 6, docs/planning.md): what a planned series
// will deliver before anyone observes. For every planned frame (pointing, time, temperatures)
// the stars the camera will see are predicted with the simulator's own selection
// (sim::StarsOnSensor: catalogue to max_magnitude, apparent places, site refraction, the N
// brightest on the sensor). Their noise-free centroids, with the planned centroid sigma, go
// through the real joint fit (calibrate::CalibrateJoint, no robust loss, no outlier rounds): at
// the truth the residuals vanish, so the fit's covariance is the inverse Fisher information of
// the very estimator `starcal calibrate` runs, in its gauge. From it: sigmas of x0, y0, f, the
// expected gauge-free mapping error, the attitude sigmas after calibration, and K_f.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "starcal/analysis/field_fill.h"
#include "starcal/astrometry/apparent_places.h"
#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/camera/camera_model.h"
#include "starcal/catalog/catalog.h"
#include "starcal/series/manifest.h"

namespace starcal::plan {

// What is planned and how it is judged.
struct PlanOptions {
  int stars_per_frame = 300;        // the N brightest catalogue stars on the sensor per frame
  double centroid_sigma_um = 0.3;   // 1-sigma per axis of a centroid (um)
  int distortion_degree = 5;        // joint fit's gauge-fixed polynomial (0: pinhole)
  analysis::FillGrid grid;          // K_f grid (paper: 20 x 20)
  double target_fill = 0.99;        // frames_needed: K_f to reach
  int min_points = 400;             // frames_needed: points to reach
  // Frame counts of the accuracy table (first N frames in manifest order); empty = automatic
  // (1, 2, 3, 5, 10, 20, 30, 50, 100 below the total, and the total).
  std::vector<int> table_frame_counts;
  astrometry::ApparentPlaceOptions physics;  // apparent places (as `calibrate` uses them)
  bool IsValid(std::string* error) const;
};

// Predicted accuracy of a calibration from the first `frames` planned frames.
struct PredictedAccuracy {
  int frames = 0;                               // planned frames used
  int stars = 0;                                // predicted stars over them
  bool determined = false;                      // the information matrix is positive definite
  Eigen::Vector2d principal_point_sigma_um = Eigen::Vector2d::Constant(NAN);  // x0, y0
  double focal_length_sigma_um = NAN;
  double mapping_error_rms_um = NAN;            // expected RMS over the sensor (gauge-free)
  double mapping_error_max_um = NAN;            // largest per-point expected RMS on the grid
  // RMS over the frames of the per-frame attitude 1-sigma about camera X, Y, Z (arcsec): with
  // the calibration held fixed (what the calibrated tracker reaches frame to frame: the
  // calibration's error moves every frame by nearly the same rotation in camera axes, an
  // alignment, which a comparison after the best common rotation removes), and marginal
  // (calibration uncertainty included, the common rotation with it).
  Eigen::Vector3d attitude_sigma_arcsec = Eigen::Vector3d::Constant(NAN);
  Eigen::Vector3d attitude_sigma_marginal_arcsec = Eigen::Vector3d::Constant(NAN);
  double residual_rms_um = NAN;                 // expected residual RMS per axis after the fit
  double field_fill = 0;                        // cumulative K_f of these frames
};

// Per-frame part of a plan.
struct PlannedFrameOutcome {
  std::string id, series;
  int stars = 0;                                // predicted stars on the sensor
  double field_fill = 0, cumulative_field_fill = 0;
  Eigen::Vector3d attitude_sigma_arcsec = Eigen::Vector3d::Constant(NAN);  // calibration fixed, X Y Z
  Eigen::Vector3d attitude_sigma_marginal_arcsec = Eigen::Vector3d::Constant(NAN);
};

// Frames needed to reach the K_f and points targets.
struct FramesNeeded {
  int in_order = -1;                            // first N frames of the plan; -1: never
  analysis::Selection selection;                // fewest frames (analysis::SelectFrames)
};

// A whole plan.
struct Plan {
  PredictedAccuracy predicted;                  // all frames
  std::vector<PlannedFrameOutcome> frames;
  std::vector<int> points_per_cell;             // grid.rows x grid.cols, row-major
  FramesNeeded frames_needed;
  std::vector<PredictedAccuracy> by_frames;     // the accuracy table
};

// The planned frames as the calibrator would receive them: per frame the predicted stars with
// their noise-free pixel positions under the nominal (pinhole) camera of the manifest, the
// planned sigma and the apparent directions; cam_from_icrs from the pointing_hint. Frames of a
// manifest read with series::FrameData::kPlanned. Throws InputError for frames without pointing.
std::vector<calibrate::CalibrationFrame> PredictFrames(const series::Manifest& manifest,
                                                       const catalog::Catalog& catalog,
                                                       const PlanOptions& options);

// The nominal camera of a manifest (pinhole, principal point at the centre).
camera::CameraModel NominalCamera(const series::Manifest& manifest);

// Predicted accuracy of calibrating the first `frame_count` of `frames` (noise-free centroids)
// with the joint fit. Throws SolveError when no frame has enough stars.
PredictedAccuracy PredictAccuracy(const std::vector<calibrate::CalibrationFrame>& frames, int frame_count,
                                  const camera::CameraModel& nominal, const PlanOptions& options,
                                  calibrate::CalibrationResult* fit = nullptr);

// Expected mapping error (rms, max; um on the sensor) of a calibrated camera whose parameters
// [u0_mm, v0_mm, f_mm, c_1..c_K] (CalibrationResult::parameters, gauge.h free coordinates) have
// the covariance `covariance`: the pixel -> direction map linearised by central differences on
// the MappingError grid, the best common rotation projected out, E|e|^2 = tr(L C L^T).
std::pair<double, double> ExpectedMappingErrorUm(const camera::SensorGeometry& sensor, int degree,
                                                 const Eigen::VectorXd& parameters,
                                                 const Eigen::MatrixXd& covariance);

// Cumulative field fill of planned frames taken in order, and the first N frames that reach the
// K_f and points targets of `options` (-1: never).
struct FieldFillInOrder {
  std::vector<std::vector<int>> frame_cells;     // K_f grid cells holding a star, per frame
  std::vector<int> frame_points;                 // stars per frame
  std::vector<double> cumulative_field_fill;     // K_f of frames 1..i+1
  int frames_needed = -1;
};
FieldFillInOrder CumulativeFieldFill(const std::vector<calibrate::CalibrationFrame>& frames,
                                     const camera::SensorGeometry& sensor, const PlanOptions& options);

// The whole plan of a manifest read with FrameData::kPlanned. Throws OptionsError / InputError.
Plan MakePlan(const series::Manifest& manifest, const catalog::Catalog& catalog, const PlanOptions& options);

}  // namespace starcal::plan
