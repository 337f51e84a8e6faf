// Spectral classes (injected lateral colour recovered), attitude accuracy against the
// least-squares prediction (rotation and static tracks), design-grid comparison, and the whole
// RunAnalyses on bad input (reasons instead of crashes).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "analysis_series.h"
#include "starcal/analysis/analyses.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/csv.h"
#include "starcal/core/error.h"

namespace starcal::analysis {
namespace {

const ClassField& Class(const SpectralClassAnalysis& a, char c) {
  for (const auto& f : a.classes)
    if (f.spectral_class == c) return f;
  throw Error("no class");
}

TEST(SpectralClasses, InjectedLateralColourRecoveredWithinNoise) {
  testing::SeriesSpec spec;
  spec.series = 1;
  spec.frames = 24;
  spec.stars = 200;
  spec.t_start_c = spec.t_end_c = 20;
  spec.lateral_colour_um = {{'M', 0.2}};
  const auto s = testing::MakeSeries(spec);
  const auto r = testing::CalibrateSeries(s);
  const SpectralClassAnalysis a = AnalyseSpectralClasses(s.frames, r, SpectralClassOptions{});
  ASSERT_TRUE(a.ok) << a.reason;
  const auto& b = Class(a, 'B');
  const auto& m = Class(a, 'M');
  ASSERT_TRUE(b.ok && m.ok);
  EXPECT_GT(m.stars, 600);
  const EdgeDifference d = CornerRadialDifference(m.field, b.field, r.camera.sensor, false);
  // sigma from ~800 stars per class, degree 1: ~0.01-0.02 um.
  EXPECT_GT(d.sigma_um, 0.003);
  EXPECT_LT(d.sigma_um, 0.03);
  EXPECT_NEAR(d.radial_um, 0.2, std::max(0.03, 3 * d.sigma_um));
  // Classes without injection agree within 4 sigma of the noise predicted from their counts.
  const EdgeDifference n = CornerRadialDifference(Class(a, 'F').field, b.field, r.camera.sensor, false);
  EXPECT_LT(std::abs(n.radial_um), 4 * n.sigma_um);
}

TEST(SpectralClasses, ClassWithThreeStarsSkippedWithReason) {
  testing::SeriesSpec spec;
  spec.series = 1;
  spec.frames = 6;
  spec.stars = 80;
  auto s = testing::MakeSeries(spec);
  int o_count = 0;
  for (auto& f : s.frames)
    for (auto& st : f.stars)
      if (st.spectral_class == 'A' && o_count < 3) st.spectral_class = 'O', ++o_count;
  const auto r = testing::CalibrateSeries(s, 3);
  SpectralClassOptions o;
  o.classes = "OBAFGKM";
  const SpectralClassAnalysis a = AnalyseSpectralClasses(s.frames, r, o);
  ASSERT_TRUE(a.ok);
  const auto& oc = Class(a, 'O');
  EXPECT_FALSE(oc.ok);
  EXPECT_EQ(oc.stars, 3);
  EXPECT_NE(oc.reason.find("3 stars of class O"), std::string::npos) << oc.reason;
}

void ExpectScatterNearPrediction(const AccuracyAnalysis& aa, double tolerance) {
  ASSERT_TRUE(aa.ok) << aa.reason;
  for (const auto& e : aa.exposures)
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(e.scatter_arcsec[k] / e.predicted_arcsec[k], 1.0, tolerance) << "axis " << k << " exp " << e.exposure_ms;
      EXPECT_GT(e.scatter_uncorrected_arcsec[k], e.scatter_arcsec[k]) << "axis " << k;
      EXPECT_GT(e.residual_rms_uncorrected_um, 3 * e.residual_rms_um);
    }
}

TEST(AttitudeAccuracy, RotationTrackScatterMatchesPrediction) {
  testing::SeriesSpec spec;
  spec.series = 2;
  spec.frames = 36;
  spec.stars = 120;
  spec.t_start_c = spec.t_end_c = 20;
  const auto s = testing::MakeSeries(spec);
  const auto r = testing::CalibrateSeries(s);
  const AccuracyAnalysis aa = AnalyseAttitudeAccuracy(s.frames, r, s.contexts);
  EXPECT_EQ(aa.mode, "rotation");
  EXPECT_EQ(aa.platform_sign, 1);
  ASSERT_EQ(aa.exposures.size(), 2u);  // 400 and 1000 ms
  ExpectScatterNearPrediction(aa, 0.3);  // 36 frames per exposure: ~12% statistical 1-sigma
}

TEST(AttitudeAccuracy, StaticTrackScatterMatchesPrediction) {
  testing::SeriesSpec spec;
  spec.series = 2;
  spec.frames = 36;
  spec.stars = 120;
  spec.static_mode = true;
  spec.t_start_c = spec.t_end_c = 20;
  const auto s = testing::MakeSeries(spec);
  // A fixed camera sees the same field: distortion is poorly determined from one pointing, so
  // calibrate pinhole-only is not needed: the truth test is the track fit itself.
  const auto r = testing::CalibrateSeries(s, 3);
  const AccuracyAnalysis aa = AnalyseAttitudeAccuracy(s.frames, r, s.contexts);
  EXPECT_EQ(aa.mode, "static");
  ASSERT_TRUE(aa.ok) << aa.reason;
  for (const auto& e : aa.exposures)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(e.scatter_arcsec[k] / e.predicted_arcsec[k], 1.0, 0.3) << k;
}

TEST(Design, GaugeFieldsRemovedAndMalformedGridRejected) {
  testing::SeriesSpec spec;
  spec.series = 1;
  spec.frames = 8;
  spec.stars = 100;
  const auto s = testing::MakeSeries(spec);
  const auto r = testing::CalibrateSeries(s, 3);
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/test_analysis_design";
  MakeDirectories(dir);
  // Design = calibrated D + shift + scale (unobservable) + a 0.5 um bump at one point.
  std::string text = "x_px,y_px,dx_um,dy_um\n";
  const double radius = r.camera.sensor.NormalisationRadiusMm();
  int k = 0;
  for (const auto& px : camera::PixelGridPx(r.camera.sensor, 9, 7)) {
    const Eigen::Vector2d d = DistortionUm(r.camera, px);
    const Eigen::Vector2d st = r.camera.sensor.SensorMmFromPixel(px) / radius;
    Eigen::Vector2d design = d + Eigen::Vector2d(1.0, -0.5) + 2.0 * st;
    if (k++ == 31) design.x() += 0.5;
    text += FormatNumber(px.x()) + "," + FormatNumber(px.y()) + "," + FormatNumber(design.x()) + "," + FormatNumber(design.y()) + "\n";
  }
  WriteFileAtomic(dir + "/design.csv", text);
  const DesignComparison dc = CompareWithDesign(r.camera, dir + "/design.csv");
  ASSERT_EQ(dc.points.size(), 63u);
  EXPECT_NEAR(dc.gauge_removed_um[0], -1.0, 0.05);
  EXPECT_NEAR(dc.gauge_removed_um[2], -2.0, 0.05);
  EXPECT_NEAR(dc.max_um, 0.5, 0.05);      // the bump, slightly shared out by the gauge fit
  EXPECT_LT(dc.points[0].difference_um.norm(), 0.05);
  WriteFileAtomic(dir + "/bad.csv", "x_px,y_px,dx_um\n1,2,3\n");
  EXPECT_THROW(CompareWithDesign(r.camera, dir + "/bad.csv"), InputError);
}

TEST(RunAnalyses, BadInputGivesReasonsNotCrashes) {
  testing::SeriesSpec spec;
  spec.series = 1;  // single series
  spec.frames = 8;
  spec.stars = 100;
  auto s = testing::MakeSeries(spec);
  s.frames[2].temperatures_c.clear();  // temperature keys missing on a frame
  const auto r = testing::CalibrateSeries(s, 3);
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/test_analysis_bad";
  MakeDirectories(dir);
  WriteFileAtomic(dir + "/grid.csv", "x_px,y_px,dx_um,dy_um\n1,2,3,oops\n");
  AnalysisInput in;
  in.frames = &s.frames;
  in.result = &r;
  in.contexts = s.contexts;
  in.focal_start_mm = 125;
  AnalysisOptions o;
  o.design_grid_path = dir + "/grid.csv";
  o.classes.min_stars = 200;  // every class has ~130 stars: all skipped
  const AnalysisOutcome out = RunAnalyses(in, o, dir);
  const auto& a = out.summary["analyses"];
  EXPECT_EQ(a["field_fill"]["status"], "ok");
  EXPECT_EQ(a["temperature"]["status"], "skipped");
  EXPECT_NE(a["temperature"]["reason"].get<std::string>().find("1 series"), std::string::npos);
  EXPECT_EQ(a["repeatability"]["status"], "skipped");
  EXPECT_EQ(a["temperature_distortion"]["status"], "skipped");
  EXPECT_EQ(a["spectral_classes"]["status"], "skipped");
  EXPECT_NE(a["spectral_classes"]["reason"].get<std::string>().find("0 class(es)"), std::string::npos);
  EXPECT_EQ(a["design_distortion"]["status"], "skipped");
  EXPECT_NE(a["design_distortion"]["reason"].get<std::string>().find("grid.csv"), std::string::npos);
  EXPECT_EQ(a["attitude_accuracy"]["status"], "ok");
  EXPECT_TRUE(std::filesystem::exists(dir + "/analysis/summary.json"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/analysis/fill_selection.csv"));
}

}  // namespace
}  // namespace starcal::analysis
