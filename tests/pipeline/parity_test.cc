// Readout parity through the pipeline (pipeline/parity.h): a simulated mirrored series (the
// simulator's camera with parity flipped, so its detections are those of a mirrored sensor)
// calibrates to the truth with camera.parity flipped (guided by the pointing hints) and with
// parity auto (lost-in-space finds it); the resolution of auto over disagreeing frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "starcal/core/error.h"
#include "starcal/pipeline/parity.h"
#include "starcal/pipeline/run.h"
#include "starcal/pipeline/truth_check.h"
#include "starcal/sim/simulator.h"

namespace starcal::pipeline {
namespace {

calibrate::FrameReport Identified(const std::string& id, Parity parity) {
  calibrate::FrameReport r;
  r.frame_id = id;
  r.parity = parity;
  return r;
}

TEST(PipelineParity, AutoTakesTheFramesParityAndReportsTheOthers) {
  series::Manifest m;
  m.path = "m.json";
  m.camera.parity = Parity::kAuto;
  std::vector<calibrate::FrameReport> reports = {Identified("a", Parity::kFlipped), Identified("b", Parity::kFlipped),
                                                 Identified("c", Parity::kNormal), Identified("d", Parity::kFlipped)};
  reports.push_back(Identified("e", Parity::kNormal));
  reports.back().status = calibrate::FrameStatus::kUnidentified;  // not counted
  const ParityResolution r = ResolveParity(m, &reports);
  EXPECT_EQ(r.parity, Parity::kFlipped);
  EXPECT_TRUE(r.from_frames);
  EXPECT_EQ(r.frames_flipped, 3);
  EXPECT_EQ(r.frames_normal, 1);
  EXPECT_EQ(r.frames_rejected, 1);
  EXPECT_EQ(reports[2].status, calibrate::FrameStatus::kRejected);
  EXPECT_NE(reports[2].reason.find("parity normal"), std::string::npos) << reports[2].reason;
  EXPECT_EQ(reports[0].status, calibrate::FrameStatus::kOk);
  EXPECT_EQ(reports[4].status, calibrate::FrameStatus::kUnidentified);
  EXPECT_EQ(r.Describe(), "parity flipped (auto: 3 of 4 identified frames); 1 frame(s) of the other parity rejected");

  // An even split is an error naming the manifest and the frames.
  std::vector<calibrate::FrameReport> split = {Identified("a", Parity::kFlipped), Identified("b", Parity::kNormal)};
  try {
    ResolveParity(m, &split);
    ADD_FAILURE() << "an even split was resolved";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("m.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("(b)"), std::string::npos) << e.what();
  }
  // A given parity holds; a frame of the other one is a contradiction.
  m.camera.parity = Parity::kNormal;
  std::vector<calibrate::FrameReport> normal = {Identified("a", Parity::kNormal)};
  EXPECT_EQ(ResolveParity(m, &normal).Describe(), "parity normal (given by the manifest)");
  EXPECT_THROW(ResolveParity(m, &split), InputError);
  EXPECT_THROW(SensorOf(m, Parity::kAuto), OptionsError);
}

TEST(PipelineParity, SimulatedMirroredSeriesCalibratesToTheTruthFlippedOrAuto) {
  catalog::Catalog cat;
  try {
    cat = catalog::Catalog::Load(catalog::CatalogOptions());
  } catch (const Error& e) {
    GTEST_SKIP() << "no default catalogue: " << e.what();
  }
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/test_pipeline_parity";
  std::filesystem::remove_all(dir);
  sim::SimulationOptions so = sim::SimulationOptions::Tetra3();
  so.parity = Parity::kFlipped;
  so.frames = 12;
  so.rotation_step_deg = 30;
  so.stars_per_frame = 80;
  so.centroid_sigma_um = 0.5;
  sim::SimulateSeries(so, cat, catalog::CatalogOptions(), dir);
  const series::Manifest flipped = series::ReadManifest(dir + "/manifest.json");
  const sim::Truth truth = sim::ReadTruth(dir + "/truth.json");
  ASSERT_EQ(flipped.camera.parity, Parity::kFlipped);
  ASSERT_EQ(truth.camera.sensor.parity, Parity::kFlipped);

  RunOptions options;
  options.calibration.distortion_degree = 3;
  // Lost in space with parity auto: no pointing hints.
  series::Manifest automatic = flipped;
  automatic.camera.parity = Parity::kAuto;
  for (auto& f : automatic.frames) f.pointing_hint.reset();
  for (const series::Manifest* m : std::vector<const series::Manifest*>{&flipped, &automatic}) {
    SCOPED_TRACE(ParityName(m->camera.parity));
    const RunResult run = pipeline::Run(options, *m, cat);
    for (const auto& r : run.reports) {
      EXPECT_EQ(r.status, calibrate::FrameStatus::kOk) << r.frame_id << ": " << r.reason;
      EXPECT_EQ(r.parity, Parity::kFlipped) << r.frame_id;
    }
    ASSERT_EQ(run.frames.size(), 12u);
    EXPECT_EQ(run.parity.parity, Parity::kFlipped);
    EXPECT_EQ(run.parity.from_frames, m->camera.parity == Parity::kAuto);
    EXPECT_EQ(run.calibration.camera.sensor.parity, Parity::kFlipped);
    // Against the truth, gauge-free, as the normal series of run_test.cc (0.5 um, 12 x 80 stars).
    const RunTruthComparison cmp = CompareRunWithTruth(run.calibration, run.frames, truth, 3, "truth.json");
    EXPECT_LT(cmp.pooled.mapping_rms_um, 0.15) << cmp.pooled.mapping_rms_um;
    EXPECT_EQ(cmp.pooled.frames, 12);
    // Principal point, f (canonical gauge) and the attitudes (proper rotations) against the truth.
    const calibrate::TruthComparison& t = cmp.pooled;
    std::printf("%s: mapping RMS %.4f um, x0 %+.3f um, y0 %+.3f um, f %+.3f um, attitude RMS (%.2f, %.2f, %.2f)\"; %s\n",
                ParityName(m->camera.parity), t.mapping_rms_um, t.x0_error_um, t.y0_error_um, t.f_error_um,
                t.attitude_error_rms_arcsec.x(), t.attitude_error_rms_arcsec.y(), t.attitude_error_rms_arcsec.z(),
                run.parity.Describe().c_str());
    // Principal point within 4 of its stated 1-sigma (12 frames of a 40"/px camera determine it
    // to a few um only: compilers' rounding moved it by 9 um, 2 sigma, between GCC and clang).
    ASSERT_GE(run.calibration.covariance.rows(), 2);
    const double sigma_x0_um = std::sqrt(run.calibration.covariance(0, 0)) * 1e3;
    const double sigma_y0_um = std::sqrt(run.calibration.covariance(1, 1)) * 1e3;
    std::printf("  principal point 1-sigma (%.3f, %.3f) um\n", sigma_x0_um, sigma_y0_um);
    EXPECT_LT(std::abs(t.x0_error_um), 4.0 * sigma_x0_um);
    EXPECT_LT(std::abs(t.y0_error_um), 4.0 * sigma_y0_um);
    EXPECT_LT(std::abs(t.f_error_um), so.pixel_pitch_um);
    EXPECT_LT(t.attitude_error_rms_arcsec.maxCoeff(), 10.0);  // a 40"/px camera
    const nlohmann::json j = run.CalibrationJson(nlohmann::json::object());
    EXPECT_EQ(j.at("parity"), "flipped");
  }
}

}  // namespace
}  // namespace starcal::pipeline
