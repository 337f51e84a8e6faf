#pragma once
// OpenCV-style camera (camera matrix + distortion coefficients) fitted to a starcal camera.
//
// OpenCV's pinhole model (calib3d documentation) maps an UNDISTORTED normalised point
// (x', y') = (X/Z, Y/Z) to the DISTORTED pixel where it is measured:
//     r^2 = x'^2 + y'^2,  g = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
//     x'' = x' g + 2 p1 x' y' + p2 (r^2 + 2 x'^2) + s1 r^2 + s2 r^4,
//     y'' = y' g + p1 (r^2 + 2 y'^2) + 2 p2 x' y' + s3 r^2 + s4 r^4
//     x_px = fx x'' + cx,  y_px = fy y'' + cy
// starcal maps the other way (measured -> corrected, camera_model.h). The fit takes measured
// pixels p on a grid over the sensor, their starcal directions (x', y') = TangentPlaneMm(p) / f,
// and finds fx, fy, cx, cy and the coefficients minimising sum |OpenCV(x', y') - p|^2 (px),
// with Ceres. Pixel coordinates are the same in both (0-based, integer at pixel centres). A
// flipped readout parity (sensor_geometry.h) is carried as fx < 0 (a camera matrix with a
// negative determinant; cv::projectPoints and cv::undistortPoints take it as it is).
#include <array>
#include <optional>
#include <string>

#include "starcal/camera/camera_model.h"

namespace starcal::exports {

// Which OpenCV distortion vector to fit.
enum class OpenCvDistortion {
  kStandard,  // k1 k2 p1 p2 k3 (5 coefficients)
  kRational,  // k1 k2 p1 p2 k3 k4 k5 k6 (8 coefficients, CALIB_RATIONAL_MODEL)
  kThinPrism, // k1 k2 p1 p2 k3 0 0 0 s1 s2 s3 s4 (12 coefficients, CALIB_THIN_PRISM_MODEL)
  kAuto       // standard, or the richer model that halves the maximum fit error
};

// Options of FitOpenCvCamera.
struct OpenCvFitOptions {
  OpenCvDistortion distortion = OpenCvDistortion::kAuto;
  int fit_grid_cols = 65;    // pixel grid the fit uses (corner to corner)
  int fit_grid_rows = 49;
  int check_grid_cols = 129; // a different, denser grid the stated errors are measured on
  int check_grid_rows = 97;
  bool IsValid(std::string* error) const;
};

// Fit errors of an OpenCV camera against the starcal model, measured on the check grid.
struct OpenCvFitError {
  double projection_rms_px = 0.0;  // |OpenCV projection of the starcal direction - pixel|
  double projection_max_px = 0.0;
  double undistortion_rms_px = 0.0;  // angle between OpenCV's undistorted ray and starcal's
  double undistortion_max_px = 0.0;  // direction of the pixel, in px (angle * f / pitch)
};

// A fitted OpenCV camera.
struct OpenCvCamera {
  int image_width_px = 0;
  int image_height_px = 0;
  double fx_px = 0.0, fy_px = 0.0, cx_px = 0.0, cy_px = 0.0;
  // OpenCV order k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 (unused ones zero).
  std::array<double, 12> distortion{};
  bool rational = false;
  bool thin_prism = false;
  // Number of coefficients written: 5, 8 or 12.
  int num_coefficients() const { return thin_prism ? 12 : rational ? 8 : 5; }
  OpenCvFitError fit_error;
  // Distorted pixel (OpenCV projection) of an undistorted normalised point (X/Z, Y/Z).
  Eigen::Vector2d ProjectNormalised(const Eigen::Vector2d& normalised) const;
  // Undistorted normalised point of a distorted pixel: OpenCV's equations inverted by Newton
  // (what cv::undistortPoints approximates by fixed-point iterations); nullopt if no
  // convergence.
  std::optional<Eigen::Vector2d> UndistortPixel(const Eigen::Vector2d& px) const;
};

// Fits an OpenCV camera to `model` (any distortion kind). Throws OptionsError for bad options
// or an invalid model, SolveError when the fit fails.
OpenCvCamera FitOpenCvCamera(const camera::CameraModel& model, const OpenCvFitOptions& options);

// Fit errors of `opencv` against `model` on a cols x rows pixel grid.
OpenCvFitError MeasureOpenCvFit(const OpenCvCamera& opencv, const camera::CameraModel& model,
                                int cols, int rows);

// OpenCV FileStorage YAML ("%YAML:1.0"): image_width, image_height, camera_matrix and
// distortion_coefficients as !!opencv-matrix, the fit errors as fields and in comments.
// `source_note` (e.g. the calibration file name) goes into a comment.
std::string OpenCvYaml(const OpenCvCamera& opencv, const std::string& source_note);

}  // namespace starcal::exports
