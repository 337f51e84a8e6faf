#pragma once
// Per-frame least squares of the paper's stepwise method: attitude (3 angles) with optionally
// the principal point (u0, v0) and the focal length f, for one frame's stars, with the
// distortion held at a given value. Model and residual as in star_cost.h (tangent plane, mm).
// The solver is identify::SolveAttitude (identify/attitude_solver.h, its maths there); this is
// calibrate's interface to it in sensor millimetres.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace starcal::calibrate {

struct FrameFitInput {
  std::vector<Eigen::Vector2d> measured_mm;    // measured sensor positions (mm)
  std::vector<Eigen::Vector3d> directions_icrs;  // apparent unit vectors (ICRS axes)
  std::vector<double> sigma_mm;                // 1-sigma per axis (mm)
  std::vector<Eigen::Vector2d> distortion_mm;  // D at each measured position (mm); empty = 0
};

struct FrameFitResult {
  bool ok = false;
  Eigen::Quaterniond cam_from_icrs = Eigen::Quaterniond::Identity();
  double u0_mm = 0, v0_mm = 0, f_mm = 0;
  // Covariance of [theta_x, theta_y, theta_z (rad, camera frame), u0, v0 (mm), f (mm)] for the
  // parameters that were fitted (others have zero rows); from the stated sigmas.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double rms_um = 0;                           // residual RMS per axis (um)
  std::vector<Eigen::Vector2d> residual_mm;    // (u - u0 + D) - f X/Z per star
};

// Gauss-Newton from the start values (20 iterations at the most, to 1e-13 rad and 1e-10 mm);
// fit_principal_point and fit_focal_length choose the 6-, 4- or 3-parameter variant of the paper.
FrameFitResult FitFrame(const FrameFitInput& input, const Eigen::Quaterniond& start,
                        double u0_mm, double v0_mm, double f_mm, bool fit_principal_point,
                        bool fit_focal_length);

}  // namespace starcal::calibrate
