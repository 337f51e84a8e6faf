// The analytic Jacobians of the star cost against central numerical differences.
#include "starcal/calibrate/internal/star_cost.h"

#include <gtest/gtest.h>

#include <random>

#include "starcal/camera/gauge.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/rotation.h"

namespace starcal::calibrate {
namespace {

TEST(StarCost, AnalyticJacobiansMatchNumericalDifferences) {
  const camera::SensorGeometry sensor{5120, 3840, 6.4};
  const camera::GaugeFixedPolynomial gauge(5, sensor);
  const int nc = gauge.num_free();
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0, 1);
  const Eigen::Quaterniond q0 = CamFromIcrsFromPointing({0.7, -0.3, 1.1});
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector2d measured_mm(n(rng) * 8, n(rng) * 6);
    const double r = sensor.NormalisationRadiusMm();
    std::vector<double> mono(gauge.num_terms());
    camera::PolynomialDistortion::BasisValues(5, measured_mm.x() / r, measured_mm.y() / r, mono.data());
    const Eigen::Vector3d dir_cam = Eigen::Vector3d(measured_mm.x() / 125, measured_mm.y() / 125, 1).normalized();
    const Eigen::Vector3d d = q0.inverse() * dir_cam;
    std::vector<double> rows(2 * nc);
    StarCost::DistortionRows(mono.data(), gauge.full_from_free(), rows.data());
    StarCost cost(measured_mm, d, 3e-4, rows.data(), nc);
    std::vector<double> q = {q0.w(), q0.x(), q0.y(), q0.z()};
    std::vector<double> in = {0.01 * n(rng), 0.01 * n(rng), 125.0 + n(rng) * 0.1};
    std::vector<double> c(nc);
    for (auto& x : c) x = n(rng);
    std::vector<double*> blocks = {q.data(), in.data(), c.data()};
    std::vector<int> sizes = {4, 3, nc};
    std::vector<std::vector<double>> jac(3);
    double* jp[3];
    for (int b = 0; b < 3; ++b) {
      jac[b].resize(2 * sizes[b]);
      jp[b] = jac[b].data();
    }
    double res[2];
    ASSERT_TRUE(cost.Evaluate(blocks.data(), res, jp));
    for (int b = 0; b < 3; ++b)
      for (int k = 0; k < sizes[b]; ++k) {
        const double h = b == 0 ? 1e-7 : (b == 1 ? 1e-6 : 1e-4);
        const double keep = blocks[b][k];
        double rp[2], rm[2];
        blocks[b][k] = keep + h;
        cost.Evaluate(blocks.data(), rp, nullptr);
        blocks[b][k] = keep - h;
        cost.Evaluate(blocks.data(), rm, nullptr);
        blocks[b][k] = keep;
        for (int i = 0; i < 2; ++i) {
          const double numeric = (rp[i] - rm[i]) / (2 * h);
          EXPECT_NEAR(jac[b][i * sizes[b] + k], numeric, 1e-5 * std::max(1.0, std::abs(numeric)))
              << "block " << b << " param " << k << " residual " << i;
        }
      }
    // Tangent-space Jacobian of the attitude against a numerical small rotation.
    Eigen::Vector2d r0;
    Eigen::MatrixXd jt;
    cost.EvaluateTangent(q.data(), in.data(), c.data(), &r0, &jt);
    for (int a = 0; a < 3; ++a) {
      const double h = 1e-8;
      Eigen::Vector3d th = Eigen::Vector3d::Zero();
      th[a] = h;
      const Eigen::Quaterniond qp = QuaternionFromRotationVector(th) * q0;
      const Eigen::Quaterniond qm = QuaternionFromRotationVector(-th) * q0;
      std::vector<double> vp = {qp.w(), qp.x(), qp.y(), qp.z()}, vm = {qm.w(), qm.x(), qm.y(), qm.z()};
      Eigen::Vector2d rp, rm;
      Eigen::MatrixXd dummy;
      cost.EvaluateTangent(vp.data(), in.data(), c.data(), &rp, &dummy);
      cost.EvaluateTangent(vm.data(), in.data(), c.data(), &rm, &dummy);
      const Eigen::Vector2d numeric = (rp - rm) / (2 * h);
      EXPECT_NEAR(jt(0, a), numeric.x(), 1e-4 * std::max(1.0, numeric.norm()));
      EXPECT_NEAR(jt(1, a), numeric.y(), 1e-4 * std::max(1.0, numeric.norm()));
    }
  }
}

TEST(StarCost, ResidualIsZeroForAnExactPinholeStar) {
  const Eigen::Quaterniond q0 = CamFromIcrsFromPointing({0.2, 0.4, -0.5});
  const Eigen::Vector2d measured_mm(5.0, -3.0);
  const double f = 125.0;
  const Eigen::Vector2d pp(0.01, -0.02);
  const Eigen::Vector3d dir_cam = Eigen::Vector3d((measured_mm.x() - pp.x()) / f, (measured_mm.y() - pp.y()) / f, 1).normalized();
  StarCost cost(measured_mm, q0.inverse() * dir_cam, 1e-3, nullptr, 0);
  std::vector<double> q = {q0.w(), q0.x(), q0.y(), q0.z()}, in = {pp.x(), pp.y(), f};
  const double* blocks[2] = {q.data(), in.data()};
  double r[2];
  cost.Evaluate(blocks, r, nullptr);
  EXPECT_NEAR(r[0], 0, 1e-9);
  EXPECT_NEAR(r[1], 0, 1e-9);
}

}  // namespace
}  // namespace starcal::calibrate
