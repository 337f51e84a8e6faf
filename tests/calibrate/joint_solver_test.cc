// The joint fit's hand-written reduced-camera Levenberg-Marquardt (joint_solver_solve.cc) against
// an independent solve of the same robust problem by Ceres (the residual of star_cost.h in a
// ceres::Problem, Huber loss, quaternion manifolds, dense Schur), both converged tightly: the two
// minima must agree far below the parameters' 1-sigma.
#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <cmath>
#include <map>
#include <random>

#include "starcal/calibrate/internal/star_cost.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibrate/robust_stats.h"
#include "starcal/camera/gauge.h"
#include "starcal/camera/polynomial_distortion.h"
#include "synthetic_series.h"

namespace starcal::calibrate {
namespace {

constexpr int kDegree = 3;
constexpr double kHuberScale = 3.0;

// Two series of 6 frames (own x0, y0, f each; shared distortion), 150 stars a frame, 0.3 um
// noise, and 4 % of the stars moved by 3-8 um so that the Huber loss down-weights them.
std::vector<CalibrationFrame> TwoSeriesWithOutliers() {
  const camera::CameraModel truth = testing::OgvtTruth();
  auto a = testing::MakeRotationSeries(truth, 6, 150, 0.3, 30.0, 11, "s01");
  auto b = testing::MakeRotationSeries(truth, 6, 150, 0.3, 30.0, 12, "s02");
  std::vector<CalibrationFrame> frames = a.frames;
  for (auto& f : b.frames) {
    f.frame_id += "b";
    frames.push_back(f);
  }
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  const double pitch_um = truth.sensor.pixel_pitch_um;
  for (auto& f : frames)
    for (auto& s : f.stars)
      if (u(rng) < 0.04) {
        const double r_um = 3 + 5 * u(rng), phi = 2 * M_PI * u(rng);
        s.measured_px += Eigen::Vector2d(std::cos(phi), std::sin(phi)) * r_um / pitch_um;
      }
  return frames;
}

struct CeresSolution {
  std::map<std::string, std::array<double, 3>> intrinsics;
  std::vector<double> coeffs;
  std::vector<Eigen::Quaterniond> attitudes;
};

// The same problem written for Ceres from the public pieces: measured position in sensor mm,
// sigma from StarSigmaMm, the distortion rows M G of gauge.h at the measured position.
CeresSolution SolveWithCeres(const std::vector<CalibrationFrame>& frames, const camera::SensorGeometry& sensor,
                             double f0, const JointOptions& o) {
  const camera::GaugeFixedPolynomial gauge(kDegree, sensor);
  const int nc = gauge.num_free();
  const double radius_mm = sensor.NormalisationRadiusMm();
  CeresSolution sol;
  sol.coeffs.assign(nc, 0.0);
  std::vector<std::array<double, 4>> quats;
  for (const auto& f : frames) {
    const Eigen::Quaterniond q = f.cam_from_icrs.normalized();
    quats.push_back({q.w(), q.x(), q.y(), q.z()});
    sol.intrinsics[f.series] = {0, 0, f0};
  }
  size_t total = 0;
  for (const auto& f : frames) total += f.stars.size();
  std::vector<double> rows(total * 2 * nc);
  std::vector<double> mono(gauge.num_terms());
  ceres::Problem problem;
  size_t k = 0;
  for (size_t i = 0; i < frames.size(); ++i)
    for (const auto& s : frames[i].stars) {
      const Eigen::Vector2d mm = sensor.SensorMmFromPixel(s.measured_px);
      camera::PolynomialDistortion::BasisValues(kDegree, mm.x() / radius_mm, mm.y() / radius_mm, mono.data());
      double* r = rows.data() + k++ * 2 * nc;
      StarCost::DistortionRows(mono.data(), gauge.full_from_free(), r);
      const double sigma_mm = StarSigmaMm(s.sigma_px, sensor.pixel_pitch_um, o.sigma_floor_px, o.default_sigma_um);
      problem.AddResidualBlock(new StarCost(mm, s.direction_icrs, sigma_mm, r, nc), new ceres::HuberLoss(kHuberScale),
                               quats[i].data(), sol.intrinsics[frames[i].series].data(), sol.coeffs.data());
    }
  for (auto& q : quats) problem.SetManifold(q.data(), new ceres::QuaternionManifold);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.max_num_iterations = 200;
  so.function_tolerance = 1e-15;
  so.gradient_tolerance = 1e-15;
  so.parameter_tolerance = 1e-15;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  for (const auto& q : quats) sol.attitudes.push_back(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized());
  return sol;
}

TEST(JointSolver, ReducedCameraLevenbergMarquardtReachesTheMinimumCeresFinds) {
  const std::vector<CalibrationFrame> frames = TwoSeriesWithOutliers();
  const camera::SensorGeometry sensor = testing::OgvtTruth().sensor;
  const double f0 = 124.9;
  JointOptions o;
  o.distortion_degree = kDegree;
  o.degree_continuation = false;
  o.outlier_rounds = 0;  // one robust solve on every star, as the Ceres problem
  o.loss = "huber";
  o.loss_scale = kHuberScale;
  o.function_tolerance = 1e-14;
  o.max_iterations = 200;
  const CalibrationResult lm = CalibrateJoint(frames, sensor, f0, o);
  const CeresSolution ceres = SolveWithCeres(frames, sensor, f0, o);
  ASSERT_EQ(lm.series.size(), 2u);
  for (const auto& s : lm.series) {
    const auto& c = ceres.intrinsics.at(s.series);
    EXPECT_LT(std::abs(s.principal_point_u_mm - c[0]), 1e-3 * s.sigma_u_mm) << s.series;
    EXPECT_LT(std::abs(s.principal_point_v_mm - c[1]), 1e-3 * s.sigma_v_mm) << s.series;
    EXPECT_LT(std::abs(s.focal_length_mm - c[2]), 1e-3 * s.sigma_f_mm) << s.series;
    // The problem is not trivial: the start was 0.16 mm off in f and the sigmas are small.
    EXPECT_GT(std::abs(c[2] - f0), 1000 * s.sigma_f_mm);
  }
  const int nc = static_cast<int>(ceres.coeffs.size());
  ASSERT_EQ(lm.parameters.size(), static_cast<Eigen::Index>(3 + nc));
  for (int k = 0; k < nc; ++k)
    EXPECT_LT(std::abs(lm.parameters[3 + k] - ceres.coeffs[k]), 1e-3 * std::sqrt(lm.covariance(3 + k, 3 + k)))
        << "coefficient " << k;
  for (size_t i = 0; i < frames.size(); ++i) {
    const double angle = lm.frames[i].cam_from_icrs.angularDistance(ceres.attitudes[i]);
    EXPECT_LT(angle, 1e-3 * lm.frames[i].attitude_sigma_marginal_rad.head<2>().norm()) << "frame " << i;
  }
  // Some stars were down-weighted (the robust part of the solver is exercised).
  int beyond = 0;
  for (const auto& st : lm.stars) beyond += st.residual_um.norm() > kHuberScale * 0.3 * std::sqrt(2.0) ? 1 : 0;
  EXPECT_GT(beyond, 30);
}

}  // namespace
}  // namespace starcal::calibrate
