// Pointing hints (issue 16): roll optional, a failed or unverified hinted match falls back to
// lost-in-space with the reason kept, and a hint far from the truth never gives a wrong attitude.
// A simulated tetra3 series (truth attitudes) identified with hints rotated away from the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>

#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/sim/simulator.h"

namespace starcal::pipeline {
namespace {

struct HintCase {
  const char* name;
  double offset_deg;  // rotation of the hint away from the truth (about a random axis)
  bool has_roll;
  const char* identified_by;  // expected
};

TEST(PipelineHints, FarOrRolllessHintsFallBackToLostInSpaceAndNeverGiveAWrongAttitude) {
  catalog::Catalog cat;
  try {
    cat = catalog::Catalog::Load(catalog::CatalogOptions());
  } catch (const Error& e) {
    GTEST_SKIP() << "no default catalogue: " << e.what();
  }
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/test_pipeline_hints";
  std::filesystem::remove_all(dir);
  sim::SimulationOptions so = sim::SimulationOptions::Tetra3();
  so.frames = 8;
  so.rotation_step_deg = 40;
  so.stars_per_frame = 60;
  sim::SimulateSeries(so, cat, catalog::CatalogOptions(), dir);
  const series::Manifest simulated = series::ReadManifest(dir + "/manifest.json");
  const sim::Truth truth = sim::ReadTruth(dir + "/truth.json");
  ASSERT_EQ(truth.cam_from_icrs.size(), simulated.frames.size());

  const HintCase cases[] = {{"within 1 deg (the simulation's)", 1.0, true, "hint"},
                            {"no roll_deg", 1.0, false, "lost_in_space"},
                            {"10 deg off", 10.0, true, "lost_in_space"},
                            {"30 deg off", 30.0, true, "lost_in_space"},
                            {"90 deg off", 90.0, true, "lost_in_space"}};
  // The attitudes found from the simulation's hints: every other case must give the same (the
  // nominal pinhole puts all of them ~170" from the truth, the true principal point's offset).
  std::vector<Eigen::Quaterniond> reference;
  std::mt19937 rng(16);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (const HintCase& c : cases) {
    SCOPED_TRACE(c.name);
    series::Manifest m = simulated;
    for (size_t i = 0; i < m.frames.size(); ++i) {
      const Eigen::Vector3d axis = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      const Eigen::Quaterniond hint =
          QuaternionFromRotationVector(axis * c.offset_deg * kDegToRad) * truth.cam_from_icrs[i];
      m.frames[i].pointing_hint = PointingFromCamFromIcrs(hint);
      if (!c.has_roll) m.frames[i].pointing_hint->roll_rad = 0.0;
      m.frames[i].pointing_hint_has_roll = c.has_roll;
    }
    const std::vector<calibrate::FrameReport> reports = IdentifyFrames(m, cat, IdentifyOptions());
    int identified = 0, not_verified = 0;
    double worst_arcsec = 0.0, worst_vs_reference_arcsec = 0.0;
    for (size_t i = 0; i < reports.size(); ++i) {
      const calibrate::FrameReport& r = reports[i];
      SCOPED_TRACE(r.frame_id + ": " + r.reason + " / " + r.hint_note);
      if (r.status != calibrate::FrameStatus::kOk) continue;
      ++identified;
      const double error_arcsec = r.identification.cam_from_icrs.angularDistance(truth.cam_from_icrs[i]) * kRadToArcsec;
      worst_arcsec = std::max(worst_arcsec, error_arcsec);
      EXPECT_LT(error_arcsec, 600.0);  // a wrong attitude is degrees off
      if (reference.size() < reports.size()) {
        reference.push_back(r.identification.cam_from_icrs);
      } else {
        const double vs_reference_arcsec = r.identification.cam_from_icrs.angularDistance(reference[i]) * kRadToArcsec;
        worst_vs_reference_arcsec = std::max(worst_vs_reference_arcsec, vs_reference_arcsec);
        EXPECT_LT(vs_reference_arcsec, 5.0);
      }
      not_verified += r.hint_note.find("not verified") != std::string::npos;
      EXPECT_EQ(r.identified_by, c.identified_by);
      EXPECT_LE(r.false_match_probability, 1e-9);
      // The reason the hint was not used is kept; none when it was.
      EXPECT_EQ(r.hint_note.empty(), std::string(c.identified_by) == "hint");
      if (!c.has_roll) EXPECT_NE(r.hint_note.find("no roll_deg"), std::string::npos);
    }
    std::printf("hint %s: %d/%zu identified, worst attitude error %.1f\" (vs the simulation's hints %.2f\"), %d hinted "
                "matches rejected by the verification; first note: %s\n",
                c.name, identified, reports.size(), worst_arcsec, worst_vs_reference_arcsec, not_verified,
                reports.front().hint_note.c_str());
    EXPECT_EQ(identified, static_cast<int>(reports.size()));
  }
}

}  // namespace
}  // namespace starcal::pipeline

namespace starcal::pipeline {
namespace {

// Detection options reach the detection of image frames (IdentifyOptions::detection), and are
// refused where the frames are detections (detection does not run).
TEST(PipelineDetectionOptions, ReachImageFramesAndAreRefusedOnDetections) {
  catalog::Catalog cat;
  try {
    cat = catalog::Catalog::Load(catalog::CatalogOptions());
  } catch (const Error& e) {
    GTEST_SKIP() << "no default catalogue: " << e.what();
  }
  const std::string dir = std::string(STARCAL_BINARY_DIR) + "/test_pipeline_detection_options";
  std::filesystem::remove_all(dir);
  sim::SimulationOptions so = sim::SimulationOptions::Tetra3();
  so.frames = 2;
  so.stars_per_frame = 60;
  so.images.enabled = true;
  sim::SimulateSeries(so, cat, catalog::CatalogOptions(), dir);
  const series::Manifest m = series::ReadManifest(dir + "/manifest.json");
  IdentifyOptions strict;
  strict.detection.min_snr = 15.0;
  strict.detection_options_given = {"--min-snr"};
  const auto loose = IdentifyFrames(m, cat, IdentifyOptions());
  const auto cut = IdentifyFrames(m, cat, strict);
  for (size_t i = 0; i < loose.size(); ++i) {
    EXPECT_EQ(loose[i].status, calibrate::FrameStatus::kOk) << loose[i].reason;
    EXPECT_GT(cut[i].stars_detected, 0);
    EXPECT_LT(cut[i].stars_detected, loose[i].stars_detected);
    std::printf("frame %zu: %d detections at min_snr 6, %d at 15\n", i, loose[i].stars_detected, cut[i].stars_detected);
  }
  series::Manifest detections = m;
  detections.frames[1].image_path.clear();
  detections.frames[1].detections = std::make_shared<const std::vector<detect::Detection>>();
  try {
    IdentifyFrames(detections, cat, strict);
    ADD_FAILURE() << "detection options on a detections frame were accepted";
  } catch (const OptionsError& e) {
    EXPECT_NE(std::string(e.what()).find("--min-snr: frame " + m.frames[1].id), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace starcal::pipeline
