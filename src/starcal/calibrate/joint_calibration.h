#pragma once
// Joint calibration: one least-squares problem over all frames (own reduced-camera
// Levenberg-Marquardt, internal/joint_solver.h): per-series principal
// point and focal length, one gauge-fixed polynomial distortion shared by all frames, and one
// attitude per frame; robust loss, iterative outlier rejection and the parameter covariance.
// Each star contributes the residual of star_cost.h.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/calibrate/refraction_model.h"
#include "starcal/camera/sensor_geometry.h"

namespace starcal::calibrate {

struct JointOptions {
  int distortion_degree = 5;          // 0: pinhole only (no distortion)
  bool intrinsics_per_series = true;  // each series its own x0, y0, f (shared distortion)
  std::string loss = "huber";         // huber | cauchy | none (on whitened residuals)
  double loss_scale = 3.0;            // robust loss scale, in sigma units
  double outlier_threshold = 5.0;     // stars beyond this many robust sigmas are rejected
  int outlier_rounds = 3;             // reject-and-refit rounds
  double default_sigma_um = 0.3;      // 1-sigma per axis when a star has no sigma (um)
  // Added in quadrature to each star's centroid sigma (px): errors the detector does not know
  // (seeing, catalogue positions), so bright stars with tiny formal sigmas do not dominate.
  double sigma_floor_px = 0.0;
  // Pixel-phase (S-curve) centroid bias, pixel_phase.h: 0 = off, K = harmonics per axis fitted
  // jointly (needs distortion_degree >= 1). The result's `pixel_phase` holds the estimate.
  int pixel_phase_harmonics = 0;
  int min_stars_per_frame = 6;        // frames with fewer used stars are dropped
  int max_iterations = 50;            // Levenberg-Marquardt iterations per round
  // A solve stops when an iteration lowers the cost by less than this fraction (Ceres'
  // function_tolerance); 1e-7 of chi2 is far below any parameter's sigma.
  double function_tolerance = 1e-7;
  int num_threads = 1;                // threads of the per-frame sums (same result for any count)
  // Ground frames without a site: estimate one shared zenith and refraction law (off by default;
  // refraction_model.h). The result's `refraction` holds the estimate.
  RefractionFitOptions refraction;
  // Continuation in degree: the odd degrees 3, 5, .. below distortion_degree are fitted first
  // (Huber loss, no rejection), each started from the converged one below, so that the principal
  // point and f reach the basin of the full model instead of a local minimum near the start.
  bool degree_continuation = true;
  // Principal point held at held_principal_point_mm (sensor mm from the centre) in every series
  // instead of fitted (data that cannot determine it: one frame, a small field; see
  // model_selection.h). Its covariance rows are then zero.
  bool hold_principal_point = false;
  Eigen::Vector2d held_principal_point_mm = Eigen::Vector2d::Zero();
  bool IsValid(std::string* error) const;
};

// Calibrates on identified frames. `nominal_focal_length_mm` starts f. Throws SolveError when
// no frame is usable, OptionsError on invalid options.
CalibrationResult CalibrateJoint(const std::vector<CalibrationFrame>& frames,
                                 const camera::SensorGeometry& sensor,
                                 double nominal_focal_length_mm, const JointOptions& options);

}  // namespace starcal::calibrate
