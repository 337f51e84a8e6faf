#pragma once
// Catalogue-free synthetic series for the analysis tests: stars at random pixels, true
// directions from a TRUE camera whose f follows sensor T4, platform rotation or Earth-rotation
// drift, spectral classes with an optional lateral colour, Gaussian centroid noise.
#include <map>
#include <string>
#include <vector>

#include "starcal/analysis/attitude_accuracy.h"
#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/camera/camera_model.h"

namespace starcal::analysis::testing {

struct SeriesSpec {
  int series = 3, frames = 8, stars = 150;
  double sigma_um = 0.3;
  double step_deg = 10.0;            // rotation mode platform step
  bool static_mode = false;          // sky drifts about ICRS Z at the sidereal rate, 4 s apart
  double t_start_c = 15, t_end_c = 35;  // T4 over all frames, linearly
  double focal_slope_um_per_c = 1.2, reference_c = 20;
  std::map<char, double> lateral_colour_um;  // class -> radial shift at the half diagonal
  uint64_t seed = 7;
};

struct Series {
  camera::CameraModel truth;         // at the reference temperature
  std::vector<calibrate::CalibrationFrame> frames;
  std::vector<FrameContext> contexts;
  std::vector<Eigen::Quaterniond> true_attitudes;
};

// OG-VT sensor, Brown-Conrady truth (~1.5 um RMS beyond a pinhole).
camera::CameraModel TruthCamera();
Series MakeSeries(const SeriesSpec& spec);

// The joint calibration of a series with its defaults, a distortion polynomial of `degree`,
// the first 125 mm focal-length guess.
calibrate::CalibrationResult CalibrateSeries(const Series& s, int degree = 5);

}  // namespace starcal::analysis::testing
