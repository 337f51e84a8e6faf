// Hostile skies (issue 8): the same simulated series (same star noise) with and without hot
// pixels, trails, planets, the Moon, clouds, defocus, 10% false stars and 5% wrong
// identifications injected after identification; the robust calibration's mapping error
// against the simulation truth must stay within 10% of the clean series'.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>

#include "starcal/calibrate/accuracy.h"
#include "starcal/calibrate/joint_calibration.h"
#include "starcal/catalog/catalog.h"
#include "starcal/pipeline/identify_frames.h"
#include "starcal/series/manifest.h"
#include "starcal/sim/hostile_sky.h"
#include "starcal/sim/simulator.h"

namespace starcal {
namespace {

namespace fs = std::filesystem;

bool CatalogueInstalled() {
  return fs::exists(std::string(STARCAL_DEFAULT_STELLARIUM_DIR) + "/stars_0_0v0_8.cat");
}

const catalog::Catalog& DefaultCatalogue() {
  static const catalog::Catalog catalogue = catalog::Catalog::Load(catalog::CatalogOptions());
  return catalogue;
}

// tetra3-like camera (1024 x 768, 6.9 um, f = 35 mm), 24 frames of a rotation series.
sim::SimulationOptions SmallSeries() {
  sim::SimulationOptions o = sim::SimulationOptions::Tetra3();
  o.frames = 24;
  o.rotation_step_deg = 15.0;
  o.stars_per_frame = 80;
  o.centroid_sigma_um = 0.5;
  o.seed = 21;
  return o;
}

struct Outcome {
  double mapping_rms_um = 0;
  int frames_used = 0, stars_used = 0, stars_rejected = 0, wrong_injected = 0;
};

// Makes one wrong identification out of `fraction` of each frame's identified stars: the
// detection keeps its position and gets the catalogue star of another identified star.
int InjectWrongIdentifications(double fraction, uint64_t seed, std::vector<calibrate::CalibrationFrame>* frames) {
  std::mt19937_64 rng(seed);
  int injected = 0;
  for (auto& f : *frames) {
    const int n = static_cast<int>(f.stars.size());
    const int wrong = static_cast<int>(std::round(fraction * n));
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    for (int k = 0; k < wrong && 2 * k + 1 < n; ++k) {
      auto& victim = f.stars[order[2 * k]];
      const auto& other = f.stars[order[2 * k + 1]];
      victim.catalog_id = other.catalog_id;
      victim.catalog_index = other.catalog_index;
      victim.direction_icrs = other.direction_icrs;
      victim.v_mag = other.v_mag;
      ++injected;
    }
  }
  return injected;
}

Outcome SimulateIdentifyCalibrate(const sim::SimulationOptions& o, double wrong_fraction, const std::string& name) {
  const std::string dir =
      (fs::temp_directory_path() / ("starcal_hostile_" + std::to_string(getpid()) + "_" + name)).string();
  sim::SimulateSeries(o, DefaultCatalogue(), catalog::CatalogOptions(), dir);
  const series::Manifest m = series::ReadManifest(dir + "/manifest.json");
  const sim::Truth truth = sim::ReadTruth(dir + "/truth.json");
  pipeline::IdentifyOptions io;
  io.num_threads = 2;
  const auto reports = pipeline::IdentifyFrames(m, DefaultCatalogue(), io);
  std::vector<int> frame_of_report;
  auto frames = pipeline::CalibrationFrames(reports, &frame_of_report);
  Outcome out;
  out.wrong_injected = InjectWrongIdentifications(wrong_fraction, o.seed + 100, &frames);
  double f0 = 0;
  for (const auto& r : reports)
    if (r.status == calibrate::FrameStatus::kOk) f0 += r.identification.focal_length_mm;
  f0 /= std::max<size_t>(1, frames.size());
  const camera::SensorGeometry sensor{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um};
  calibrate::JointOptions jo;  // defaults: Huber loss, 5-sigma outlier rejection, 3 rounds
  const calibrate::CalibrationResult result = calibrate::CalibrateJoint(frames, sensor, f0, jo);
  std::vector<Eigen::Quaterniond> true_attitudes;
  double f_sum = 0;
  for (const auto& f : frames) {
    const auto it = std::find(truth.frame_ids.begin(), truth.frame_ids.end(), f.frame_id);
    true_attitudes.push_back(truth.cam_from_icrs[it - truth.frame_ids.begin()]);
    f_sum += truth.focal_length_mm[it - truth.frame_ids.begin()];
  }
  camera::CameraModel true_camera = truth.camera;
  true_camera.focal_length_mm = f_sum / frames.size();
  const auto cmp = calibrate::CompareWithTruth(result, true_camera, true_attitudes, jo.distortion_degree);
  out.mapping_rms_um = cmp.mapping_rms_um;
  for (const auto& f : result.frames) out.frames_used += f.used ? 1 : 0;
  out.stars_used = result.fit.observations;
  out.stars_rejected = result.fit.rejected;
  std::error_code ec;
  fs::remove_all(dir, ec);
  return out;
}

void Print(const char* name, const Outcome& o, double clean_um) {
  std::printf("%-28s mapping error RMS %.4f um (%.1f%% of clean), %d frames, %d stars used, %d rejected, %d wrong ids\n",
              name, o.mapping_rms_um, 100.0 * o.mapping_rms_um / clean_um, o.frames_used, o.stars_used,
              o.stars_rejected, o.wrong_injected);
}

class HostileSky : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!CatalogueInstalled()) GTEST_SKIP() << "Stellarium star files absent";
  }
  static double Clean() {
    static const Outcome clean = SimulateIdentifyCalibrate(SmallSeries(), 0.0, "clean");
    static bool printed = false;
    if (!printed) Print("clean", clean, clean.mapping_rms_um);
    printed = true;
    return clean.mapping_rms_um;
  }
};

TEST_F(HostileSky, HostileSourcesAndWrongIdentificationsStayWithin10PercentOfClean) {
  const double clean_um = Clean();
  ASSERT_GT(clean_um, 0.0);
  sim::SimulationOptions o = SmallSeries();
  o.hostile.enabled = true;
  o.hostile.hot_pixels = 25;
  o.hostile.trails_per_frame = 2;
  o.hostile.trail_points = 8;
  o.hostile.planets_per_frame = 2;
  o.hostile.moon = true;
  o.hostile.false_star_fraction = 0.10;
  const Outcome hostile = SimulateIdentifyCalibrate(o, 0.05, "sources");
  Print("hot px+trails+planets+moon+10% false+5% wrong", hostile, clean_um);
  EXPECT_EQ(hostile.frames_used, 24);
  EXPECT_GT(hostile.wrong_injected, 24 * 2);
  // The wrong identifications must be rejected, not absorbed.
  EXPECT_GE(hostile.stars_rejected, hostile.wrong_injected * 9 / 10);
  EXPECT_LE(hostile.mapping_rms_um, 1.10 * clean_um);
}

TEST_F(HostileSky, CloudsOverHalfTheFrameStayWithin10PercentOfClean) {
  const double clean_um = Clean();
  sim::SimulationOptions o = SmallSeries();
  o.hostile.enabled = true;
  o.hostile.cloud_frame_fraction = 0.25;
  const Outcome clouded = SimulateIdentifyCalibrate(o, 0.0, "clouds");
  Print("clouds (25% of frames)", clouded, clean_um);
  EXPECT_EQ(clouded.frames_used, 24);
  EXPECT_LE(clouded.mapping_rms_um, 1.10 * clean_um);
}

TEST_F(HostileSky, DefocusScalesTheErrorLikeTheNoiseOnly) {
  // Defocus x2 doubles every centroid sigma: a noise-limited calibration's error doubles too.
  // Robustness means no more than that: within 10% of twice the clean error.
  const double clean_um = Clean();
  sim::SimulationOptions o = SmallSeries();
  o.hostile.enabled = true;
  o.hostile.defocus_factor = 2.0;
  const Outcome defocused = SimulateIdentifyCalibrate(o, 0.0, "defocus");
  Print("defocus x2", defocused, clean_um);
  EXPECT_EQ(defocused.frames_used, 24);
  EXPECT_LE(defocused.mapping_rms_um, 1.10 * 2.0 * clean_um);
  EXPECT_GE(defocused.mapping_rms_um, 1.0 * clean_um);  // the noise did grow
}

TEST(HostileSkyOptions, ValidatesAndRecordsWhatItAdded) {
  sim::HostileSkyOptions o;
  o.enabled = true;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.defocus_factor = 0.5;
  EXPECT_FALSE(o.IsValid(&why));
  o.defocus_factor = 1.0;
  o.hot_pixels = 5;
  o.trails_per_frame = 1;
  o.trail_points = 6;
  o.trail_length_px = 50;
  o.planets_per_frame = 2;
  o.moon = true;
  o.false_star_fraction = 0.1;
  std::vector<detect::Detection> stars(40);
  for (int i = 0; i < 40; ++i) {
    stars[i].x_px = 100 + 10 * i;
    stars[i].y_px = 300;
    stars[i].flux = 1e4;
    stars[i].sigma_px = 0.05;
  }
  std::vector<detect::Detection> a = stars, b = stars;
  const auto summary = sim::ApplyHostileSky(o, 3, 1024, 768, 1e5, &a);
  sim::ApplyHostileSky(o, 3, 1024, 768, 1e5, &b);
  EXPECT_EQ(summary.at("false_stars").get<int>(), 4);
  EXPECT_EQ(a.size(), 40u + 5 + summary.at("trail_points").get<int>() + 2 + 1 + 4);
  EXPECT_GE(summary.at("trail_points").get<int>(), 2);
  ASSERT_EQ(a.size(), b.size());  // deterministic for a seed and frame
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].x_px, b[i].x_px);
  // Hot pixels: the same places in another frame; clouds remove one half entirely.
  o.cloud_frame_fraction = 1.0;
  std::vector<detect::Detection> c = stars;
  const auto clouded = sim::ApplyHostileSky(o, 4, 1024, 768, 1e5, &c);
  const std::string half = clouded.at("clouded_half").get<std::string>();
  ASSERT_FALSE(half.empty());
  for (const auto& d : c) {
    const bool kept = half == "left" ? d.x_px >= 0.5 * 1023 : half == "right" ? d.x_px < 0.5 * 1023
                    : half == "top"    ? d.y_px >= 0.5 * 767  : d.y_px < 0.5 * 767;
    EXPECT_TRUE(kept) << half << " " << d.x_px << " " << d.y_px;
  }
  EXPECT_GT(clouded.at("clouded_out").get<int>(), 0);
  // Defocus: sigma and FWHM scale, positions move by about sqrt(f^2 - 1) sigma.
  sim::HostileSkyOptions d;
  d.enabled = true;
  d.defocus_factor = 3.0;
  std::vector<detect::Detection> e = stars;
  for (auto& s : e) s.fwhm_px = 2.0;
  sim::ApplyHostileSky(d, 0, 1024, 768, 1e5, &e);
  ASSERT_EQ(e.size(), 40u);
  double sum_sq = 0;
  for (const auto& s : e) {
    EXPECT_DOUBLE_EQ(s.sigma_px, 0.15);
    EXPECT_DOUBLE_EQ(s.fwhm_px, 6.0);
    sum_sq += (s.y_px - 300) * (s.y_px - 300);
  }
  const double rms = std::sqrt(sum_sq / 40);
  EXPECT_NEAR(rms, std::sqrt(8.0) * 0.05, 0.05);  // 40 samples: ~11% scatter of the RMS
}

}  // namespace
}  // namespace starcal
