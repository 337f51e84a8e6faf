#pragma once
// Distortion comparisons over the sensor: per-spectral-class residual fields (paper fig. 17),
// per-series distortion at different temperatures with f per series and with f held fixed
// (fig. 15-16), and the calibrated distortion against a design (theoretical) grid (fig. 13-14).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/camera/camera_model.h"

namespace starcal::analysis {

// A smooth field over the sensor: full polynomials of `degree` per axis in (s, t) = (u, v) / R
// (R = half diagonal), fitted by least squares to residuals (um), with coefficient covariance.
struct ResidualField {
  bool ok = false;
  int degree = 1;
  int stars = 0;
  double radius_mm = 1;          // R
  double rms_um = 0;             // RMS per axis of the residuals about the field
  Eigen::VectorXd cu, cv;        // coefficients (um) of the u and v components
  Eigen::MatrixXd covariance;    // of each axis' coefficients (same for u and v), um^2
  Eigen::MatrixXd normal;        // normal matrix A^T A of the basis at the stars (dimensionless)
  double sum_squares_um2 = 0;    // residual sum of squares about the field, both axes (um^2)
  Eigen::Vector2d ValueUm(const Eigen::Vector2d& sensor_mm) const;
  Eigen::RowVectorXd Basis(const Eigen::Vector2d& sensor_mm) const;
};

// Fits a ResidualField; ok = false with fewer than 3x the parameters of stars.
ResidualField FitResidualField(const std::vector<Eigen::Vector2d>& sensor_mm,
                               const std::vector<Eigen::Vector2d>& residual_um, int degree, double radius_mm);

struct SpectralClassOptions {
  int degree = 1;                 // per-class field degree (1: shift, scale, rotation, shears)
  int min_stars = 30;             // classes with fewer used stars are skipped
  std::string classes = "BAFGKM"; // classes analysed, in this order
  char reference_class = 'K';     // the class the differences are also taken against
  // The colour term (colour_model.h) goes into the camera model when the test of per-class
  // fields against one common field gives a p-value below this.
  double colour_max_p_value = 1e-3;
  bool IsValid(std::string* error) const;
};

struct ClassField {
  char spectral_class = '?';
  int stars = 0;
  bool ok = false;
  std::string reason;             // why skipped
  ResidualField field;
};

struct SpectralClassAnalysis {
  bool ok = false;
  std::string reason;
  ResidualField mean;             // all used stars
  std::vector<ClassField> classes;
};

// Fits the residual field of each class (used stars of `result`, class from the catalogue).
SpectralClassAnalysis AnalyseSpectralClasses(const std::vector<calibrate::CalibrationFrame>& frames,
                                             const calibrate::CalibrationResult& result,
                                             const SpectralClassOptions& options);

// Mean over the four sensor corners of the radial component (outward from the centre) of
// a - b (um), and its 1-sigma: var_a + var_b for independent fits, var_a - var_b when b was
// fitted to a superset of a's stars with the same model (nested least squares).
struct EdgeDifference {
  double radial_um = 0, sigma_um = 0;
};
EdgeDifference CornerRadialDifference(const ResidualField& a, const ResidualField& b,
                                      const camera::SensorGeometry& sensor, bool b_is_superset_of_a);

// Distortion of one series calibrated alone.
struct SeriesDistortion {
  std::string series;
  double temperature_c = 0;       // mean of the chosen sensor over the series' frames
  bool ok = false;
  std::string reason;
  camera::CameraModel camera;
};

// Calibrates each series alone (joint fit, its own x0, y0, f, distortion).
std::vector<SeriesDistortion> FitSeriesDistortions(const std::vector<calibrate::CalibrationFrame>& frames,
                                                   const camera::SensorGeometry& sensor, double focal_start_mm,
                                                   const calibrate::JointOptions& options,
                                                   const std::string& temperature_sensor);

// Distortion (um) of `camera` at a pixel; with f held at `fixed_focal_mm` instead of the
// camera's own f, the distortion that gives the same directions:
//   D' = (f_fixed / f) (u - u0 + D) - (u - u0).
Eigen::Vector2d DistortionUm(const camera::CameraModel& camera, const Eigen::Vector2d& px);
Eigen::Vector2d DistortionFocalFixedUm(const camera::CameraModel& camera, double fixed_focal_mm,
                                       const Eigen::Vector2d& px);

// One design-grid point compared.
struct DesignPoint {
  Eigen::Vector2d px;
  Eigen::Vector2d design_um, calibrated_um, difference_um;  // difference after the gauge fields
};
struct DesignComparison {
  std::vector<DesignPoint> points;
  double mean_um = 0, rms_um = 0, max_um = 0;  // of |difference|
  Eigen::Vector2d mean_difference_um = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 6, 1> gauge_removed_um = Eigen::Matrix<double, 6, 1>::Zero();  // g0..g5 (camera/gauge.h)
};
// Reads a design grid CSV `x_px,y_px,dx_um,dy_um` (D in the SPEC sign: corrected = measured +
// D) and compares it with the camera's distortion, after removing the least-squares fit of the
// six unobservable gauge fields (shift, scale, roll, two tilts) from the difference. Throws
// InputError naming the file on a malformed grid (missing column, bad number, point off the
// sensor, fewer than 12 points).
DesignComparison CompareWithDesign(const camera::CameraModel& camera, const std::string& design_csv_path);

// The points of a design grid CSV (px and design_um set), checked as CompareWithDesign checks
// them (columns, numbers, >= 12 points; the sensor bounds too when `sensor` is given). Commands
// call it while validating their options, before any work.
std::vector<DesignPoint> ReadDesignGrid(const std::string& design_csv_path,
                                        const camera::SensorGeometry* sensor = nullptr);

}  // namespace starcal::analysis
