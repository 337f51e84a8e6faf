// Truth -> noise -> solve -> compare, for both calibrators (in the style of COLMAP's bundle
// adjustment tests): mapping error, residual RMS against sigma sqrt(1 - p/n), attitude error
// against the least-squares prediction, repeatability, and the paper's Tables 2-3.
#include <gtest/gtest.h>

#include <cmath>

#include "starcal/calibrate/accuracy.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibrate/robust_stats.h"
#include "starcal/calibrate/stepwise_calibration.h"
#include "starcal/core/error.h"
#include "synthetic_series.h"

namespace starcal::calibrate {
namespace {

using testing::MakeRotationSeries;
using testing::OgvtTruth;

void ExpectCalibrationMeetsBounds(const CalibrationResult& r, const testing::SyntheticSeries& s) {
  const auto cmp = CompareWithTruth(r, s.truth, s.true_attitudes, 5);
  EXPECT_LT(cmp.mapping_rms_um, 0.025) << r.method;
  EXPECT_LT(cmp.mapping_max_um, 0.2) << r.method;
  EXPECT_NEAR(r.fit.residual_rms_um / r.fit.expected_rms_um, 1.0, 0.03) << r.method;
  // Before correction the Brown-Conrady truth leaves more than 1 um.
  EXPECT_GT(r.fit.residual_rms_uncorrected_um, 1.0) << r.method;
  // Every star of a used frame carries its before-correction residual too.
  int with_uncorrected = 0;
  for (const auto& st : r.stars) with_uncorrected += st.residual_uncorrected_um.allFinite() ? 1 : 0;
  EXPECT_EQ(with_uncorrected, static_cast<int>(r.stars.size())) << r.method;
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(cmp.attitude_error_rms_arcsec[a] / cmp.attitude_sigma_rms_arcsec[a], 1.0, 0.2)
        << r.method << " axis " << a;
  // The prediction itself: ~0.029" cross-boresight and ~0.3" about it for 300 stars, 0.3 um.
  EXPECT_NEAR(cmp.attitude_sigma_rms_arcsec[0], 0.0286, 0.003);
  EXPECT_NEAR(cmp.attitude_sigma_rms_arcsec[2], 0.30, 0.05);
  // x0, y0, f in the documented gauge against the canonicalised truth.
  EXPECT_LT(std::abs(cmp.x0_error_um), 1.0);
  EXPECT_LT(std::abs(cmp.y0_error_um), 1.0);
  EXPECT_LT(std::abs(cmp.f_error_um), 0.5);
}

TEST(CalibrationTruth, JointMeetsTheAcceptanceBounds) {
  const auto s = MakeRotationSeries(OgvtTruth(), 72, 300, 0.3, 10.0, 1);
  JointOptions o;
  const auto r = CalibrateJoint(s.frames, s.truth.sensor, 124.9, o);
  ExpectCalibrationMeetsBounds(r, s);
  EXPECT_EQ(r.fit.rejected, 0);
  // The reported 1-sigma of f is the scatter one would see: about 0.02 um here.
  EXPECT_LT(r.series[0].sigma_f_mm * 1e3, 0.1);
}

TEST(CalibrationTruth, StepwiseMeetsTheAcceptanceBounds) {
  const auto s = MakeRotationSeries(OgvtTruth(), 72, 300, 0.3, 10.0, 2);
  StepwiseOptions o;
  const auto r = CalibrateStepwise(s.frames, s.truth.sensor, 124.9, o);
  ExpectCalibrationMeetsBounds(r, s);
}

TEST(CalibrationTruth, StepwiseCountsItsFreeParametersAtEveryDegree) {
  // Per frame 3 angles, per series x0, y0, f, and the distortion's [du; dv] polynomial less the
  // gauge fields inside it: degree 1 has 2 x 3 coefficients and 4 gauge fields (shift 2, scale,
  // roll) -> 2 free; degree 3 has 2 x 10 and all 6 -> 14.
  const auto s = MakeRotationSeries(OgvtTruth(), 12, 150, 0.3, 10.0, 5);
  for (const auto& [degree, free_distortion] : {std::pair{1, 2}, std::pair{3, 14}}) {
    StepwiseOptions o;
    o.distortion_degree = degree;
    const auto r = CalibrateStepwise(s.frames, s.truth.sensor, 124.9, o);
    int used = 0;
    for (const auto& f : r.frames) used += f.used ? 1 : 0;
    EXPECT_EQ(used, 12) << "degree " << degree;
    EXPECT_EQ(r.fit.parameters, 3 * used + 3 + free_distortion) << "degree " << degree;
  }
}

TEST(CalibrationTruth, TwoIndependentSeriesRepeatWithinOneMicron) {
  const auto truth = OgvtTruth();
  const auto a = MakeRotationSeries(truth, 72, 300, 0.3, 10.0, 10);
  const auto b = MakeRotationSeries(truth, 72, 300, 0.3, 10.0, 20);
  const auto ra = CalibrateJoint(a.frames, truth.sensor, 125.0, JointOptions());
  const auto rb = CalibrateJoint(b.frames, truth.sensor, 125.0, JointOptions());
  EXPECT_LT(std::abs(ra.camera.principal_point_mm.x() - rb.camera.principal_point_mm.x()) * 1e3, 1.0);
  EXPECT_LT(std::abs(ra.camera.principal_point_mm.y() - rb.camera.principal_point_mm.y()) * 1e3, 1.0);
  EXPECT_LT(std::abs(ra.camera.focal_length_mm - rb.camera.focal_length_mm) * 1e3, 1.0);
}

TEST(CalibrationTruth, JointRejectsWrongIdentifications) {
  auto s = MakeRotationSeries(OgvtTruth(), 36, 200, 0.3, 10.0, 3);
  // 3% of the stars get the direction of another star (wrong identification).
  int bad = 0;
  for (auto& f : s.frames)
    for (size_t j = 0; j + 1 < f.stars.size(); j += 33) {
      f.stars[j].direction_icrs = f.stars[j + 1].direction_icrs;
      ++bad;
    }
  const auto r = CalibrateJoint(s.frames, s.truth.sensor, 125.0, JointOptions());
  EXPECT_GE(r.fit.rejected, bad);
  EXPECT_LE(r.fit.rejected, bad + 10);
  EXPECT_LT(CompareWithTruth(r, s.truth, s.true_attitudes, 5).mapping_rms_um, 0.04);
}

// The paper's Tables 2-3: scatter of x0, y0, f between frames from the 6/4-parameter fits, for
// 20 and 200 stars per frame, must match the least-squares covariance (within 15%) when the
// per-frame model is right (no distortion: steps 1-2 ignore it, and a 1.5 um distortion adds
// ~9x more scatter, star-pattern dependent bias, as the paper's Table 2 shows).
TEST(CalibrationTruth, PerFrameScatterMatchesLeastSquaresCovariance) {
  camera::CameraModel truth = OgvtTruth();
  truth.distortion_kind = camera::DistortionKind::kNone;
  for (int stars : {20, 200}) {
    const auto s = MakeRotationSeries(truth, 200, stars, 0.3, 1.8, 100 + stars);
    StepwiseOptions o;
    o.iterations = 0;
    const auto r = CalibrateStepwise(s.frames, s.truth.sensor, 125.0, o);
    const auto& table = r.details.at("series")[0];
    std::vector<double> sx, sf;
    for (const auto& row : table.at("frames")) {
      sx.push_back(row.at("step1_sigma_x0_um").get<double>());
      sf.push_back(row.at("step2_sigma_f_um").get<double>());
    }
    // Predicted scatter: RMS of the per-frame 1-sigma.
    auto rms = [](const std::vector<double>& v) {
      double ss = 0;
      for (double x : v) ss += x * x;
      return std::sqrt(ss / v.size());
    };
    const double pred_x = rms(sx), pred_f = rms(sf);
    EXPECT_NEAR(table.at("std_x0_um").get<double>() / pred_x, 1.0, 0.15) << stars << " stars";
    EXPECT_NEAR(table.at("std_f_um").get<double>() / pred_f, 1.0, 0.15) << stars << " stars";
  }
}

TEST(CalibrationTruth, BadInputIsRefused) {
  EXPECT_THROW(CalibrateJoint({}, OgvtTruth().sensor, 125.0, JointOptions()), SolveError);
  JointOptions bad;
  bad.distortion_degree = 11;
  auto s = MakeRotationSeries(OgvtTruth(), 2, 20, 0.3, 10.0, 4);
  EXPECT_THROW(CalibrateJoint(s.frames, s.truth.sensor, 125.0, bad), OptionsError);
  // Frames with too few stars are reported, not used.
  for (auto& f : s.frames) f.stars.resize(3);
  EXPECT_THROW(CalibrateJoint(s.frames, s.truth.sensor, 125.0, JointOptions()), SolveError);
}

}  // namespace
}  // namespace starcal::calibrate
