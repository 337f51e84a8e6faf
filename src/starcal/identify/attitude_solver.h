#pragma once
// The one weighted per-frame attitude solver: lost-in-space verification (lis_verify.cc),
// guided matching (guided_match.cc) and the calibration's per-frame fits (calibrate/frame_fit.h)
// all call SolveAttitude; do not write another.
//
// Model (SPEC eq. (1), tangent plane). Star i has the apparent unit direction s_i (ICRS axes)
// and the measured tangent-plane position p_i (distortion already applied by the caller, e.g.
// p = u + D(u) in calibrate, p = pixel - centre in lost-in-space). With v_i = R s_i
// (R = cam_from_icrs), X_i = v_x / v_z, Y_i = v_y / v_z, the weighted residual is
//     r_i = (p_i - c - f (X_i, Y_i)) / sigma_i
// for the principal point c and focal length f. SolveAttitude minimises sum |r_i|^2 over a small
// rotation theta (camera frame, R <- exp([theta]x) R) and optionally c (2) and f (1).
// Since d v = theta x v,
//     d(f X)/d theta = f (-X Y, 1 + X^2, -Y),   d(f Y)/d theta = f (-(1 + Y^2), X Y, X),
//     d r / d c = -I / sigma,                    d r / d f = -(X, Y) / sigma.
// Gauss-Newton: delta = -(J^T J)^-1 J^T r over the fitted parameters, until |delta theta| and
// |delta (c, f)| fall below the tolerances. The covariance is (J^T J)^-1 of the last normal
// matrix, in the units of the stated sigmas.
//
// Units: one length unit L of the caller's choosing for p, sigma, c and f (calibrate: mm;
// lost-in-space: px). Angles in radians. No outlier rejection here: callers that reject stars
// (calibrate/fixed_camera_attitudes.cc, the matching loops of identify) refit on the kept ones.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace starcal::identify {

// The stars of one frame.
struct AttitudeStars {
  std::vector<Eigen::Vector2d> position;         // measured tangent-plane position p_i (L)
  std::vector<Eigen::Vector3d> directions_icrs;  // apparent unit directions s_i (ICRS axes)
  std::vector<double> sigma;                     // 1-sigma per axis (L, > 0); empty = all 1
};

// Which parameters are free and when Gauss-Newton stops.
struct AttitudeSolverOptions {
  bool fit_principal_point = false;      // free c (else held at the start value)
  bool fit_focal_length = false;         // free f (else held at the start value)
  int max_iterations = 20;               // Gauss-Newton iterations at the most
  double rotation_tolerance_rad = 1e-13; // stop when |delta theta| is below this ...
  double length_tolerance = 1e-10;       // ... and |delta (c, f)| below this (L)
};

// Outcome of SolveAttitude. On failure (too few stars, a singular normal matrix) ok is false
// and the fields hold the last finite iterate.
struct AttitudeSolution {
  bool ok = false;
  Eigen::Quaterniond cam_from_icrs = Eigen::Quaterniond::Identity();
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();  // c (L)
  double focal_length = 0.0;                                  // f (L)
  // Covariance of [theta_x, theta_y, theta_z (rad, camera frame), c_x, c_y, f (L)] for the
  // fitted parameters (others have zero rows and columns).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  std::vector<Eigen::Vector2d> residual;  // unweighted p_i - c - f (X_i, Y_i) (L)
  double sum_sq = 0.0;                    // sum of |residual_i|^2 (L^2)
};

// Gauss-Newton from the start attitude, principal point and focal length (see the model above).
// Needs 2 n >= (number of fitted parameters) + 2.
AttitudeSolution SolveAttitude(const AttitudeStars& stars, const Eigen::Quaterniond& start,
                               const Eigen::Vector2d& principal_point, double focal_length,
                               const AttitudeSolverOptions& options);

}  // namespace starcal::identify
