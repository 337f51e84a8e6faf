// Model choice by the data (model_selection.h) against simulation truth: the Brown-Conrady OG-VT
// truth needs degree 5 over a full 72-frame series; fewer frames or stars cannot support it; one
// frame holds the principal point; several series give the pooled camera.
#include <gtest/gtest.h>

#include <cmath>

#include "starcal/calibrate/accuracy.h"
#include "starcal/calibrate/model_selection.h"
#include "starcal/core/error.h"
#include "synthetic_series.h"

namespace starcal::calibrate {
namespace {

using testing::MakeRotationSeries;
using testing::OgvtTruth;

bool AnyWarningContains(const ModelSelection& s, const std::string& text) {
  for (const auto& w : s.warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

TEST(ModelSelection, FullSeriesPicksTheDegreeTheTruthNeeds) {
  const auto s = MakeRotationSeries(OgvtTruth(), 72, 300, 0.3, 10.0, 41);
  ModelSelectionOptions o;
  o.field_fill = 1.0;
  const ModelSelection sel = SelectJointModel(s.frames, s.truth.sensor, 124.9, JointOptions(), o);
  for (const auto& line : ModelSelectionLines(sel)) std::printf("%s\n", line.c_str());
  EXPECT_EQ(sel.criterion, SelectionCriterion::kCrossValidation);
  EXPECT_EQ(sel.folds, 3);
  EXPECT_EQ(sel.chosen.distortion_degree, 5);
  // The simulated sigmas are right: no ground model is tried (nothing unmodelled is left).
  EXPECT_EQ(sel.candidates.size(), 6u);
  EXPECT_TRUE(sel.warnings.empty());
  // Held-out residual per axis: the 0.3 um noise (px) plus the fit's scatter; degree 1 far above.
  const double noise_px = 0.3 / s.truth.sensor.pixel_pitch_um;
  EXPECT_NEAR(sel.candidates[4].score / noise_px, 1.0, 0.03);
  EXPECT_GT(sel.candidates[0].score, 3.0 * noise_px);
  const CalibrationResult r = CalibrateJoint(s.frames, s.truth.sensor, 124.9, sel.chosen);
  EXPECT_LT(CompareWithTruth(r, s.truth, s.true_attitudes, 5).mapping_rms_um, 0.02);
  const nlohmann::json j = ModelSelectionJson(sel);
  EXPECT_EQ(j["criterion"], "cross_validation");
  EXPECT_EQ(j["chosen"]["distortion_degree"], 5);
  EXPECT_EQ(j["candidates"].size(), 6u);
}

TEST(ModelSelection, ThreeFramesUseTheCriterionAndALowerDegree) {
  const auto s = MakeRotationSeries(OgvtTruth(), 3, 300, 0.3, 10.0, 42);
  const ModelSelection sel = SelectJointModel(s.frames, s.truth.sensor, 124.9, JointOptions(), {});
  for (const auto& line : ModelSelectionLines(sel)) std::printf("%s\n", line.c_str());
  EXPECT_EQ(sel.criterion, SelectionCriterion::kInformationCriterion);
  EXPECT_LT(sel.chosen.distortion_degree, 5);
  EXPECT_TRUE(AnyWarningContains(sel, "3 frame(s)"));
  EXPECT_FALSE(sel.chosen.hold_principal_point);
}

TEST(ModelSelection, OneFrameHoldsThePrincipalPointAndCapsTheDegree) {
  const auto s = MakeRotationSeries(OgvtTruth(), 1, 40, 0.3, 10.0, 43);
  const ModelSelection sel = SelectJointModel(s.frames, s.truth.sensor, 124.9, JointOptions(), {});
  EXPECT_TRUE(sel.chosen.hold_principal_point);
  EXPECT_TRUE(AnyWarningContains(sel, "principal point held"));
  EXPECT_TRUE(AnyWarningContains(sel, "capped"));
  EXPECT_TRUE(AnyWarningContains(sel, "40 identified stars, 400 wanted"));
  // 80 residuals, 20 per free coordinate: degree 2 (6 coordinates) is already too many.
  EXPECT_EQ(sel.degree_cap, 1);
  const CalibrationResult r = CalibrateJoint(s.frames, s.truth.sensor, 124.9, sel.chosen);
  EXPECT_EQ(r.camera.principal_point_mm, Eigen::Vector2d::Zero());
  EXPECT_EQ(r.series[0].sigma_u_mm, 0.0);
  EXPECT_TRUE(std::isfinite(r.series[0].sigma_f_mm));
  EXPECT_GT(r.series[0].sigma_f_mm, 0.0);
  // The held principal point counts for no parameter: attitude, f, degree 1's two shears.
  EXPECT_EQ(r.fit.parameters, 3 + 1 + 2);
}

TEST(ModelSelection, TwoSeriesGiveThePooledCamera) {
  auto truth = OgvtTruth();
  auto a = MakeRotationSeries(truth, 12, 150, 0.3, 30.0, 44, "cold");
  truth.focal_length_mm += 0.010;  // the warm series' f 10 um longer
  const auto b = MakeRotationSeries(truth, 24, 150, 0.3, 15.0, 45, "warm");
  a.frames.insert(a.frames.end(), b.frames.begin(), b.frames.end());
  JointOptions o;
  o.distortion_degree = 3;
  const CalibrationResult r = CalibrateJoint(a.frames, truth.sensor, 124.9, o);
  ASSERT_EQ(r.series.size(), 2u);
  const double pooled = (12 * r.series[0].focal_length_mm + 24 * r.series[1].focal_length_mm) / 36;
  EXPECT_NEAR(r.camera.focal_length_mm, pooled, 1e-12);
  EXPECT_NEAR((r.series[1].focal_length_mm - r.series[0].focal_length_mm) * 1e3, 10.0, 0.5);
  EXPECT_NE(r.camera_definition.find("pooled"), std::string::npos);
  // The pooled f's 1-sigma lies between the series' own divided by sqrt(2) and the smaller one.
  const double sf = std::sqrt(r.covariance(2, 2));
  EXPECT_LT(sf, std::max(r.series[0].sigma_f_mm, r.series[1].sigma_f_mm));
  EXPECT_GT(sf, 0.5 * std::min(r.series[0].sigma_f_mm, r.series[1].sigma_f_mm));
}

TEST(ModelSelection, InvalidOptionsAreRefused) {
  ModelSelectionOptions o;
  o.min_degree = 4;
  o.max_degree = 2;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("degrees"), std::string::npos);
  const auto s = MakeRotationSeries(OgvtTruth(), 2, 50, 0.3, 10.0, 46);
  EXPECT_THROW(SelectJointModel(s.frames, s.truth.sensor, 124.9, JointOptions(), o), OptionsError);
}

}  // namespace
}  // namespace starcal::calibrate
