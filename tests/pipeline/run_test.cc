// pipeline::Run, the in-memory pipeline: the same calibration from frames held in memory as from
// their files, close to the simulation's truth; options the method cannot apply are refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <memory>

#include "starcal/core/error.h"
#include "starcal/pipeline/memory_estimate.h"
#include "starcal/pipeline/run.h"
#include "starcal/pipeline/truth_check.h"
#include "starcal/series/detections_csv.h"
#include "starcal/sim/simulator.h"

namespace starcal::pipeline {
namespace {

catalog::Catalog LoadDefaultCatalog() {
  catalog::CatalogOptions co;
  return catalog::Catalog::Load(co);
}

TEST(PipelineRun, InMemoryFramesGiveTheFileResultAndMatchTheTruth) {
  catalog::Catalog cat;
  try {
    cat = LoadDefaultCatalog();
  } catch (const Error& e) {
    GTEST_SKIP() << "no default catalogue: " << e.what();
  }
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/test_pipeline_run";
  std::filesystem::remove_all(dir);
  sim::SimulationOptions so = sim::SimulationOptions::Tetra3();
  so.frames = 12;
  so.rotation_step_deg = 30;
  so.stars_per_frame = 80;
  so.centroid_sigma_um = 0.5;
  sim::SimulateSeries(so, cat, catalog::CatalogOptions(), dir);
  const series::Manifest from_files = series::ReadManifest(dir + "/manifest.json");
  const sim::Truth truth = sim::ReadTruth(dir + "/truth.json");

  RunOptions options;
  options.calibration.distortion_degree = 3;
  const RunResult a = pipeline::Run(options, from_files, cat);

  series::Manifest in_memory = from_files;
  for (auto& f : in_memory.frames) {
    f.detections = std::make_shared<const std::vector<detect::Detection>>(series::ReadDetectionsCsv(f.detections_path));
    f.detections_path.clear();
  }
  const RunResult b = pipeline::Run(options, in_memory, cat);
  ASSERT_EQ(a.frames.size(), 12u);
  ASSERT_EQ(b.frames.size(), 12u);
  EXPECT_EQ(a.calibration.camera.focal_length_mm, b.calibration.camera.focal_length_mm);
  EXPECT_EQ(a.calibration.camera.principal_point_mm, b.calibration.camera.principal_point_mm);
  EXPECT_EQ(a.calibration.camera.du_coeffs_um, b.calibration.camera.du_coeffs_um);
  EXPECT_EQ(a.calibration.fit.observations, b.calibration.fit.observations);
  for (const auto& r : b.reports) EXPECT_EQ(r.status, calibrate::FrameStatus::kOk) << r.frame_id << ": " << r.reason;

  // Against the truth, gauge-free: 0.5 um centroids, 12 frames of 80 stars.
  const RunTruthComparison cmp = CompareRunWithTruth(b.calibration, b.frames, truth, 3, "truth.json");
  EXPECT_LT(cmp.pooled.mapping_rms_um, 0.15) << cmp.pooled.mapping_rms_um;
  EXPECT_EQ(cmp.pooled.frames, 12);

  // calibration.json of the run carries the camera it returned.
  const nlohmann::json j = b.CalibrationJson(nlohmann::json::object());
  EXPECT_EQ(j.at("focal_length_mm").get<double>(), b.calibration.camera.focal_length_mm);

  // A frame with two sources of stars is reported, not guessed.
  series::Manifest both = in_memory;
  both.frames[0].detections_path = from_files.frames[0].detections_path;
  const RunResult c = pipeline::Run(options, both, cat);
  EXPECT_EQ(c.reports[0].status, calibrate::FrameStatus::kUnreadable);
  EXPECT_NE(c.reports[0].reason.find("more than one"), std::string::npos) << c.reports[0].reason;
  EXPECT_EQ(c.frames.size(), 11u);
}

// The memory estimate (pipeline/memory_estimate.h) from the frames' stars, and the refusal
// before any work when it exceeds the budget.
TEST(PipelineRun, SeriesLargerThanTheMemoryBudgetIsRefusedBeforeAnyWork) {
  auto stars = std::make_shared<std::vector<detect::Detection>>(300);
  series::Manifest m;
  m.path = "big.json";
  m.camera.width_px = 1024;
  m.camera.height_px = 768;
  m.camera.pixel_pitch_um = 6.9;
  m.camera.focal_length_mm = 35.0;
  for (int i = 0; i < 1000; ++i) {
    series::FrameSpec f;
    f.id = "f" + std::to_string(i);
    f.detections = stars;
    m.frames.push_back(f);
  }
  const MemoryEstimate e = EstimateRunMemory(m);
  EXPECT_EQ(e.frames, 1000);
  EXPECT_EQ(e.star_observations, 300000);
  EXPECT_EQ(e.peak_bytes, (64LL << 20) + 340LL * 300000);  // 169 MB
  EXPECT_NO_THROW(CheckRunMemory(m, 300'000'000));
  EXPECT_NO_THROW(CheckRunMemory(m, -1));
  try {
    CheckRunMemory(m, 100'000'000);
    FAIL() << "not refused";
  } catch (const InputError& err) {
    EXPECT_NE(std::string(err.what()).find("big.json: calibrating 1000 frames (~300000 stars) needs about 0.17 GB, more "
                                           "than the 0.10 GB allowed"), std::string::npos) << err.what();
  }
  RunOptions options;
  options.calibration.distortion_degree = 3;
  options.memory_budget_bytes = 100'000'000;
  const catalog::Catalog empty;  // never reached: refused before identification
  EXPECT_THROW(pipeline::Run(options, m, empty), InputError);
}

TEST(PipelineRun, OptionsTheMethodCannotApplyAreRefused) {
  auto why = [](const CalibrationOptions& o) {
    std::string error;
    return o.IsValid(&error) ? std::string("valid") : error;
  };
  CalibrationOptions o;
  EXPECT_EQ(why(o), "valid");
  o.method = CalibrationMethod::kStepwise;
  EXPECT_EQ(why(o), "valid");
  o.distortion_degree = 0;
  EXPECT_NE(why(o).find("needs distortion degree >= 1"), std::string::npos) << why(o);
  o.distortion_degree = 5;
  o.sigma_floor_px = 0.05;
  EXPECT_NE(why(o).find("sigma floor"), std::string::npos) << why(o);
  o.sigma_floor_px = 0;
  o.loss = RobustLoss::kCauchy;
  EXPECT_NE(why(o).find("robust loss"), std::string::npos) << why(o);
  o.loss.reset();
  o.refraction = RefractionMode::kEstimate;
  EXPECT_NE(why(o).find("refraction"), std::string::npos) << why(o);
  o = CalibrationOptions();
  o.stepwise_iterations = 4;
  EXPECT_NE(why(o).find("stepwise iterations"), std::string::npos) << why(o);
  o = CalibrationOptions();
  o.refraction_zenith_start_icrs = Eigen::Vector3d::UnitZ();
  EXPECT_NE(why(o).find("needs the refraction estimate"), std::string::npos) << why(o);

  // The refraction estimate with a site whose refraction is applied already.
  series::Manifest m;
  m.path = "m.json";
  m.camera = {1024, 768, 6.9, 35.0, std::nullopt, Parity::kAuto, "", nullptr, image::ColourChannel::kSum, "", nullptr};
  m.site = astrometry::Site{};
  CalibrationOptions estimate;
  estimate.refraction = RefractionMode::kEstimate;
  EXPECT_THROW(MakeCalibrator(estimate, m, 35.0), OptionsError);
  // The analyses need a folder.
  RunOptions ro;
  ro.analyses = true;
  std::string error;
  EXPECT_FALSE(ro.IsValid(&error));
  EXPECT_NE(error.find("folder"), std::string::npos);
}

}  // namespace
}  // namespace starcal::pipeline
