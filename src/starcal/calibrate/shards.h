#pragma once
// The joint fit split over shards of frames (issue 18; docs/calibration.md "Shards").
//
// A shard is any subset of a series' identified frames. At a given camera (ShardCamera) each
// shard fits its frames' attitudes with the camera held and eliminates them, leaving the
// reduced normal equations of the shared camera parameters (ShardReduction, a P x P matrix and a
// P-vector, P = 3 + the free distortion coefficients). The reductions of disjoint shards add up
// (operator+=) to that of their union; StepShardCamera takes the Gauss-Newton step of the
// camera on the sum, and FitShards iterates reduce - sum - step to the joint fit's optimum.
// Memory then grows with one shard, not with the series: the way to calibrate a series larger
// than one machine, the per-frame stages (detection, identification, the shard's reduction)
// run as array jobs of a scheduler (Slurm, Dask through the Python bindings' starcal.Shard),
// only ShardCamera (to the jobs) and ShardReduction (back) cross between them.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/camera/sensor_geometry.h"

namespace starcal::calibrate {

// The camera the shards are reduced at: the joint fit's parameters in CalibrationResult's
// order, [principal_point_u_mm, principal_point_v_mm, focal_length_mm, distortion_free_1_um, ..]
// (the gauge-fixed free coefficients of a polynomial of `distortion_degree`; 3 values at degree 0).
struct ShardCamera {
  int distortion_degree = 0;
  Eigen::VectorXd parameters;
  // The camera of a joint calibration (its method must be "joint", one series, no refraction
  // or pixel-phase estimate); throws OptionsError otherwise.
  static ShardCamera FromResult(const CalibrationResult& result);
  // A pinhole (degree 0) or zero-distortion camera of `degree` at f and the sensor centre.
  static ShardCamera Start(int degree, double focal_length_mm, const camera::SensorGeometry& sensor);
};

// One shard's reduced normal equations of the camera, or the sum of several.
struct ShardReduction {
  int distortion_degree = 0;
  Eigen::MatrixXd information;  // S (P x P), whitened residuals, attitudes eliminated
  Eigen::VectorXd gradient;     // g (P): S dp = -g is the Gauss-Newton step of the camera
  double cost = 0.0;            // 1/2 sum rho(|r|^2) of the used stars (the options' loss)
  double chi2 = 0.0;            // sum |r|^2 of the used stars (whitened, unit weights)
  int frames = 0;               // frames given
  int frames_used = 0;          // frames with enough used stars (their attitudes eliminated)
  int observations = 0;         // used stars
  int rejected = 0;             // stars rejected as outliers
  bool sigma_known = true;      // every star had a centroid sigma (else the default sigma)
  // Adds a disjoint shard's reduction (same degree; an empty one takes the other's shape).
  // Throws OptionsError for different degrees.
  ShardReduction& operator+=(const ShardReduction& other);
};

// The options a shard reduction accepts: JointOptions with one series (intrinsics_per_series
// false), no refraction or pixel-phase estimate, no held principal point. Fills *error.
bool ShardOptionsAreValid(const JointOptions& options, std::string* error);

// Reduces `frames` at camera `at` (its degree; the options' distortion_degree is not used): the
// attitudes start at the frames' cam_from_icrs and are fitted with the camera held, outliers
// rejected within the shard as the joint fit does (options.outlier_rounds, threshold). Throws
// OptionsError for options ShardOptionsAreValid refuses, SolveError when no frame is usable.
ShardReduction ReduceShard(const std::vector<CalibrationFrame>& frames, const camera::SensorGeometry& sensor,
                           const ShardCamera& at, const JointOptions& options);

// The Gauss-Newton step on summed reductions: parameters - S^-1 g. Throws SolveError when S is
// singular (too few frames or stars for the degree).
ShardCamera StepShardCamera(const ShardCamera& at, const ShardReduction& total);

// The covariance of the camera parameters from the reduction at the optimum: S^-1, scaled by
// the unit-weight variance chi2 / (2 observations - 3 frames_used - P) when the stars' sigmas
// were not known (as CalibrateJoint does).
Eigen::MatrixXd ShardCovariance(const ShardReduction& total);

// What FitShards did.
struct ShardFitSummary {
  ShardCamera camera;                // the last camera
  ShardReduction reduction;          // the sum of the shards' reductions at it
  Eigen::MatrixXd covariance;        // ShardCovariance of that sum
  int iterations = 0;                // reduce - sum - step rounds
  bool converged = false;            // the last step was below step_tolerance_sigma of every sigma
  std::vector<double> cost;          // summed cost at each camera tried
};

// Iterates: every shard reduced at the camera (reduce(shard, camera), e.g. ReduceShard on that
// shard's frames, in this process or gathered from array jobs), the sum stepped; a step that
// raises the summed cost is halved (at most 8 times). Stops when every parameter's step is below
// step_tolerance_sigma of its sigma, or after max_iterations.
ShardFitSummary FitShards(int num_shards, const std::function<ShardReduction(int, const ShardCamera&)>& reduce,
                          const ShardCamera& start, int max_iterations = 10, double step_tolerance_sigma = 1e-3);

}  // namespace starcal::calibrate
