// The joint fit over shards (shards.h): reductions of disjoint shards add up to the whole
// series' reduction, and reduce - sum - step converges to CalibrateJoint's optimum (itself
// checked against an independent Ceres solve in joint_solver_test.cc) with its covariance.
#include <gtest/gtest.h>

#include <cmath>

#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibrate/shards.h"
#include "starcal/camera/gauge.h"
#include "starcal/core/error.h"
#include "synthetic_series.h"

namespace starcal::calibrate {
namespace {

constexpr int kShardDegree = 3;

JointOptions ShardTestOptions() {
  JointOptions o;
  o.distortion_degree = kShardDegree;
  o.intrinsics_per_series = false;
  o.degree_continuation = false;
  o.function_tolerance = 1e-12;
  o.max_iterations = 200;
  return o;
}

std::vector<std::vector<CalibrationFrame>> SplitIntoShards(const std::vector<CalibrationFrame>& frames, int shards) {
  std::vector<std::vector<CalibrationFrame>> out(shards);
  for (size_t i = 0; i < frames.size(); ++i) out[i % shards].push_back(frames[i]);
  return out;
}

TEST(Shards, ReductionsOfDisjointShardsAddUpToTheWholeSeries) {
  const camera::CameraModel truth = testing::OgvtTruth();
  const auto series = testing::MakeRotationSeries(truth, 12, 150, 0.3, 30.0, 21);
  JointOptions o = ShardTestOptions();
  o.outlier_rounds = 0;  // (a shard's outlier threshold is its own robust sigma)
  ShardCamera at = ShardCamera::Start(kShardDegree, truth.focal_length_mm * 1.001, truth.sensor);
  at.parameters[0] = 0.01, at.parameters[1] = -0.02;
  const ShardReduction whole = ReduceShard(series.frames, truth.sensor, at, o);
  ShardReduction sum;
  for (const auto& shard : SplitIntoShards(series.frames, 3)) sum += ReduceShard(shard, truth.sensor, at, o);
  ASSERT_EQ(whole.information.rows(), 3 + camera::GaugeFixedPolynomial(kShardDegree, truth.sensor).num_free());
  EXPECT_EQ(sum.frames_used, 12);
  EXPECT_EQ(sum.observations, whole.observations);
  EXPECT_EQ(whole.observations, 12 * 150);
  EXPECT_NEAR(sum.cost, whole.cost, 1e-9 * whole.cost);
  EXPECT_LT((sum.information - whole.information).norm(), 1e-9 * whole.information.norm());
  EXPECT_LT((sum.gradient - whole.gradient).norm(), 1e-9 * whole.gradient.norm());
  // Away from the optimum the gradient is not small: the test is not vacuous.
  EXPECT_GT(whole.gradient.norm(), 1.0);
}

TEST(Shards, FitConvergesToTheJointFitWithItsCovariance) {
  const camera::CameraModel truth = testing::OgvtTruth();
  const auto series = testing::MakeRotationSeries(truth, 12, 150, 0.3, 30.0, 22);
  const JointOptions o = ShardTestOptions();
  const CalibrationResult joint = CalibrateJoint(series.frames, truth.sensor, truth.focal_length_mm, o);
  const auto shards = SplitIntoShards(series.frames, 4);
  const ShardFitSummary fit = FitShards(
      static_cast<int>(shards.size()),
      [&](int s, const ShardCamera& at) { return ReduceShard(shards[s], truth.sensor, at, o); },
      ShardCamera::Start(kShardDegree, truth.focal_length_mm, truth.sensor));
  EXPECT_TRUE(fit.converged);
  EXPECT_LE(fit.iterations, 8);
  ASSERT_EQ(fit.camera.parameters.size(), joint.parameters.size());
  const Eigen::VectorXd sigma = joint.covariance.diagonal().cwiseSqrt();
  for (int i = 0; i < sigma.size(); ++i) {
    EXPECT_NEAR(fit.camera.parameters[i], joint.parameters[i], 0.02 * sigma[i]) << joint.parameter_names[i];
    // The joint covariance is at unit weights, the shards' at the Huber weights: equal where
    // (almost) no star is down-weighted, as on this clean series.
    EXPECT_NEAR(std::sqrt(fit.covariance(i, i)), sigma[i], 0.01 * sigma[i]) << joint.parameter_names[i];
  }
  EXPECT_EQ(fit.reduction.observations, joint.fit.observations);
  double worst = 0, worst_cov = 0;
  for (int i = 0; i < sigma.size(); ++i) {
    worst = std::max(worst, std::abs(fit.camera.parameters[i] - joint.parameters[i]) / sigma[i]);
    worst_cov = std::max(worst_cov, std::abs(std::sqrt(fit.covariance(i, i)) / sigma[i] - 1));
  }
  std::printf("shards: %d iterations, largest difference %.2e sigma, sigma ratio - 1 %.2e, f %.6f vs %.6f\n",
              fit.iterations, worst, worst_cov, fit.camera.parameters[2], joint.parameters[2]);
  // The camera moved a long way from the start (zero distortion): the comparison is not vacuous.
  EXPECT_GT((fit.camera.parameters.tail(sigma.size() - 3)).norm(), 1.0);
}

TEST(Shards, OptionsAndShapesThatCannotApplyAreRefused) {
  const camera::CameraModel truth = testing::OgvtTruth();
  const auto series = testing::MakeRotationSeries(truth, 2, 50, 0.3, 30.0, 23);
  JointOptions o = ShardTestOptions();
  o.intrinsics_per_series = true;
  const ShardCamera at = ShardCamera::Start(kShardDegree, truth.focal_length_mm, truth.sensor);
  EXPECT_THROW(ReduceShard(series.frames, truth.sensor, at, o), OptionsError);
  o = ShardTestOptions();
  o.pixel_phase_harmonics = 2;
  EXPECT_THROW(ReduceShard(series.frames, truth.sensor, at, o), OptionsError);
  ShardCamera wrong = at;
  wrong.parameters.conservativeResize(5);
  EXPECT_THROW(ReduceShard(series.frames, truth.sensor, wrong, ShardTestOptions()), OptionsError);
  ShardReduction a = ReduceShard(series.frames, truth.sensor, at, ShardTestOptions());
  const ShardReduction b =
      ReduceShard(series.frames, truth.sensor, ShardCamera::Start(5, truth.focal_length_mm, truth.sensor),
                  ShardTestOptions());
  EXPECT_THROW(a += b, OptionsError);
  EXPECT_THROW(ReduceShard({}, truth.sensor, at, ShardTestOptions()), SolveError);
}

}  // namespace
}  // namespace starcal::calibrate
