// Temperature regressions and model on synthetic series whose true f follows T4 at 1.2 um/C;
// regression against analytic least squares; bad input skipped with a reason.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "analysis_series.h"
#include "starcal/analysis/analyses.h"
#include "starcal/analysis/attitude_accuracy.h"
#include "starcal/analysis/regression.h"
#include "starcal/analysis/temperature.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibration/temperature_law.h"
#include "starcal/core/error.h"

namespace starcal::analysis {
namespace {

TEST(Regression, MatchesClosedFormLine) {
  std::vector<double> x, y;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0, 0.5);
  for (int i = 0; i < 40; ++i) x.push_back(15 + 0.5 * i), y.push_back(3.0 + 1.2 * (x.back() - 25) + n(rng));
  const PolynomialFit f = FitPolynomial(x, y, {}, 1, 25.0);
  ASSERT_TRUE(f.ok);
  double mx = 0, my = 0;
  for (int i = 0; i < 40; ++i) mx += x[i] / 40, my += y[i] / 40;
  double sxx = 0, sxy = 0;
  for (int i = 0; i < 40; ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
  const double slope = sxy / sxx;
  EXPECT_NEAR(f.coefficients[1], slope, 1e-10);
  double ss = 0;
  for (int i = 0; i < 40; ++i) ss += std::pow(y[i] - (my + slope * (x[i] - mx)), 2);
  // Unit weights: covariance scaled by the reduced chi^2 = s^2, so sigma_slope = s / sqrt(Sxx).
  EXPECT_NEAR(std::sqrt(f.covariance(1, 1)), std::sqrt(ss / 38 / sxx), 1e-10);
  EXPECT_NEAR(f.coefficients[1], 1.2, 4 * std::sqrt(f.covariance(1, 1)));
  EXPECT_GT(f.correlation, 0.99);
  EXPECT_FALSE(FitPolynomial({1, 1, 1}, {1, 2, 3}, {}, 1, 0).ok);  // no spread in x
}

struct Calibrated {
  testing::Series s;
  calibrate::CalibrationResult r;
};

Calibrated MakeCalibrated(testing::SeriesSpec spec) {
  Calibrated c;
  c.s = testing::MakeSeries(spec);
  c.r = testing::CalibrateSeries(c.s);
  return c;
}

TEST(Temperature, RecoversSlopeOnT4AndModelMapsWithinBudget) {
  testing::SeriesSpec spec;
  spec.series = 4;
  spec.frames = 8;
  const Calibrated c = MakeCalibrated(spec);
  const auto intr = FitFrameIntrinsics(c.s.frames, c.r);
  const TemperatureAnalysis ta = AnalyseTemperature(c.s.frames, c.r, intr, TemperatureOptions{});
  ASSERT_TRUE(ta.ok) << ta.reason;
  EXPECT_EQ(ta.best_sensor, "T4");
  const auto& f = ta.model.focal_mm;
  const double slope_um = f.coefficients[1] * 1e3, sigma_um = std::sqrt(f.covariance(1, 1)) * 1e3;
  EXPECT_NEAR(slope_um, 1.2, std::max(0.05, 4 * sigma_um));
  EXPECT_GT(sigma_um, 0.0);
  EXPECT_LT(sigma_um, 0.05);
  // Series-level regression of f on T4 agrees too.
  for (const auto& r : ta.regressions)
    if (r.level == "series" && r.parameter == "f" && r.sensor == "T4") {
      EXPECT_NEAR(r.fit.coefficients[1], 1.2, 0.15);
    }
  // The model block round-trips and maps within 0.03 um RMS of the truth over the range.
  const nlohmann::json block = TemperatureModelJson(ta.model);
  for (double t : {15.0, 25.0, 35.0}) {
    const camera::CameraModel at = TemperatureLaw::FromJson(block, "test").CameraAt(c.r.camera, t);
    EXPECT_NEAR(at.focal_length_mm, f.Value(t), 1e-12);
  }
  // Gauge-free: the mapping error against the truth at each temperature.
  for (const auto& chk : CheckTemperatureModel(c.r.camera, block, c.s.truth, 1.2, 20.0, {15.0, 25.0, 35.0}))
    EXPECT_LT(chk.rms_um, 0.05) << chk.temperature_c << " C";
  // Without the model (f of the first series at every temperature) the error is far larger.
  const auto without = CheckTemperatureModel(c.r.camera, nlohmann::json{{"type", "none"}}, c.s.truth, 1.2, 20.0, {35.0});
  EXPECT_GT(without[0].rms_um, 0.3);
  // Attitudes re-fitted with the model's f per frame scatter about the platform track as the
  // least-squares prediction says (per-series f leaves a +-2.6 um scale error per frame).
  std::vector<double> focal;
  for (const auto& fr : c.s.frames) focal.push_back(f.Value(fr.temperatures_c.at("T4")));
  const AccuracyAnalysis with = AnalyseAttitudeAccuracy(c.s.frames, c.r, c.s.contexts, focal);
  ASSERT_TRUE(with.ok && with.focal_per_frame) << with.reason;
  for (const auto& e : with.exposures)
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(e.scatter_arcsec[k] / e.predicted_arcsec[k], 1.0, 0.35) << k;
  EXPECT_THROW(TemperatureLaw::FromJson(nlohmann::json{{"type", "spline"}}, "x.json"), InputError);
  EXPECT_THROW(TemperatureLaw::FromJson(nlohmann::json{{"type", "polynomial"}}, "x.json"), InputError);
}

TEST(Temperature, BadInputSkippedWithReason) {
  testing::SeriesSpec spec;
  spec.series = 3;
  spec.frames = 6;
  spec.stars = 100;
  Calibrated c = MakeCalibrated(spec);
  const auto intr = FitFrameIntrinsics(c.s.frames, c.r);
  // T4 missing on two frames: T4 is skipped with the count, another sensor is used.
  auto frames = c.s.frames;
  frames[1].temperatures_c.erase("T4");
  frames[4].temperatures_c.erase("T4");
  TemperatureAnalysis ta = AnalyseTemperature(frames, c.r, intr, TemperatureOptions{});
  ASSERT_EQ(ta.skipped_sensors.size(), 1u);
  EXPECT_NE(ta.skipped_sensors[0].find("T4: missing on 2 of"), std::string::npos);
  EXPECT_NE(ta.best_sensor, "T4");
  // No sensor on every frame: skipped.
  for (auto& f : frames) f.temperatures_c.erase(f.frame_id == frames[0].frame_id ? "T2" : "none");
  frames[0].temperatures_c.clear();
  ta = AnalyseTemperature(frames, c.r, intr, TemperatureOptions{});
  EXPECT_FALSE(ta.ok);
  EXPECT_NE(ta.reason.find("no temperature sensor is given on every frame"), std::string::npos) << ta.reason;
  // A single series: skipped.
  testing::SeriesSpec one = spec;
  one.series = 1;
  const Calibrated c1 = MakeCalibrated(one);
  ta = AnalyseTemperature(c1.s.frames, c1.r, FitFrameIntrinsics(c1.s.frames, c1.r), TemperatureOptions{});
  EXPECT_FALSE(ta.ok);
  EXPECT_NE(ta.reason.find("1 series"), std::string::npos) << ta.reason;
}

}  // namespace
}  // namespace starcal::analysis
