// The 8 real tetra3 frames identified with no focal length in the manifest (SPEC section 4:
// identification searches fields of view of 2..60 deg over the scale-band pattern databases):
// all 8 identified, with the attitudes of the identification that knows f, and the identified
// focal length within 0.2 % of the value the calibration (with f given) finds. Skipped without
// the shared data.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "starcal/calibrate/joint_calibration.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/core/units.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/series/manifest.h"

namespace starcal::pipeline {
namespace {

const std::string kFrameDir = std::string(STARCAL_SHARED_DIR) + "/data/real/tetra3";
const char* kPointings[8] = {"Alt40_Azi-135", "Alt40_Azi-45", "Alt40_Azi135", "Alt40_Azi45",
                             "Alt60_Azi-135", "Alt60_Azi-45", "Alt60_Azi135", "Alt60_Azi45"};

// The tetra3 manifest (scripts/real_tetra3_manifest.py), with or without its 35 mm focal length.
series::Manifest Tetra3Manifest(bool with_focal_length) {
  nlohmann::json j = {{"camera", {{"width_px", 1024}, {"height_px", 768}, {"pixel_pitch_um", 6.9}, {"parity", "normal"}}},
                      {"catalog", {{"max_magnitude", 9.0}}}};
  if (with_focal_length) j["camera"]["focal_length_mm"] = 35.0;
  for (const char* p : kPointings)
    j["frames"].push_back({{"id", p},
                           {"series", "tetra3"},
                           {"time_utc", "2019-07-29T20:47:26Z"},
                           {"image", kFrameDir + "/2019-07-29T204726_" + p + "_Try1.tiff"}});
  return series::ParseManifest(j.dump(), "tetra3 test manifest", kFrameDir);
}

// The camera block's focal length: nominal, range or nothing (SPEC section 4).
series::Manifest WithCamera(const std::string& camera_extra) {
  static const std::string folder = [] {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "starcal_manifest_focal_test";
    std::filesystem::create_directories(dir);
    WriteFileAtomic((dir / "det.csv").string(), "x_px,y_px,flux\n1,2,3\n");
    return dir.string();
  }();
  return series::ParseManifest(R"({"camera": {"width_px": 1024, "height_px": 768, "pixel_pitch_um": 6.9)" +
                                   camera_extra + R"(}, "frames": [{"id": "a", "time_utc": "2020-01-01T00:00:00Z",
                                   "detections": "det.csv"}]})",
                               "m.json", folder);
}
std::string ErrorOf(const std::string& camera_extra) {
  try {
    WithCamera(camera_extra);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ManifestFocalLength, NominalRangeOrNothing) {
  const series::Manifest nominal = WithCamera(R"(, "focal_length_mm": 35)");
  EXPECT_EQ(*nominal.camera.focal_length_mm, 35.0);
  EXPECT_NEAR(series::FocalSearchRangeMm(nominal.camera).first, 31.5, 1e-12);
  EXPECT_NEAR(series::FocalSearchRangeMm(nominal.camera).second, 38.5, 1e-12);
  const series::Manifest range = WithCamera(R"(, "focal_length_range_mm": [20, 50])");
  EXPECT_FALSE(range.camera.focal_length_mm.has_value());
  EXPECT_EQ(series::FocalSearchRangeMm(range.camera), std::make_pair(20.0, 50.0));
  EXPECT_NEAR(series::StartingFocalLengthMm(range.camera), std::sqrt(1000.0), 1e-12);
  // Nothing: fields of view 2..60 deg across the 7.0656 mm width.
  const series::Manifest none = WithCamera("");
  const auto [lo, hi] = series::FocalSearchRangeMm(none.camera);
  EXPECT_NEAR(2.0 * std::atan(0.5 * 1024 * 6.9e-3 / lo) * kRadToDeg, 60.0, 1e-9);
  EXPECT_NEAR(2.0 * std::atan(0.5 * 1024 * 6.9e-3 / hi) * kRadToDeg, 2.0, 1e-9);
  // Written back as read.
  EXPECT_EQ(series::ManifestToJson(range, "/tmp")["camera"]["focal_length_range_mm"], nlohmann::json({20.0, 50.0}));
  EXPECT_FALSE(series::ManifestToJson(none, "/tmp")["camera"].contains("focal_length_mm"));
  EXPECT_EQ(ErrorOf(R"(, "focal_length_mm": 35, "focal_length_range_mm": [20, 50])"),
            "m.json: camera.focal_length_range_mm: conflicts with 'focal_length_mm' (give one of them)");
  EXPECT_EQ(ErrorOf(R"(, "focal_length_range_mm": [50, 20])"),
            "m.json: camera.focal_length_range_mm: min 50 mm must be below max 20 mm");
  EXPECT_EQ(ErrorOf(R"(, "focal_length_range_mm": [0, 20])"),
            "m.json: camera.focal_length_range_mm: 0 mm is outside (0, 100000] mm");
  EXPECT_EQ(ErrorOf(R"(, "focal_length_range_mm": 20)"),
            "m.json: camera.focal_length_range_mm: must be an array of 2 numbers [min, max] (mm)");
}

TEST(Tetra3NoFocalLength, AllEightIdentifiedAndTheFocalLengthIsTheCalibratedOne) {
  if (!std::filesystem::exists(kFrameDir + "/2019-07-29T204726_Alt40_Azi45_Try1.tiff"))
    GTEST_SKIP() << "shared tetra3 frames not found in " << kFrameDir;
  const series::Manifest blind = Tetra3Manifest(false), known = Tetra3Manifest(true);
  ASSERT_FALSE(blind.camera.focal_length_mm.has_value());
  const catalog::Catalog cat = catalog::Catalog::Load(CatalogOptionsFor(blind));
  IdentifyOptions io;
  io.num_threads = 2;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<calibrate::FrameReport> found = IdentifyFrames(blind, cat, io);
  const double blind_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const std::vector<calibrate::FrameReport> reference = IdentifyFrames(known, cat, io);
  ASSERT_EQ(found.size(), 8u);
  for (size_t i = 0; i < found.size(); ++i) {
    ASSERT_EQ(found[i].status, calibrate::FrameStatus::kOk) << found[i].frame_id << ": " << found[i].reason;
    ASSERT_EQ(reference[i].status, calibrate::FrameStatus::kOk) << reference[i].frame_id << ": " << reference[i].reason;
    // Same answer as the identification that knows f: attitude within 1", f within 0.01 %.
    EXPECT_LT(found[i].identification.cam_from_icrs.angularDistance(reference[i].identification.cam_from_icrs) *
                  kRadToArcsec, 1.0) << found[i].frame_id;
    EXPECT_NEAR(found[i].identification.focal_length_mm / reference[i].identification.focal_length_mm, 1.0, 1e-4);
  }
  const double identified_mm = MeanIdentifiedFocalLengthMm(found, 0.0);
  // The calibrated value: the joint calibration (cubic distortion) of the frames identified with f.
  std::vector<int> frame_of_report;
  const auto frames = CalibrationFrames(reference, &frame_of_report);
  calibrate::JointOptions jo;
  jo.distortion_degree = 3;
  jo.num_threads = 2;
  const calibrate::CalibrationResult cal = calibrate::CalibrateJoint(frames, {1024, 768, 6.9}, 35.0, jo);
  std::printf("no focal length: 8/8 identified in %.1f s (databases included); f identified %.4f mm, "
              "calibrated %.4f mm (%+.3f %%)\n", blind_s, identified_mm, cal.camera.focal_length_mm,
              100.0 * (identified_mm / cal.camera.focal_length_mm - 1.0));
  EXPECT_NEAR(identified_mm / cal.camera.focal_length_mm, 1.0, 0.002);
}

}  // namespace
}  // namespace starcal::pipeline
