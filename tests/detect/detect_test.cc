// Detection behaviour: flags, rejection, unusable frames, options, and the real tetra3 frames.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "starcal/core/error.h"
#include "starcal/detect/background.h"
#include "starcal/detect/detect.h"
#include "starcal/image/image_io.h"
#include "star_field.h"

namespace starcal::detect {
namespace {

image::RenderOptions SmallCamera() {
  image::RenderOptions o;
  o.width_px = 256;
  o.height_px = 200;
  o.fwhm_px = 2.0;
  o.sky_e_per_px = 50;
  o.read_noise_e = 8;
  o.bias_adu = 100;
  o.full_well_e = 40000;
  return o;
}

DetectOptions Options() {
  DetectOptions d;
  d.fwhm_guess_px = 2.0;
  d.gain_e_per_adu = 1.0;
  d.min_stars_usable = 1;
  return d;
}

TEST(DetectOptions, Validation) {
  std::string error;
  EXPECT_TRUE(DetectOptions().IsValid(&error));
  DetectOptions bad;
  bad.threshold_sigma = 0;
  EXPECT_FALSE(bad.IsValid(&error));
  EXPECT_NE(error.find("threshold_sigma"), std::string::npos);
  EXPECT_THROW(DetectStars(image::Image(8, 8, image::PixelFormat::kUint16), bad, nullptr), OptionsError);
  EXPECT_THROW(DetectStars(image::Image(), DetectOptions(), nullptr), OptionsError);
  CentroidMethod method;
  EXPECT_TRUE(ParseCentroidMethod("windowed", &method));
  EXPECT_EQ(method, CentroidMethod::kWindowed);
  EXPECT_FALSE(ParseCentroidMethod("median", &method));
}

TEST(BackgroundMap, FollowsAGradientAndMeasuresNoise) {
  // Sky rising linearly along x from 50 to 100: the map must follow it. (A gradient across a
  // tile adds (slope * tile)^2 / 12 to the tile's variance: 0.9^2 here, small against 7^2.)
  image::Image frame(512, 256, image::PixelFormat::kFloat32);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 7.0);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 512; ++x) frame.set(x, y, 50.0 + 50.0 * x / 511.0 + noise(rng));
  const BackgroundMap map(frame, 32, 3.0, 1e30);
  for (double x : {100.0, 255.5, 400.0}) {
    EXPECT_NEAR(map.LevelAt(x, 128), 50.0 + 50.0 * x / 511.0, 0.5) << x;
    EXPECT_NEAR(map.NoiseAt(x, 128), 7.0, 0.35);
  }
  // CombinedRows reproduces Row() (level + 2 noise) on every row.
  CombinedRows rows(map, 1.0f, 2.0f);
  std::vector<float> direct(512);
  for (int y = 0; y < 256; y += 5) {
    const float* fast = rows.Row(y);
    map.Row(y, 1.0f, 2.0f, direct.data());
    for (int x = 0; x < 512; x += 37) ASSERT_NEAR(fast[x], direct[x], 1e-3) << x << "," << y;
  }
}

TEST(BackgroundMap, IntegerAndFloatPathsAgree) {
  // The same integer pixel values stored as uint16 (histogram statistics) and as float
  // (nth_element statistics) give the same maps; both match the true sky and noise. A few
  // bright "stars" and saturated pixels sit in the tiles.
  image::Image integer(400, 300, image::PixelFormat::kUint16), real(400, 300, image::PixelFormat::kFloat32);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 12.0);
  std::uniform_real_distribution<double> u(0, 1);
  for (int y = 0; y < 300; ++y)
    for (int x = 0; x < 400; ++x) {
      double v = std::round(1000.0 + noise(rng));
      if (u(rng) < 0.01) v = 30000;  // star pixels
      if (u(rng) < 0.002) v = 65535;  // saturated
      integer.set(x, y, v);
      real.set(x, y, v);
    }
  const BackgroundMap a(integer, 64, 3.0, 65535), b(real, 64, 3.0, 65535);
  for (double y : {10.0, 150.0, 290.0})
    for (double x : {10.0, 200.0, 390.0}) {
      EXPECT_NEAR(a.LevelAt(x, y), b.LevelAt(x, y), 1e-3);
      EXPECT_NEAR(a.NoiseAt(x, y), b.NoiseAt(x, y), 1e-3);
      EXPECT_NEAR(a.LevelAt(x, y), 1000.0, 2.0);  // clipped mean of ~400 samples: 0.6 ADU (1 sigma)
      EXPECT_NEAR(a.NoiseAt(x, y), 12.0, 0.8);
    }
  EXPECT_NEAR(a.saturated_fraction(), 0.002, 0.0015);
}

TEST(DetectStars, FlagsSaturatedEdgeAndClosePairs) {
  image::RenderOptions camera = SmallCamera();
  const std::vector<image::RenderStar> stars = {
      {60.3, 50.6, 4e5},   // saturated
      {1.2, 100.4, 2e4},   // at the left edge
      {150.2, 120.1, 2e4}, // close pair, 3.6 px apart
      {153.0, 122.4, 1.5e4},
      {200.7, 60.2, 2e4},  // isolated, clean
  };
  const image::Image frame = image::RenderStarImage(stars, camera);
  DetectSummary summary;
  const std::vector<Detection> found = DetectStars(frame, Options(), &summary);
  auto flags_at = [&](double x, double y) -> uint32_t {
    const int k = testing::Nearest(found, x, y, 1.0);
    EXPECT_GE(k, 0) << "no detection at " << x << "," << y;
    return k >= 0 ? found[k].flags : 0xFFFFFFFFu;
  };
  EXPECT_TRUE(flags_at(60.3, 50.6) & kFlagSaturated);
  EXPECT_TRUE(flags_at(1.2, 100.4) & kFlagEdge);
  EXPECT_TRUE(flags_at(150.2, 120.1) & kFlagBlended);
  EXPECT_TRUE(flags_at(153.0, 122.4) & kFlagBlended);
  EXPECT_EQ(flags_at(200.7, 60.2), kFlagNone);
  EXPECT_EQ(summary.stars, static_cast<int>(found.size()));
  EXPECT_EQ(found.size(), 5u);
  EXPECT_GE(summary.saturated, 1);
  // Sorted by decreasing flux; the clean star's flux, FWHM and SNR are right.
  for (size_t i = 1; i < found.size(); ++i) EXPECT_GE(found[i - 1].flux, found[i].flux);
  const Detection& clean = found[testing::Nearest(found, 200.7, 60.2, 1.0)];
  EXPECT_NEAR(clean.flux, 2e4, 4 * std::sqrt(2e4 + 114 * 30));
  EXPECT_NEAR(clean.fwhm_px, 2.0, 0.1);
  const testing::StarBound bound = testing::CramerRao(stars[4], camera);
  EXPECT_NEAR(clean.snr, bound.snr, 0.1 * bound.snr);
  EXPECT_NEAR(clean.sigma_px, 0.5 * (bound.sigma_x_px + bound.sigma_y_px), 0.1 * bound.sigma_x_px);
}

TEST(DetectStars, GainFromTheImageKeyword) {
  image::RenderOptions camera = SmallCamera();
  camera.gain_e_per_adu = 2.0;
  const std::vector<image::RenderStar> stars = {{100.3, 100.6, 2e5}};
  image::Image frame = image::RenderStarImage(stars, camera);  // writes GAIN = 2
  DetectOptions options = Options();
  options.gain_e_per_adu = 2.0;
  const std::vector<Detection> given = DetectStars(frame, options, nullptr);
  options.gain_e_per_adu = 0.0;
  const std::vector<Detection> from_keyword = DetectStars(frame, options, nullptr);
  frame.metadata().erase("GAIN");
  const std::vector<Detection> unknown = DetectStars(frame, options, nullptr);
  ASSERT_EQ(given.size(), 1u);
  ASSERT_EQ(from_keyword.size(), 1u);
  ASSERT_EQ(unknown.size(), 1u);
  EXPECT_DOUBLE_EQ(from_keyword[0].sigma_px, given[0].sigma_px);
  // Without the gain the star's own photon noise (1e5 ADU x 2 e/ADU here) is missing from
  // sigma_px: several times too small for a star this bright.
  EXPECT_LT(unknown[0].sigma_px, 0.5 * given[0].sigma_px);
  const testing::StarBound bound = testing::CramerRao(stars[0], camera);
  EXPECT_NEAR(given[0].sigma_px, 0.5 * (bound.sigma_x_px + bound.sigma_y_px), 0.1 * bound.sigma_x_px);
}

TEST(DetectStars, RejectsHotPixelsAndCosmicRays) {
  image::RenderOptions camera = SmallCamera();
  camera.hot_pixel_fraction = 0.002;  // ~100 hot pixels
  camera.hot_pixel_e_per_s = 5000;
  const std::vector<image::RenderStar> stars = {{80.4, 80.7, 2e4}, {180.1, 140.3, 1e4}};
  image::Image frame = image::RenderStarImage(stars, camera);
  frame.set(30, 170, 3000);  // a cosmic-ray hit
  frame.set(31, 170, 1500);  // two pixels long
  for (int k = 0; k < 7; ++k) frame.set(200 + k, 40 + k, 2500);  // a diagonal track
  for (int k = 0; k < 9; ++k) frame.set(40 + k, 30, 1800);       // a horizontal track
  DetectSummary summary;
  const std::vector<Detection> found = DetectStars(frame, Options(), &summary);
  EXPECT_EQ(found.size(), 2u);
  for (const auto& s : stars) EXPECT_GE(testing::Nearest(found, s.x_px, s.y_px, 0.5), 0);
  EXPECT_GE(summary.hot_pixels, 80);
}

TEST(DetectStars, EmptyCloudyAndSaturatedFramesAreReportedUnusable) {
  image::RenderOptions camera = SmallCamera();
  DetectOptions options = Options();
  options.min_stars_usable = 3;
  DetectSummary summary;
  // Empty (cloud): sky only, brighter and noisier.
  camera.sky_e_per_px = 3000;
  EXPECT_TRUE(DetectStars(image::RenderStarImage({}, camera), options, &summary).empty());
  EXPECT_FALSE(summary.usable);
  EXPECT_NE(summary.reason.find("empty"), std::string::npos) << summary.reason;
  EXPECT_NEAR(summary.noise_median_adu, std::sqrt(3000 + 64.0), 3.0);
  // All saturated (sky far above full well).
  camera.sky_e_per_px = 1e6;
  DetectStars(image::RenderStarImage({}, camera), options, &summary);
  EXPECT_FALSE(summary.usable);
  EXPECT_NE(summary.reason.find("saturated"), std::string::npos) << summary.reason;
  EXPECT_GT(summary.saturated_fraction, 0.99);
  // Constant frame (all zero): no crash, nothing found.
  EXPECT_TRUE(DetectStars(image::Image(64, 64, image::PixelFormat::kUint16), options, &summary).empty());
  EXPECT_FALSE(summary.usable);
  // Tiny frames.
  EXPECT_TRUE(DetectStars(image::Image(2, 2, image::PixelFormat::kUint8), options, &summary).empty());
}

TEST(DetectStars, MaxStarsKeepsTheBrightest) {
  image::RenderOptions camera = SmallCamera();
  const std::vector<image::RenderStar> stars = {{50, 50, 1e4}, {100, 100, 3e4}, {150, 50, 2e4}};
  DetectOptions options = Options();
  options.max_stars = 2;
  const std::vector<Detection> found = DetectStars(image::RenderStarImage(stars, camera), options, nullptr);
  ASSERT_EQ(found.size(), 2u);
  EXPECT_NEAR(found[0].x_px, 100, 0.2);
  EXPECT_NEAR(found[1].x_px, 150, 0.2);
}

const std::string kRealDir = std::string(STARCAL_SHARED_DIR) + "/data/real/tetra3";

// The 8 tetra3 frames: detections per frame (printed, recorded), and the 16-bit TIFF and the
// 8-bit JPEG copy of each frame must agree on the positions of the stars both find.
TEST(RealFrames, Tetra3DetectionsAndTiffJpegAgreement) {
  if (!std::filesystem::exists(kRealDir)) GTEST_SKIP() << "no " << kRealDir;
  DetectOptions options;
  options.fwhm_guess_px = 2.5;
  int frames = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kRealDir)) {
    if (entry.path().extension() != ".tiff") continue;
    DetectSummary summary, jpeg_summary;
    const std::vector<Detection> tiff = DetectStars(image::ReadImage(entry.path().string()), options, &summary);
    const auto jpeg_path = entry.path().parent_path() / "jpeg" / (entry.path().stem().string() + ".jpg");
    std::vector<Detection> jpeg;
    if (std::filesystem::exists(jpeg_path)) jpeg = DetectStars(image::ReadImage(jpeg_path.string()), options, &jpeg_summary);
    // No GAIN keyword: the gain is estimated from the stars (detect/gain_estimate.h).
    std::printf("%s: gain %s %.3f +- %.3f e/ADU; stars' residuals %.4f +- %.4f (%d stars, noise scale %.3f, PSF "
                "model error %.2e), background tiles %.3f +- %.3f%s%s; JPEG %s %.3f +- %.3f\n",
                entry.path().filename().c_str(), GainSourceName(summary.gain_source), summary.gain_e_per_adu,
                summary.gain_sigma_e_per_adu, summary.gain_stars_e_per_adu, summary.gain_stars_sigma_e_per_adu,
                summary.gain_stars, summary.gain_noise_scale, summary.gain_psf_model_error, summary.gain_background_e_per_adu,
                summary.gain_background_sigma_e_per_adu,
                summary.gain_reason.empty() ? "" : "; ", summary.gain_reason.c_str(),
                GainSourceName(jpeg_summary.gain_source), jpeg_summary.gain_e_per_adu, jpeg_summary.gain_sigma_e_per_adu);
    EXPECT_NE(summary.gain_source, GainSource::kKeyword);
    int common = 0;
    double sum2 = 0;
    for (const auto& d : tiff) {
      if (d.flags != kFlagNone || d.snr < 30) continue;
      const int k = testing::Nearest(jpeg, d.x_px, d.y_px, 1.0);
      if (k < 0 || jpeg[k].flags != kFlagNone) continue;
      ++common;
      sum2 += std::pow(jpeg[k].x_px - d.x_px, 2) + std::pow(jpeg[k].y_px - d.y_px, 2);
    }
    const double rms = common > 0 ? std::sqrt(sum2 / (2 * common)) : 0.0;
    std::printf("%s: %d stars (tiff; %d saturated, %d blended, %d hot pixels rejected; noise %.1f ADU), %zu (jpeg), "
                "%d clean SNR>=30 in both, TIFF-JPEG RMS %.3f px/axis\n",
                entry.path().filename().c_str(), summary.stars, summary.saturated, summary.blended, summary.hot_pixels,
                summary.noise_median_adu, jpeg.size(), common, rms);
    RecordProperty(entry.path().stem().string(), summary.stars);
    EXPECT_TRUE(summary.usable) << summary.reason;
    EXPECT_GE(summary.stars, 20);
    if (!jpeg.empty()) {
      EXPECT_GE(common, 1);
      EXPECT_LT(rms, 0.15);  // JPEG is 8-bit and lossy: agreement to ~0.1 px is what it allows
    }
    ++frames;
  }
  EXPECT_EQ(frames, 8);
}

}  // namespace
}  // namespace starcal::detect
