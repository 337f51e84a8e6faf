// starcal detect on whole manifests (pipeline::DetectFrames) and the end-to-end path
// simulate --images -> detect -> calibrate, compared with the same series given exact-noise
// detections (truth + Cramer-Rao noise of each rendered star); the 8 real tetra3 frames via a
// manifest written in the test's temp dir; a truncated FITS reported unreadable.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/accuracy.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/image/image_io.h"
#include "starcal/image/render.h"
#include "starcal/pipeline/detect_frames.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/series/detections_csv.h"
#include "starcal/sim/simulator.h"

namespace starcal::pipeline {
namespace {

namespace fs = std::filesystem;

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Writes a valid 1024 x 768 FITS and cuts it in half.
std::string TruncatedFits(const std::string& dir) {
  image::RenderOptions r;
  r.width_px = 1024;
  r.height_px = 768;
  r.sky_e_per_px = 100;
  const std::string path = dir + "/truncated.fits";
  image::WriteFits16(path, image::RenderStarImage({{100, 100, 1e5}}, r));
  fs::resize_file(path, fs::file_size(path) / 2);
  return path;
}

const char* kRealFrames[] = {
    "2019-07-29T204726_Alt40_Azi-135_Try1", "2019-07-29T204726_Alt40_Azi-45_Try1",
    "2019-07-29T204726_Alt40_Azi135_Try1",  "2019-07-29T204726_Alt40_Azi45_Try1",
    "2019-07-29T204726_Alt60_Azi-135_Try1", "2019-07-29T204726_Alt60_Azi-45_Try1",
    "2019-07-29T204726_Alt60_Azi135_Try1",  "2019-07-29T204726_Alt60_Azi45_Try1"};

// The 8 real frames, referenced (not copied) from a manifest in the temp dir, plus a truncated
// FITS: all 8 usable with tens of stars, the truncated one unreadable, named in the reason.
TEST(DetectFrames, RealTetra3FramesAndATruncatedFits) {
  const std::string real = std::string(STARCAL_SHARED_DIR) + "/data/real/tetra3/";
  if (!fs::exists(real + kRealFrames[0] + ".tiff")) GTEST_SKIP() << "real frames absent";
  const std::string dir = FreshDir("starcal_detect_real");
  const std::string truncated = TruncatedFits(dir);
  nlohmann::json frames = nlohmann::json::array();
  for (const char* name : kRealFrames)
    frames.push_back({{"id", name}, {"time_utc", "2019-07-29T20:47:26.000Z"}, {"image", real + name + ".tiff"}});
  frames.push_back({{"id", "broken"}, {"time_utc", "2019-07-29T20:47:27.000Z"}, {"image", "truncated.fits"}});
  const nlohmann::json manifest = {
      {"camera", {{"width_px", 1024}, {"height_px", 768}, {"pixel_pitch_um", 6.9}, {"focal_length_mm", 35.0}}},
      {"frames", frames}};
  WriteFileAtomic(dir + "/manifest.json", manifest.dump(2));
  const series::Manifest m = series::ReadManifest(dir + "/manifest.json");
  DetectFramesOptions options;
  options.num_threads = 2;
  int progress_calls = 0;
  const std::vector<FrameDetection> results =
      DetectFrames(m, options, dir + "/out", [&](int done, int total) {
        ++progress_calls;
        EXPECT_LE(done, total);
      });
  ASSERT_EQ(results.size(), 9u);
  EXPECT_EQ(progress_calls, 9);
  for (size_t i = 0; i < 8; ++i) {
    const FrameDetection& r = results[i];
    std::printf("%s: %s, %d stars, background %.1f ADU, noise %.2f ADU, %.3f s\n", r.frame_id.c_str(),
                r.status.c_str(), r.summary.stars, r.summary.background_median_adu, r.summary.noise_median_adu,
                r.seconds);
    EXPECT_EQ(r.frame_id, kRealFrames[i]);
    EXPECT_EQ(r.status, "ok") << r.reason;
    EXPECT_GE(r.summary.stars, 20);
    EXPECT_GT(r.summary.noise_median_adu, 0.0);
    // The CSV holds exactly the frame's detections.
    EXPECT_EQ(series::ReadDetectionsCsv(r.detections_path).size(), static_cast<size_t>(r.summary.stars));
  }
  EXPECT_EQ(results[8].status, "unreadable");
  EXPECT_NE(results[8].reason.find("truncated.fits"), std::string::npos) << results[8].reason;
  EXPECT_EQ(results[8].reason.find('\n'), std::string::npos);
  // The new manifest: the 8 good frames, each pointing at its CSV, readable again.
  const series::Manifest detected = DetectedManifest(m, results);
  WriteFileAtomic(dir + "/out/manifest.json", series::ManifestToJson(detected, dir + "/out").dump(2));
  const series::Manifest back = series::ReadManifest(dir + "/out/manifest.json");
  ASSERT_EQ(back.frames.size(), 8u);
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_TRUE(back.frames[i].image_path.empty());
    EXPECT_EQ(back.frames[i].detections_path, results[i].detections_path);
  }
  const nlohmann::json summary = DetectionSummaryJson(results);
  EXPECT_EQ(summary["frames_ok"], 8);
  EXPECT_EQ(summary["frames_unreadable"], 1);
  EXPECT_EQ(summary["frames"][8]["usable"], false);
  // The gain of each frame's fit and where it came from (no GAIN keyword in the TIFFs).
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(summary["frames"][i]["gain_source"], detect::GainSourceName(results[i].summary.gain_source));
    EXPECT_NE(results[i].summary.gain_source, detect::GainSource::kKeyword);
    EXPECT_TRUE(summary["frames"][i].contains("gain_sigma_e_per_adu"));
  }
  EXPECT_TRUE(summary["frames"][8]["gain_e_per_adu"].is_null());
}

struct SeriesAccuracy {
  double mapping_rms_um = 0;
  int frames = 0, observations = 0;
};

// identify -> joint calibration -> comparison with truth, as `starcal calibrate --truth`.
SeriesAccuracy Calibrate(const std::string& manifest_path, const sim::Truth& truth, const catalog::Catalog& cat) {
  const series::Manifest m = series::ReadManifest(manifest_path);
  IdentifyOptions io;
  io.num_threads = 2;
  const auto reports = IdentifyFrames(m, cat, io);
  std::vector<int> frame_of_report;
  const auto frames = CalibrationFrames(reports, &frame_of_report);
  const camera::SensorGeometry sensor{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um};
  calibrate::JointOptions jo;
  jo.num_threads = 2;
  const calibrate::CalibrationResult result = calibrate::CalibrateJoint(frames, sensor, *m.camera.focal_length_mm, jo);
  std::vector<Eigen::Quaterniond> attitudes;
  double f_sum = 0;
  for (const auto& f : frames) {
    const size_t k = std::find(truth.frame_ids.begin(), truth.frame_ids.end(), f.frame_id) - truth.frame_ids.begin();
    attitudes.push_back(truth.cam_from_icrs.at(k));
    f_sum += truth.focal_length_mm.at(k);
  }
  camera::CameraModel true_camera = truth.camera;
  true_camera.focal_length_mm = f_sum / frames.size();
  const auto cmp = calibrate::CompareWithTruth(result, true_camera, attitudes, jo.distortion_degree);
  return {cmp.mapping_rms_um, static_cast<int>(frames.size()), result.fit.observations};
}

// simulate --images (tetra3 camera, 12 frames) -> detect -> calibrate: mapping error against
// the same series with exact-noise detections.
TEST(ImagesEndToEnd, DetectedImagesCalibrateAsWellAsExactNoiseDetections) {
  catalog::CatalogOptions co;
  catalog::Catalog cat;
  try {
    cat = catalog::Catalog::Load(co);
  } catch (const Error& e) {
    GTEST_SKIP() << "no default catalogue: " << e.what();
  }
  // One realisation's mapping error scatters by ~17% (8 seeds: per-seed ratios 0.77-1.33, see
  // docs/detection.md), so four series are pooled: RMS over seeds of each mapping error.
  double images_ss = 0, exact_ss = 0;
  const int seeds = 4;
  for (int seed = 1; seed <= seeds; ++seed) {
    sim::SimulationOptions o = sim::SimulationOptions::Tetra3();
    o.frames = 12;
    o.rotation_step_deg = 30.0;
    o.stars_per_frame = 200;
    o.exposure_ms = 500;
    o.seed = seed;
    o.images.enabled = true;
    o.images.also_detections = true;
    o.images.f_number = 1.9;
    const std::string dir = FreshDir("starcal_images_e2e");
    sim::SimulateSeries(o, cat, co, dir + "/sim");
    const series::Manifest m = series::ReadManifest(dir + "/sim/manifest.json");
    DetectFramesOptions d;
    d.num_threads = 2;
    d.detect.fwhm_guess_px = o.images.fwhm_px;
    const auto detected = DetectFrames(m, d, dir + "/det");
    for (const auto& r : detected) EXPECT_EQ(r.status, "ok") << r.frame_id << ": " << r.reason;
    WriteFileAtomic(dir + "/det/manifest.json",
                    series::ManifestToJson(DetectedManifest(m, detected), dir + "/det").dump(2));
    const sim::Truth truth = sim::ReadTruth(dir + "/sim/truth.json");
    const SeriesAccuracy images = Calibrate(dir + "/det/manifest.json", truth, cat);
    const SeriesAccuracy exact = Calibrate(dir + "/sim/manifest_detections.json", truth, cat);
    std::printf("seed %d, 12 rendered tetra3 frames: mapping error RMS %.4f um from images (%d frames, %d stars), "
                "%.4f um from exact-noise detections (%d frames, %d stars); ratio %.3f\n",
                seed, images.mapping_rms_um, images.frames, images.observations, exact.mapping_rms_um, exact.frames,
                exact.observations, images.mapping_rms_um / exact.mapping_rms_um);
    EXPECT_EQ(images.frames, 12);
    EXPECT_EQ(exact.frames, 12);
    // Detection finds about as many stars as the exact-noise set holds (SNR >= 6 by the bound).
    EXPECT_GT(images.observations, 0.9 * exact.observations);
    images_ss += images.mapping_rms_um * images.mapping_rms_um;
    exact_ss += exact.mapping_rms_um * exact.mapping_rms_um;
  }
  const double ratio = std::sqrt(images_ss / exact_ss);
  std::printf("pooled over %d seeds: mapping error RMS %.4f um (images) / %.4f um (exact noise) = %.3f\n", seeds,
              std::sqrt(images_ss / seeds), std::sqrt(exact_ss / seeds), ratio);
  RecordProperty("mapping_rms_ratio", std::to_string(ratio));
  // Acceptance is 1.1 on large samples (docs); a 4-seed pool has ~0.09 of sampling spread.
  EXPECT_LT(ratio, 1.25);
  EXPECT_GT(ratio, 0.75);
}

// identify / calibrate / run on image frames apply the series hot-pixel map as `starcal detect`
// does: IdentifyFrames on the images gives the map of DetectFrames and, star for star, the
// positions identified from detect's CSVs; without the map some star near a hot pixel moves.
TEST(ImagesEndToEnd, IdentifyOnImagesMasksTheSeriesHotPixelMapAsDetectDoes) {
  catalog::CatalogOptions co;
  catalog::Catalog cat;
  try {
    cat = catalog::Catalog::Load(co);
  } catch (const Error& e) {
    GTEST_SKIP() << "no default catalogue: " << e.what();
  }
  sim::SimulationOptions o = sim::SimulationOptions::Tetra3();
  o.frames = 8;
  o.rotation_step_deg = 40.0;
  o.stars_per_frame = 200;
  o.exposure_ms = 500;
  o.seed = 3;
  o.images.enabled = true;
  o.images.f_number = 1.9;
  o.images.hot_pixel_fraction = 1e-3;  // ~790 static hot pixels: many beside stars
  const std::string dir = FreshDir("starcal_images_hot_map");
  sim::SimulateSeries(o, cat, co, dir + "/sim");
  const series::Manifest m = series::ReadManifest(dir + "/sim/manifest.json");
  DetectFramesOptions d;
  d.num_threads = 2;
  d.detect.fwhm_guess_px = o.images.fwhm_px;
  SeriesMasks detect_masks;
  const auto detected = DetectFrames(m, d, dir + "/det", nullptr, &detect_masks);
  WriteFileAtomic(dir + "/det/manifest.json", series::ManifestToJson(DetectedManifest(m, detected), dir + "/det").dump(2));
  IdentifyOptions io;
  io.num_threads = 2;
  io.detection = d.detect;
  const auto from_csv = IdentifyFrames(series::ReadManifest(dir + "/det/manifest.json"), cat, io);
  IdentifyOutcome outcome;
  int progress_calls = 0, last_done = 0;
  const auto from_images = IdentifyFrames(m, cat, io, [&](int done, int total) {
    ++progress_calls;
    EXPECT_EQ(total, 2 * o.frames);  // detection, then identification
    last_done = done;
  }, &outcome);
  const SeriesMasks& masks = outcome.masks;
  IdentifyOptions no_map = io;
  no_map.hot_pixel_map = false;
  IdentifyOutcome no_map_outcome;
  const auto without_map = IdentifyFrames(m, cat, no_map, nullptr, &no_map_outcome);
  const SeriesMasks& no_masks = no_map_outcome.masks;
  EXPECT_EQ(progress_calls, 2 * o.frames);
  EXPECT_EQ(last_done, 2 * o.frames);
  ASSERT_TRUE(masks.hot_pixel_map);
  EXPECT_FALSE(no_masks.hot_pixel_map);
  EXPECT_GT(masks.hot_pixels.size(), 100u);
  ASSERT_EQ(masks.hot_pixels.size(), detect_masks.hot_pixels.size());
  for (size_t k = 0; k < masks.hot_pixels.size(); ++k) {
    EXPECT_EQ(masks.hot_pixels[k].x_px, detect_masks.hot_pixels[k].x_px);
    EXPECT_EQ(masks.hot_pixels[k].y_px, detect_masks.hot_pixels[k].y_px);
  }
  EXPECT_EQ(masks.frames_redetected, detect_masks.frames_redetected);
  ASSERT_EQ(from_images.size(), from_csv.size());
  int stars = 0, moved_without_map = 0;
  double max_csv_difference_px = 0, max_no_map_shift_px = 0;
  for (size_t i = 0; i < from_images.size(); ++i) {
    ASSERT_EQ(from_images[i].status, calibrate::FrameStatus::kOk) << from_images[i].reason;
    const auto& a = from_images[i].identification.stars;
    const auto& b = from_csv[i].identification.stars;
    ASSERT_EQ(a.size(), b.size()) << from_images[i].frame_id;
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].catalog_id, b[k].catalog_id);
      max_csv_difference_px = std::max(max_csv_difference_px, (a[k].measured_px - b[k].measured_px).norm());
      ++stars;
      for (const auto& c : without_map[i].identification.stars)
        if (c.catalog_id == a[k].catalog_id) {
          const double shift = (c.measured_px - a[k].measured_px).norm();
          max_no_map_shift_px = std::max(max_no_map_shift_px, shift);
          moved_without_map += shift > 1e-6;
        }
    }
  }
  std::printf("%zu hot pixels in the map (%d frames detected again); %d identified stars, images vs detect's CSVs "
              "max %.2e px; without the map %d stars move, max %.4f px\n",
              masks.hot_pixels.size(), masks.frames_redetected, stars, max_csv_difference_px, moved_without_map,
              max_no_map_shift_px);
  EXPECT_GT(stars, 8 * 50);
  EXPECT_LT(max_csv_difference_px, 1e-4);  // the CSV's printed digits
  EXPECT_GT(moved_without_map, 0);
}

}  // namespace
}  // namespace starcal::pipeline
