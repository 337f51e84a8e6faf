// Colour term (colour_model.h): the chi-square tail against closed forms, the test statistic
// against a direct refit and against its null distribution, and the per-class camera against
// the simulation truth of an injected lateral colour.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "analysis_series.h"
#include "starcal/analysis/analyses.h"
#include "starcal/analysis/colour_model.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/calibration/colour_term.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"

namespace starcal::analysis {
namespace {

TEST(ChiSquareSurvival, MatchesClosedFormsAndTables) {
  for (double x : {0.01, 0.5, 2.0, 3.0, 7.5, 20.0, 100.0, 700.0}) {
    // dof 2: exp(-x/2); dof 4: exp(-x/2) (1 + x/2); dof 1: erfc(sqrt(x/2)).
    EXPECT_NEAR(ChiSquareSurvival(x, 2) / std::exp(-x / 2), 1.0, 1e-12) << x;
    EXPECT_NEAR(ChiSquareSurvival(x, 4) / (std::exp(-x / 2) * (1 + x / 2)), 1.0, 1e-12) << x;
    EXPECT_NEAR(ChiSquareSurvival(x, 1) / std::erfc(std::sqrt(x / 2)), 1.0, 1e-10) << x;
  }
  // Tabulated upper quantiles (Abramowitz & Stegun table 26.8): chi2_{30}(0.001) = 59.703,
  // chi2_{30}(0.05) = 43.773, chi2_{10}(0.5) = 9.34182.
  EXPECT_NEAR(ChiSquareSurvival(59.703, 30), 0.001, 2e-7);
  EXPECT_NEAR(ChiSquareSurvival(43.773, 30), 0.05, 2e-6);
  EXPECT_NEAR(ChiSquareSurvival(9.34182, 10), 0.5, 2e-6);
  EXPECT_EQ(ChiSquareSurvival(0, 5), 1.0);
  EXPECT_THROW(ChiSquareSurvival(1, 0), Error);
}

// Class samples with known fields: positions uniform on the sensor, residual = field + noise.
struct Samples {
  SpectralClassAnalysis analysis;
  std::vector<Eigen::Vector2d> all_mm, all_um;
};

Samples MakeSamples(const camera::SensorGeometry& sensor, int per_class, double shift_m_um, uint64_t seed,
                    int degree = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, 0.3);
  const Eigen::Vector2d h = sensor.HalfExtentMm();
  std::uniform_real_distribution<double> uu(-h.x(), h.x()), uv(-h.y(), h.y());
  const double radius = sensor.NormalisationRadiusMm();
  Samples s;
  for (char c : std::string("BAFGKM")) {
    std::vector<Eigen::Vector2d> mm, um;
    for (int i = 0; i < per_class; ++i) {
      const Eigen::Vector2d p(uu(rng), uv(rng));
      Eigen::Vector2d r(n(rng), n(rng));
      if (c == 'M') r += p / radius * shift_m_um;  // radial, shift_m_um at the half diagonal
      mm.push_back(p);
      um.push_back(r);
    }
    ClassField cf;
    cf.spectral_class = c;
    cf.stars = per_class;
    cf.field = FitResidualField(mm, um, degree, radius);
    cf.ok = cf.field.ok;
    s.analysis.classes.push_back(cf);
    s.all_mm.insert(s.all_mm.end(), mm.begin(), mm.end());
    s.all_um.insert(s.all_um.end(), um.begin(), um.end());
  }
  s.analysis.mean = FitResidualField(s.all_mm, s.all_um, degree, radius);
  s.analysis.ok = true;
  return s;
}

TEST(ColourTest, StatisticEqualsRefitOfOneCommonField) {
  const camera::SensorGeometry sensor{5120, 3840, 6.4};
  for (int degree : {0, 1, 2}) {
    const Samples s = MakeSamples(sensor, 150, 0.1, 11 + degree, degree);
    const ColourTest t = TestColourDependence(s.analysis, 1e-3);
    ASSERT_TRUE(t.ok) << t.reason;
    const int m = camera::PolynomialDistortion::NumTerms(degree);
    EXPECT_EQ(t.dof, 2 * 5 * m);
    EXPECT_EQ(t.stars, 900);
    // Independent: the common field fitted directly to all the stars (here all six classes).
    double rss_classes = 0;
    for (const auto& c : s.analysis.classes) rss_classes += c.field.sum_squares_um2;
    const double rss_common = s.analysis.mean.sum_squares_um2;
    const double var = rss_classes / (2.0 * 900 - 2.0 * 6 * m);
    EXPECT_NEAR(t.chi2, (rss_common - rss_classes) / var, 1e-8 * t.chi2) << degree;
    EXPECT_NEAR(t.sigma_um, 0.3, 0.03);
  }
}

TEST(ColourTest, NullDistributionIsChiSquare) {
  // Pure noise: the statistic follows chi2(30) (degree 1, 6 classes): mean 30, variance 60;
  // P(p < 0.05) = 0.05.
  const camera::SensorGeometry sensor{5120, 3840, 6.4};
  const int trials = 400;
  double sum = 0, sum2 = 0;
  int below_5 = 0;
  for (int k = 0; k < trials; ++k) {
    const ColourTest t = TestColourDependence(MakeSamples(sensor, 100, 0.0, 1000 + k).analysis, 1e-3);
    ASSERT_TRUE(t.ok);
    ASSERT_EQ(t.dof, 30);
    sum += t.chi2;
    sum2 += t.chi2 * t.chi2;
    below_5 += t.p_value < 0.05;
  }
  const double mean = sum / trials, var = sum2 / trials - mean * mean;
  EXPECT_NEAR(mean, 30.0, 4 * std::sqrt(60.0 / trials));  // 4 sigma of the mean
  EXPECT_NEAR(var / 60.0, 1.0, 0.35);                      // ~4.5 sigma of the variance ratio
  EXPECT_NEAR(below_5 / double(trials), 0.05, 4 * std::sqrt(0.05 * 0.95 / trials));
  // A 0.2 um colour shift on 100 stars of one class (sigma of the edge term ~0.06 um) is found.
  const ColourTest found = TestColourDependence(MakeSamples(sensor, 100, 0.2, 5).analysis, 1e-3);
  EXPECT_TRUE(found.significant) << found.chi2;
}

// Mean over the four sensor corners of the radial component (um) of the tangent-plane
// difference a - b.
double CornerRadialUm(const camera::CameraModel& a, const camera::CameraModel& b) {
  const Eigen::Vector2d h = a.sensor.HalfExtentMm();
  double radial = 0;
  for (int sx = -1; sx <= 1; sx += 2)
    for (int sy = -1; sy <= 1; sy += 2) {
      const Eigen::Vector2d mm(sx * h.x(), sy * h.y());
      const Eigen::Vector2d px = a.sensor.PixelFromSensorMm(mm);
      radial += 0.25 * ((a.TangentPlaneMm(px) - b.TangentPlaneMm(px)) * 1e3).dot(mm.normalized());
    }
  return radial;
}

// RMS over a pixel grid of the angle (times f, um) between the calibrated camera's directions
// and the true directions of a star of a class with lateral colour `colour_um` (radial, at the
// half diagonal, about the sensor centre: measured = centre + (1 + k)(true - centre)), after
// the best common rotation.
double ClassMappingErrorUm(const camera::CameraModel& calibrated, const camera::CameraModel& truth, double colour_um) {
  const auto& s = truth.sensor;
  const Eigen::Vector2d centre = s.CentrePx();
  const double k = colour_um / s.pixel_pitch_um / (0.5 * std::hypot(s.width_px - 1.0, s.height_px - 1.0));
  std::vector<Eigen::Vector3d> a, b;
  for (int r = 0; r < 12; ++r)
    for (int c = 0; c < 16; ++c) {
      const Eigen::Vector2d px(c * (s.width_px - 1) / 15.0, r * (s.height_px - 1) / 11.0);
      a.push_back(calibrated.DirectionFromPixel(px));
      b.push_back(truth.DirectionFromPixel(centre + (px - centre) / (1 + k)));
    }
  const Eigen::Matrix3d rot = BestRotation(a, b);
  double ss = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double angle = std::asin(std::min(1.0, (rot * a[i]).cross(b[i]).norm()));
    ss += std::pow(angle * truth.focal_length_mm * 1e3, 2);
  }
  return std::sqrt(ss / a.size());
}

// One isothermal series (24 frames of 200 stars, f of the truth at the reference temperature),
// calibrated, its spectral classes analysed and the colour model built.
struct ClassSeries {
  testing::Series series;
  calibrate::CalibrationResult result;
  ColourModel colour;
};
ClassSeries MakeClassSeries(const std::map<char, double>& lateral_colour_um) {
  testing::SeriesSpec spec;
  spec.series = 1;
  spec.frames = 24;
  spec.stars = 200;
  spec.t_start_c = spec.t_end_c = spec.reference_c = 20;
  spec.lateral_colour_um = lateral_colour_um;
  ClassSeries c;
  c.series = testing::MakeSeries(spec);
  c.result = testing::CalibrateSeries(c.series);
  const SpectralClassAnalysis sa = AnalyseSpectralClasses(c.series.frames, c.result, SpectralClassOptions{});
  if (!sa.ok) throw Error("class analysis failed: " + sa.reason);
  c.colour = BuildColourModel(sa, c.result.camera.sensor, 1e-3);
  return c;
}

// The camera of one class from a colour_model block, as starcal::Calibration applies it.
camera::CameraModel CameraForClass(const camera::CameraModel& camera, const nlohmann::json& block, char c,
                                   const std::string& source) {
  return ColourTerm::FromJson(block, source).CameraFor(camera, c, source);
}

TEST(ColourModel, InjectedLateralColourReproducedByTheClassCamera) {
  const ClassSeries cs = MakeClassSeries({{'M', 0.2}});
  const auto& s = cs.series;
  const auto& r = cs.result;
  const ColourModel& cm = cs.colour;
  ASSERT_TRUE(cm.in_model) << cm.reason;
  // M is ~9 sigma off the mean at the edge: chi2 above ~90 for 30 dof.
  EXPECT_LT(cm.test.p_value, 1e-6) << cm.test.chi2 << " for " << cm.test.dof << " dof";
  const nlohmann::json block = ColourModelJson(cm);
  ASSERT_EQ(block["type"], "per_class_polynomial");
  const camera::CameraModel cam_m = CameraForClass(r.camera, block, 'M', "calibration.json");
  const camera::CameraModel cam_k = CameraForClass(r.camera, block, 'K', "calibration.json");
  // Difference of the two class cameras at the corners: the injected M - K shift, reversed
  // (the correction brings the measured M position back), radial 0.2 um at the half diagonal.
  const double radial = CornerRadialUm(cam_m, cam_k);
  double sigma_m = 0, sigma_k = 0;
  for (const auto& c : cm.classes) {
    if (c.spectral_class == 'M') sigma_m = c.edge_radial_sigma_um;
    if (c.spectral_class == 'K') sigma_k = c.edge_radial_sigma_um;
  }
  const double sigma = std::hypot(sigma_m, sigma_k);
  ASSERT_GT(sigma, 0.003);
  EXPECT_NEAR(radial, -0.2, std::max(0.03, 3 * sigma));
  // Against the truth, gauge-free: the class cameras map their class's stars as the truth does;
  // the mean camera leaves M's scale error (0.2 um less the 1/6 the mean absorbs, ~0.1 um RMS).
  const double err_m = ClassMappingErrorUm(cam_m, s.truth, 0.2);
  const double err_m_mean = ClassMappingErrorUm(r.camera, s.truth, 0.2);
  const double err_k = ClassMappingErrorUm(cam_k, s.truth, 0.0);
  std::printf("radial %.4f +- %.4f; mapping error M %.4f (mean camera %.4f), K %.4f um\n", radial, sigma, err_m,
              err_m_mean, err_k);
  // With the term, M maps as well as K (no colour: the calibration's own floor, ~0.035 um for
  // 24 frames of 200 stars) up to the term's own noise (~0.01 um RMS over the grid).
  EXPECT_GT(err_m_mean, 0.07);
  EXPECT_LT(err_k, 0.05);
  EXPECT_LT(err_m, err_k + 0.015);
  EXPECT_LT(err_m, 0.5 * err_m_mean);
}

TEST(ColourModel, RunAnalysesWritesTheBlock) {
  const ClassSeries cs = MakeClassSeries({{'M', 0.2}});
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/test_analysis_colour";
  AnalysisInput in;
  in.frames = &cs.series.frames;
  in.result = &cs.result;
  in.contexts = cs.series.contexts;
  in.focal_start_mm = 125;
  AnalysisOptions o;
  o.series_distortion_maps = false;
  const AnalysisOutcome out = RunAnalyses(in, o, dir);
  ASSERT_TRUE(out.colour_model.has_value());
  EXPECT_EQ(*out.colour_model, ColourModelJson(cs.colour));  // same data, same block
  EXPECT_EQ((*out.colour_model)["type"], "per_class_polynomial");
  const auto& sc = out.summary["analyses"]["spectral_classes"];
  EXPECT_EQ(sc["colour_term_in_model"], true);
  EXPECT_EQ(sc["colour_test"]["dof"], 30);
  EXPECT_EQ(nlohmann::json::parse(ReadFile(dir + "/analysis/colour_model.json")), *out.colour_model);
  // Classes skipped (too few stars each): no block.
  o.classes.min_stars = 100000;
  EXPECT_FALSE(RunAnalyses(in, o, dir).colour_model.has_value());
}

TEST(ColourModel, NoInjectionNoTermAndCameraUnchanged) {
  const ClassSeries cs = MakeClassSeries({});
  const auto& r = cs.result;
  const ColourModel& cm = cs.colour;
  ASSERT_TRUE(cm.test.ok) << cm.test.reason;
  EXPECT_FALSE(cm.in_model);
  EXPECT_GT(cm.test.p_value, 1e-3);
  EXPECT_NE(cm.reason.find("no colour dependence"), std::string::npos) << cm.reason;
  const nlohmann::json block = ColourModelJson(cm);
  EXPECT_EQ(block["type"], "none");
  // Asking a calibration without a colour term for a class is an error, never ignored.
  try {
    CameraForClass(r.camera, block, 'M', "c.json");
    ADD_FAILURE() << "no error for a class without a colour term";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.json: has no colour term"), std::string::npos) << e.what();
  }
}

TEST(ColourModel, BadBlocksGiveInputErrorsNamingTheFile) {
  const camera::SensorGeometry sensor{5120, 3840, 6.4};
  const Samples s = MakeSamples(sensor, 200, 0.3, 3);
  const ColourModel cm = BuildColourModel(s.analysis, sensor, 1e-3);
  ASSERT_TRUE(cm.in_model);
  const nlohmann::json block = ColourModelJson(cm);
  const auto poly = camera::CameraModel::Polynomial(sensor, 125.0, {0, 0}, 3,
                                                    Eigen::VectorXd::Zero(2 * camera::PolynomialDistortion::NumTerms(3)));
  auto message = [&](const camera::CameraModel& cam, const nlohmann::json& b, char c) -> std::string {
    try {
      CameraForClass(cam, b, c, "cal.json");
    } catch (const InputError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(message(poly, block, 'O').find("no class 'O'"), std::string::npos);
  EXPECT_NE(message(poly, block, 'O').find("cal.json"), std::string::npos);
  const auto bc = camera::CameraModel::BrownConrady(sensor, 125.0, {0, 0}, {1e-3, 0, 0, 0, 0});
  EXPECT_NE(message(bc, block, 'M').find("polynomial distortion"), std::string::npos);
  nlohmann::json broken = block;
  broken["classes"]["M"]["du_um"] = {1.0};
  EXPECT_NE(message(poly, broken, 'M').find("du_um' must be an array of 3"), std::string::npos);
  broken = block;
  broken["normalisation_radius_mm"] = 1.0;
  EXPECT_NE(message(poly, broken, 'M').find("normalisation_radius_mm"), std::string::npos);
  // A pinhole camera takes the term as a degree-1 polynomial: the correction alone.
  const auto pin = CameraForClass(camera::CameraModel::Pinhole(sensor, 125.0, {0, 0}), block, 'M', "cal.json");
  ASSERT_EQ(pin.distortion_kind, camera::DistortionKind::kPolynomial);
  const auto& m = cm.classes.back();
  ASSERT_EQ(m.spectral_class, 'M');
  const double radial = CornerRadialUm(pin, camera::CameraModel::Pinhole(sensor, 125.0, {0, 0}));
  EXPECT_NEAR(radial, -m.edge_radial_um, 1e-9);  // the block carries the class field - mean
  EXPECT_NEAR(radial, -(0.3 - 0.3 / 6), std::max(0.01, 4 * m.edge_radial_sigma_um));  // M less the mean's share
  // Polynomial camera: coefficients added to the first terms only.
  const auto p3 = CameraForClass(poly, block, 'M', "cal.json");
  EXPECT_NEAR(p3.du_coeffs_um[1], cm.classes.back().du_um[1], 1e-12);
  EXPECT_EQ(p3.du_coeffs_um.tail(7), Eigen::VectorXd::Zero(7));
}

}  // namespace
}  // namespace starcal::analysis
