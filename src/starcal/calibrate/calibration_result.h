#pragma once
// What a calibrator returns: the camera in the documented gauge, per-frame attitudes, per-star
// residuals, uncertainties and fit statistics.
#include <Eigen/Core>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibration/pixel_phase.h"
#include "starcal/calibrate/refraction_model.h"
#include "starcal/camera/camera_model.h"

namespace starcal::calibrate {

using ::starcal::PixelPhaseCorrection;

struct CalibrationResult {
  std::string method;                       // "joint" or "stepwise"
  camera::CameraModel camera;               // gauge-fixed polynomial (or pinhole) model
  // What `camera` is when there are several series (joint fit: the pooled camera; stepwise: the
  // first series'), written as calibration.json fit.camera_definition.
  std::string camera_definition = "single series";
  // Parameter vector the covariance refers to: [u0_mm, v0_mm, f_mm, c_1 .. c_K] of `camera`,
  // c the free distortion coordinates (um, gauge.h). Empty if unknown.
  std::vector<std::string> parameter_names;
  Eigen::VectorXd parameters;
  Eigen::MatrixXd covariance;               // of `parameters` (mm^2, um^2)
  // 1-sigma (um) of each full distortion coefficient [du..., dv...], from the covariance.
  Eigen::VectorXd distortion_sigma_um;
  std::vector<SeriesIntrinsics> series;     // per series x0, y0, f
  std::vector<FrameSolution> frames;        // same order as the input frames
  std::vector<StarSolution> stars;          // every star of every frame, frame-major
  FitStatistics fit;
  // Refraction estimated from the stars (joint fit with JointOptions::refraction.estimate);
  // `estimated` false otherwise. Star directions of the frames are unrefracted; apply it to them.
  RefractionEstimate refraction;
  // Pixel-phase centroid bias (JointOptions::pixel_phase_harmonics > 0); applies to centroids of
  // the same detector and centroider (the frames' measured_px), not to the camera model.
  PixelPhaseCorrection pixel_phase;
  nlohmann::json details;                   // method-specific tables (stepwise per-frame fits)
};

}  // namespace starcal::calibrate
