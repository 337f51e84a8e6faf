// starcal plan: the prediction against independent truths (a sampled covariance through the real
// MappingError, exact scaling laws of the Fisher information, the field-fill definition) and
// against a Monte Carlo of the simulated series calibrated by the joint fit.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "starcal/camera/gauge.h"
#include "starcal/camera/mapping_error.h"
#include "starcal/core/error.h"
#include "starcal/plan/monte_carlo.h"
#include "starcal/plan/plan.h"

namespace starcal::plan {
namespace {

namespace fs = std::filesystem;

const catalog::Catalog& DefaultCatalogue() {
  static const catalog::Catalog catalogue = catalog::Catalog::Load(catalog::CatalogOptions());
  return catalogue;
}

std::string Scratch(const std::string& name) {
  const std::string dir = (fs::temp_directory_path() / ("starcal_plan_" + std::to_string(getpid()) + "_" + name)).string();
  fs::remove_all(dir);
  return dir;
}

// A small OG-VT rotation series (f follows no temperature: the plan models one f per series).
sim::SimulationOptions SmallRotation() {
  sim::SimulationOptions o;
  o.frames = 24;
  o.rotation_step_deg = 15.0;
  o.stars_per_frame = 120;
  o.focal_slope_um_per_c = 0.0;
  o.seed = 7;
  return o;
}

// The planned manifest of a simulated series (geometry only).
series::Manifest SmallPlan(const sim::SimulationOptions& o, const std::string& name) {
  const std::string dir = Scratch(name);
  sim::SimulateSeries(o, DefaultCatalogue(), catalog::CatalogOptions(), dir);
  series::Manifest m = PlannedManifestOfSimulation(dir);
  fs::remove_all(dir);
  return m;
}

TEST(PlanManifest, PlannedFramesNeedAPointingAndNoData) {
  const std::string base = R"({"camera": {"width_px": 5120, "height_px": 3840, "pixel_pitch_um": 6.4,
      "focal_length_mm": 125.0}, "frames": [{"id": "a", "time_utc": "2016-07-02T21:00:00Z")";
  const auto ok = series::ParseManifest(base + R"(, "pointing_hint": {"ra_deg": 280, "dec_deg": 40, "roll_deg": 5}}]})",
                                        "m.json", "/tmp", series::ManifestOptions{false, series::FrameData::kPlanned});
  ASSERT_EQ(ok.frames.size(), 1u);
  EXPECT_NEAR(ok.frames[0].pointing_hint->roll_rad, 5 * M_PI / 180, 1e-12);
  EXPECT_THROW(series::ParseManifest(base + "}]}", "m.json", "/tmp", series::ManifestOptions{false, series::FrameData::kPlanned}), InputError);
  EXPECT_THROW(series::ParseManifest(base + R"(, "pointing_hint": {"ra_deg": 1, "dec_deg": 2}, "detections": "x.csv"}]})",
                                     "m.json", "/tmp", series::ManifestOptions{false, series::FrameData::kPlanned}),
               InputError);
  // Observed manifests still need their data.
  EXPECT_THROW(series::ParseManifest(base + R"(, "pointing_hint": {"ra_deg": 1, "dec_deg": 2}}]})", "m.json", "/tmp"),
               InputError);
}

TEST(PlanMappingError, MatchesSampledCovarianceThroughMappingError) {
  // A covariance of the degree-3 model's parameters; sampled models against the centre through
  // camera::MappingError (best rotation, grid) give the expected RMS independently.
  const camera::SensorGeometry sensor{5120, 3840, 6.4};
  const camera::GaugeFixedPolynomial gauge(3, sensor);
  const int np = 3 + gauge.num_free();
  Eigen::VectorXd p = Eigen::VectorXd::Zero(np);
  p[0] = 0.02;
  p[1] = -0.01;
  p[2] = 125.0;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  Eigen::MatrixXd a(np, np);
  for (int i = 0; i < np; ++i)
    for (int j = 0; j < np; ++j) a(i, j) = g(rng);
  Eigen::VectorXd scale(np);
  scale << 1e-4, 1e-4, 5e-5, Eigen::VectorXd::Constant(np - 3, 0.05);
  const Eigen::MatrixXd cov = scale.asDiagonal() * (a * a.transpose() / np) * scale.asDiagonal();
  const auto [rms, max] = ExpectedMappingErrorUm(sensor, 3, p, cov);
  const Eigen::MatrixXd l = cov.llt().matrixL();
  const auto model = [&](const Eigen::VectorXd& q) {
    return camera::CameraModel::Polynomial(sensor, q[2], {q[0], q[1]}, 3, gauge.FullFromFree(q.tail(np - 3)));
  };
  const camera::CameraModel centre = model(p);
  double ss = 0;
  const int samples = 300;
  for (int s = 0; s < samples; ++s) {
    Eigen::VectorXd z(np);
    for (int i = 0; i < np; ++i) z[i] = g(rng);
    const double e = camera::MappingError(centre, model(p + l * z)).rms_um;
    ss += e * e;
  }
  const double sampled = std::sqrt(ss / samples);
  EXPECT_GT(rms, 0.01);
  EXPECT_NEAR(rms / sampled, 1.0, 0.08);  // 300 samples: ~4% standard error of the RMS
  EXPECT_GE(max, rms);
}

TEST(Plan, ScalesAsTheFisherInformationAndCountsTheFill) {
  const sim::SimulationOptions o = SmallRotation();
  const series::Manifest m = SmallPlan(o, "scaling");
  PlanOptions po;
  po.stars_per_frame = o.stars_per_frame;
  po.table_frame_counts = {6, 12};
  const Plan a = MakePlan(m, DefaultCatalogue(), po);
  po.centroid_sigma_um *= 2;
  const Plan b = MakePlan(m, DefaultCatalogue(), po);
  ASSERT_TRUE(a.predicted.determined);
  EXPECT_EQ(a.predicted.frames, 24);
  EXPECT_EQ(a.predicted.stars, 24 * o.stars_per_frame);
  // Every sigma is proportional to the centroid sigma (the information scales as 1/sigma^2).
  EXPECT_NEAR(b.predicted.principal_point_sigma_um.x() / a.predicted.principal_point_sigma_um.x(), 2.0, 1e-3);
  EXPECT_NEAR(b.predicted.focal_length_sigma_um / a.predicted.focal_length_sigma_um, 2.0, 1e-3);
  EXPECT_NEAR(b.predicted.mapping_error_rms_um / a.predicted.mapping_error_rms_um, 2.0, 1e-3);
  EXPECT_NEAR(b.predicted.attitude_sigma_arcsec.z() / a.predicted.attitude_sigma_arcsec.z(), 2.0, 1e-3);
  // Attitude about X of one frame with the calibration fixed: sigma / f / sqrt(N) to ~10%
  // (the tan projection and the star layout make the rest).
  const double expected_x = 0.3e-3 / 125.0 / std::sqrt(o.stars_per_frame) * 206264.806;
  EXPECT_NEAR(a.predicted.attitude_sigma_arcsec.x() / expected_x, 1.0, 0.1);
  EXPECT_NEAR(a.predicted.residual_rms_um / 0.3, 1.0, 0.02);
  // Accuracy improves with frames; the table holds 6, 12 and all 24.
  ASSERT_EQ(a.by_frames.size(), 3u);
  EXPECT_EQ(a.by_frames[2].frames, 24);
  EXPECT_GT(a.by_frames[0].focal_length_sigma_um, a.by_frames[1].focal_length_sigma_um);
  EXPECT_GT(a.by_frames[1].focal_length_sigma_um, a.predicted.focal_length_sigma_um);
  // K_f: per frame from the predicted stars; cumulative non-decreasing; points per cell sum.
  int total = 0;
  for (int c : a.points_per_cell) total += c;
  EXPECT_EQ(total, a.predicted.stars);
  for (size_t i = 1; i < a.frames.size(); ++i) EXPECT_GE(a.frames[i].cumulative_field_fill, a.frames[i - 1].cumulative_field_fill);
  EXPECT_LT(a.frames[0].field_fill, 0.5);
  EXPECT_GT(a.frames.back().cumulative_field_fill, a.frames[0].field_fill);
  EXPECT_NEAR(a.frames.back().cumulative_field_fill, a.predicted.field_fill, 1e-12);
}

TEST(PlanMonteCarlo, PredictionMatchesCalibratedNoiseDraws) {
  // Fewer draws and wider bounds than the acceptance (docs/planning.md: 20 draws, 0.9-1.1 and
  // 0.8-1.25): with 6 draws an RMS is known to ~30% (x0, y0, f) and ~6% (attitude, averaged
  // over 24 frames).
  MonteCarloOptions mo;
  mo.simulation = SmallRotation();
  mo.draws = 6;
  mo.scratch_dir = Scratch("mc");
  const MonteCarloResult r = RunMonteCarlo(DefaultCatalogue(), catalog::CatalogOptions(), mo);
  fs::remove_all(mo.scratch_dir);
  ASSERT_TRUE(r.predicted.determined);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(r.predicted.attitude_sigma_arcsec[a] / r.attitude_error_rms_arcsec[a], 1.0, 0.2) << "axis " << a;
  EXPECT_NEAR(std::log(r.predicted.principal_point_sigma_um.x() / r.principal_point_error_rms_um.x()), 0.0, 0.7);
  EXPECT_NEAR(std::log(r.predicted.principal_point_sigma_um.y() / r.principal_point_error_rms_um.y()), 0.0, 0.7);
  EXPECT_NEAR(std::log(r.predicted.focal_length_sigma_um / r.focal_length_error_rms_um), 0.0, 0.7);
  EXPECT_NEAR(std::log(r.predicted.mapping_error_rms_um / r.mapping_error_rms_um), 0.0, 0.5);
  EXPECT_NEAR(r.predicted.residual_rms_um / r.residual_rms_um, 1.0, 0.05);
}

}  // namespace
}  // namespace starcal::plan
