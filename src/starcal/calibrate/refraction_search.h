#pragma once
// Start value of the zenith for the refraction estimate (refraction_model.h) when none is given.
//
// Around a converged fit without refraction, the residual vector r (whitened, 2N) and the
// Jacobian J of every other parameter (attitudes, intrinsics, distortion; whitened, 2N x m) are
// fixed. For a candidate zenith z the refraction residual is linear in A: r(A) = r + A g(z). The
// part of g that the other parameters cannot absorb is g_perp = (I - Q Q^T) g (Q: orthonormal
// basis of J's columns); the best A is -g_perp.r / |g_perp|^2 and the chi^2 drop is
// (g_perp.r)^2 / |g_perp|^2 (the profile likelihood of z to first order). The search evaluates it
// on a Fibonacci lattice of the sphere, keeps zeniths with A > 0 and every star above the
// minimum elevation, then refines on a local grid around the best point.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace starcal::calibrate {

// One used star of the linearised problem.
struct ZenithSearchStar {
  Eigen::Vector3d direction_icrs;  // unrefracted unit vector, ICRS axes
  Eigen::Matrix3d cam_from_icrs;   // its frame's attitude (rotation matrix)
  double focal_length_mm = 0.0;    // f of its series (mm)
  double sigma_mm = 0.0;           // 1-sigma per axis (mm), the whitening of r and J
};

struct ZenithSearchResult {
  bool found = false;              // a zenith with A > 0 above every star's horizon exists
  Eigen::Vector3d zenith_icrs = Eigen::Vector3d::UnitZ();  // best zenith (unit, ICRS axes)
  double a_rad = 0.0;              // best A at that zenith (rad)
  double chi2_drop = 0.0;          // first-order chi^2 reduction at the best zenith
  double chi2_drop_runner_up = 0.0;  // best drop at least 20 deg away from the best zenith
};

// stars: N used stars; residual: whitened residual (2N, star-major, [x, y] per star, the sign of
// star_cost.h: measured-side minus predicted); other_jacobian: 2N x m whitened Jacobian of all
// other parameters. min_elevation_rad: stars below it rule a zenith out. points: lattice size.
ZenithSearchResult SearchZenith(const std::vector<ZenithSearchStar>& stars, const Eigen::VectorXd& residual,
                                const Eigen::MatrixXd& other_jacobian, double min_elevation_rad, int points);

}  // namespace starcal::calibrate
