// identify::SolveAttitude against simulated truth: a known attitude, principal point and focal
// length, stars projected exactly (SPEC eq. (1)) and then perturbed in known ways.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "starcal/core/rotation.h"
#include "starcal/identify/attitude_solver.h"

namespace starcal::identify {
namespace {

struct Truth {
  Eigen::Quaterniond cam_from_icrs = QuaternionFromRotationVector(Eigen::Vector3d(0.4, -1.2, 2.1));
  Eigen::Vector2d c = Eigen::Vector2d(0.031, -0.047);  // mm
  double f = 125.06;                                   // mm
};

// n stars over a 7 x 5 deg field; positions exact plus noise_mm per axis, stated sigma 0.3 um
// (or noise_mm when that is larger).
AttitudeStars Simulate(const Truth& t, int n, double noise_mm, std::mt19937* rng) {
  std::uniform_real_distribution<double> ux(-0.06, 0.06), uy(-0.045, 0.045);
  std::normal_distribution<double> noise(0.0, 1.0);
  AttitudeStars s;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d v_cam = Eigen::Vector3d(ux(*rng), uy(*rng), 1.0).normalized();
    s.directions_icrs.push_back(t.cam_from_icrs.inverse() * v_cam);
    const Eigen::Vector2d exact = t.c + t.f * v_cam.head<2>() / v_cam.z();
    s.position.push_back(exact + noise_mm * Eigen::Vector2d(noise(*rng), noise(*rng)));
    s.sigma.push_back(std::max(noise_mm, 3e-4));
  }
  return s;
}

double AngleRad(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return RotationVectorFromQuaternion(a * b.inverse()).norm();
}

TEST(AttitudeSolver, ExactStarsGiveTheTruthFromAStartHalfADegreeOff) {
  const Truth t;
  std::mt19937 rng(1);
  const AttitudeStars s = Simulate(t, 30, 0.0, &rng);
  const Eigen::Quaterniond start = QuaternionFromRotationVector(Eigen::Vector3d(0.005, -0.006, 0.008)) * t.cam_from_icrs;
  AttitudeSolverOptions o;
  o.fit_principal_point = true;
  o.fit_focal_length = true;
  const AttitudeSolution r = SolveAttitude(s, start, Eigen::Vector2d::Zero(), 0.97 * t.f, o);
  ASSERT_TRUE(r.ok);
  EXPECT_LT(AngleRad(r.cam_from_icrs, t.cam_from_icrs), 1e-12);
  EXPECT_LT((r.principal_point - t.c).norm(), 1e-9);
  EXPECT_NEAR(r.focal_length, t.f, 1e-9);
  EXPECT_LT(std::sqrt(r.sum_sq / 30), 1e-10);
}

TEST(AttitudeSolver, HeldParametersStayAtTheirStartValues) {
  const Truth t;
  std::mt19937 rng(2);
  const AttitudeStars s = Simulate(t, 20, 0.0, &rng);
  const AttitudeSolution r = SolveAttitude(s, t.cam_from_icrs, t.c, t.f + 0.01, AttitudeSolverOptions{});
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.focal_length, t.f + 0.01);
  EXPECT_EQ(r.principal_point, t.c);
  // A 10 um focal error at a 5 mm field radius leaves residuals of up to 0.4 um.
  EXPECT_GT(std::sqrt(r.sum_sq / 20), 1e-5);
  EXPECT_TRUE((r.covariance.block<3, 3>(3, 3).array() == 0.0).all());
}

TEST(AttitudeSolver, AStarWithALargeSigmaHardlyMovesTheAttitude) {
  const Truth t;
  std::mt19937 rng(3);
  AttitudeStars s = Simulate(t, 12, 0.0, &rng);
  s.position[0] += Eigen::Vector2d(0.02, -0.01);  // 22 um off
  AttitudeSolverOptions o;
  const AttitudeSolution equal = SolveAttitude(s, t.cam_from_icrs, t.c, t.f, o);
  s.sigma[0] = 1e3;  // weight 1e-6 of the others'
  const AttitudeSolution weighted = SolveAttitude(s, t.cam_from_icrs, t.c, t.f, o);
  ASSERT_TRUE(equal.ok && weighted.ok);
  // Equal weights: about 22 um / 12 stars / f of pointing error, i.e. over 1e-5 rad.
  EXPECT_GT(AngleRad(equal.cam_from_icrs, t.cam_from_icrs), 5e-6);
  EXPECT_LT(AngleRad(weighted.cam_from_icrs, t.cam_from_icrs), 1e-10);
}

TEST(AttitudeSolver, CovarianceMatchesTheScatterOfNoisyFits) {
  const Truth t;
  std::mt19937 rng(4);
  AttitudeSolverOptions o;
  o.fit_focal_length = true;
  const int trials = 400;
  double sum_z2 = 0, predicted_z = 0, sum_f2 = 0, predicted_f = 0;
  for (int k = 0; k < trials; ++k) {
    const AttitudeStars s = Simulate(t, 25, 3e-4, &rng);
    const AttitudeSolution r = SolveAttitude(s, t.cam_from_icrs, t.c, t.f, o);
    ASSERT_TRUE(r.ok);
    const Eigen::Vector3d e = RotationVectorFromQuaternion(r.cam_from_icrs * t.cam_from_icrs.inverse());
    sum_z2 += e.z() * e.z();
    sum_f2 += (r.focal_length - t.f) * (r.focal_length - t.f);
    predicted_z += r.covariance(2, 2) / trials;
    predicted_f += r.covariance(5, 5) / trials;
  }
  // Sample variance of 400 draws: within about 3 x sqrt(2/400) = 21 %.
  EXPECT_NEAR(sum_z2 / trials / predicted_z, 1.0, 0.2);
  EXPECT_NEAR(sum_f2 / trials / predicted_f, 1.0, 0.2);
}

TEST(AttitudeSolver, TooFewStarsIsAFailureNotAnAnswer) {
  const Truth t;
  std::mt19937 rng(5);
  const AttitudeStars s = Simulate(t, 2, 0.0, &rng);
  AttitudeSolverOptions o;
  o.fit_principal_point = true;  // 3 + 2 parameters need 2 n >= 7
  EXPECT_FALSE(SolveAttitude(s, t.cam_from_icrs, t.c, t.f, o).ok);
}

}  // namespace
}  // namespace starcal::identify
