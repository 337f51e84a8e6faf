// Fixed-pattern removal for a series (issue 21): a rendered 8-frame series whose sky moves, with
// a fixed pattern added to every frame (column offsets + a gradient + per-pixel DSNU, each a
// few background sigmas) to frames rendered without it, so the clean and the patterned frame
// share their noise. pipeline::DetectSeries with camera.dark_frame (the pattern itself) or with
// the series median frame must give <= 1 % false detections and centroids as on the clean
// frames; without removal the same frames are visibly worse.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"
#include "starcal/image/image_io.h"
#include "starcal/pipeline/detect_frames.h"
#include "starcal/image/fixed_pattern.h"
#include "starcal/image/render.h"
#include "starcal/pipeline/series_detection.h"
#include "../detect/star_field.h"

namespace starcal::pipeline {
namespace {

constexpr int kFrames = 8;
constexpr int kWidth = 1024, kHeight = 768;

// What one way of detecting the series gave, against the truth and the clean frames.
struct Score {
  int detections = 0, false_detections = 0;  // false: no true star within 1.5 px
  int bright = 0, bright_found = 0;          // true stars of bound SNR >= 10 (isolated, inside)
  int compared = 0;                          // isolated SNR >= 50 stars found here and on the clean frame
  double sum2_truth = 0, sum2_clean = 0, max_clean = 0;
  double false_fraction() const { return detections ? double(false_detections) / detections : 0.0; }
  double completeness() const { return bright ? double(bright_found) / bright : 0.0; }
  double rms_truth() const { return compared ? std::sqrt(sum2_truth / (2.0 * compared)) : 0.0; }  // per axis
  double rms_clean() const { return compared ? std::sqrt(sum2_clean / (2.0 * compared)) : 0.0; }
};

class FixedPatternSeries : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto started = std::chrono::steady_clock::now();
    std::mt19937 rng(21);
    const image::RenderOptions base = detect::testing::NoisyCamera(kWidth, kHeight, 2.0, 0);
    const double noise_adu = std::sqrt(base.read_noise_e * base.read_noise_e + base.sky_e_per_px);  // gain 1
    // The pattern (ADU): a gradient of 4 sigma across the frame, column offsets and per-pixel
    // DSNU of 2 sigma each (1 sigma = the background noise, 10.7 ADU).
    pattern_ = image::Image(kWidth, kHeight, image::PixelFormat::kFloat32);
    std::normal_distribution<double> unit(0.0, 1.0);
    std::vector<double> column(kWidth);
    for (double& c : column) c = 2.0 * noise_adu * unit(rng);
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x)
        pattern_.f32_row(y)[x] = static_cast<float>(std::round(
            4.0 * noise_adu * (x + 0.5 * y) / (kWidth + 0.5 * kHeight) + column[x] + 2.0 * noise_adu * unit(rng)));
    // The sky: stars of 300 .. 1e5 e (bound SNR ~5-300) on a plane moving (53.7, 31.3) px per frame.
    const double step_x = 53.7, step_y = 31.3;
    const double plane_w = kWidth + step_x * kFrames, plane_h = kHeight + step_y * kFrames;
    std::uniform_real_distribution<double> ux(0, plane_w), uy(0, plane_h), log_flux(std::log(300.0), std::log(1e5));
    std::vector<image::RenderStar> sky(static_cast<size_t>(500.0 * plane_w * plane_h / (double(kWidth) * kHeight)));
    for (auto& s : sky) s = {ux(rng), uy(rng), std::exp(log_flux(rng))};
    for (int f = 0; f < kFrames; ++f) {
      std::vector<image::RenderStar> stars;
      for (const auto& s : sky) {
        const double x = s.x_px - step_x * f, y = s.y_px - step_y * f;
        if (x > -5 && y > -5 && x < kWidth + 5 && y < kHeight + 5) stars.push_back({x, y, s.flux_e});
      }
      truth_.push_back(stars);
      image::RenderOptions camera = base;
      camera.seed = 300 + f;
      clean_.push_back(image::RenderStarImage(stars, camera));
      image::Image patterned = clean_.back();
      for (int y = 0; y < kHeight; ++y)
        for (int x = 0; x < kWidth; ++x) patterned.set(x, y, patterned.at(x, y) + pattern_.at(x, y));
      patterned_.push_back(std::move(patterned));
    }
    setup_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }

  // A manifest of the frames in memory (`images`), with `dark` as camera.dark_frame (may be null).
  static series::Manifest Manifest(const std::vector<image::Image>& images, std::shared_ptr<const image::Image> dark) {
    series::Manifest m;
    m.path = "fixed_pattern.json";
    m.camera.width_px = kWidth;
    m.camera.height_px = kHeight;
    m.camera.pixel_pitch_um = 6.4;
    m.camera.dark_frame = std::move(dark);
    if (m.camera.dark_frame) m.camera.dark_frame_path = "/data/dark.fits";
    for (int f = 0; f < static_cast<int>(images.size()); ++f) {
      series::FrameSpec spec;
      spec.id = "f" + std::to_string(f);
      spec.image = std::make_shared<const image::Image>(images[f]);
      m.frames.push_back(spec);
    }
    return m;
  }

  static DetectFramesOptions Options(FixedPatternMode mode) {
    DetectFramesOptions o;
    o.detect.fwhm_guess_px = 2.0;
    o.num_threads = 2;
    o.hot_pixel_map = false;
    o.fixed_pattern.mode = mode;
    return o;
  }

  // The bound SNR of every true star (tests/detect/star_field.h), computed once when first needed.
  static void ComputeBounds() {
    if (!bound_snr_.empty()) return;
    const image::RenderOptions base = detect::testing::NoisyCamera(kWidth, kHeight, 2.0, 0);
    bound_snr_.resize(kFrames);
    for (int f = 0; f < kFrames; ++f)
      for (const auto& s : truth_[f]) bound_snr_[f].push_back(detect::testing::CramerRao(s, base).snr);
  }

  static Score Evaluate(const SeriesDetection& got, const SeriesDetection& clean) {
    ComputeBounds();
    Score s;
    for (int f = 0; f < kFrames; ++f) {
      const std::vector<detect::Detection>& d = got.frames[f].stars;
      const std::vector<detect::Detection>& ref = clean.frames[f].stars;
      const std::vector<image::RenderStar>& t = truth_[f];
      for (const auto& det : d) {
        ++s.detections;
        bool near = false;
        for (const auto& star : t) near = near || std::hypot(star.x_px - det.x_px, star.y_px - det.y_px) < 1.5;
        s.false_detections += !near;
      }
      for (size_t i = 0; i < t.size(); ++i) {
        if (t[i].x_px < 8 || t[i].y_px < 8 || t[i].x_px > kWidth - 9 || t[i].y_px > kHeight - 9) continue;
        bool isolated = true;
        for (size_t j = 0; j < t.size() && isolated; ++j)
          if (j != i && std::hypot(t[j].x_px - t[i].x_px, t[j].y_px - t[i].y_px) < 10) isolated = false;
        if (!isolated || bound_snr_[f][i] < 10) continue;
        ++s.bright;
        const int k = detect::testing::Nearest(d, t[i].x_px, t[i].y_px, 1.0);
        s.bright_found += k >= 0;
        const int c = detect::testing::Nearest(ref, t[i].x_px, t[i].y_px, 1.0);
        if (k < 0 || c < 0 || bound_snr_[f][i] < 50) continue;
        ++s.compared;
        s.sum2_truth += std::pow(d[k].x_px - t[i].x_px, 2) + std::pow(d[k].y_px - t[i].y_px, 2);
        const double shift = std::hypot(d[k].x_px - ref[c].x_px, d[k].y_px - ref[c].y_px);
        s.sum2_clean += shift * shift;
        s.max_clean = std::max(s.max_clean, shift);
      }
    }
    return s;
  }

  static void Print(const char* what, const Score& s) {
    std::printf("%-34s detections %5d, false %4d (%.2f %%), completeness SNR >= 10 %.4f (%d), SNR >= 50: %d stars, "
                "error vs truth RMS %.4f px/axis, shift from the clean frame RMS %.4f px/axis max %.4f px\n",
                what, s.detections, s.false_detections, 100.0 * s.false_fraction(), s.completeness(), s.bright,
                s.compared, s.rms_truth(), s.rms_clean(), s.max_clean);
  }

  static inline image::Image pattern_;
  static inline std::vector<std::vector<image::RenderStar>> truth_;
  static inline std::vector<std::vector<double>> bound_snr_;
  static inline std::vector<image::Image> clean_, patterned_;
  static inline double setup_seconds_ = 0;
};

TEST_F(FixedPatternSeries, DarkFrameAndSeriesMedianRemoveThePattern) {
  const SeriesDetection clean = DetectSeries(Manifest(clean_, nullptr), Options(FixedPatternMode::kNone));
  const SeriesDetection raw = DetectSeries(Manifest(patterned_, nullptr), Options(FixedPatternMode::kNone));
  // The dark frame: bias + the pattern + the noise of a mean of 16 dark exposures (1/4 of the
  // frames' background noise, 10.7 ADU).
  image::Image dark(kWidth, kHeight, image::PixelFormat::kFloat32);
  std::mt19937 rng(5);
  std::normal_distribution<double> dark_noise(0.0, 10.7 / 4);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x)
      dark.f32_row(y)[x] = static_cast<float>(100.0 + pattern_.f32_row(y)[x] + dark_noise(rng));
  const auto dark_ptr = std::make_shared<const image::Image>(dark);
  const SeriesDetection with_dark = DetectSeries(Manifest(patterned_, dark_ptr), Options(FixedPatternMode::kNone));
  const auto median_started = std::chrono::steady_clock::now();
  const SeriesDetection with_median = DetectSeries(Manifest(patterned_, nullptr), Options(FixedPatternMode::kMedian));
  const double median_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - median_started).count();
  const Score c = Evaluate(clean, clean), r = Evaluate(raw, clean), d = Evaluate(with_dark, clean),
              md = Evaluate(with_median, clean);
  std::printf("%d frames of %d x %d px, ~%zu stars each; render %.1f s; median mode DetectSeries %.2f s\n", kFrames,
              kWidth, kHeight, truth_[0].size(), setup_seconds_, median_s);
  Print("clean frames (no pattern)", c);
  Print("pattern, nothing removed", r);
  Print("pattern, dark frame subtracted", d);
  Print("pattern, series median subtracted", md);
  const FixedPatternInfo& info = with_median.masks.fixed_pattern;
  const double level = image::SpatialMedian(pattern_);
  double sum2 = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) sum2 += std::pow(pattern_.at(x, y) - level, 2);
  std::printf("median: %zu frames, level %.2f ADU, pattern RMS %.2f ADU (truth %.2f about its median), %d band(s), "
              "stack %lld bytes; '%s'\n",
              info.median_frame_ids.size(), info.median_level_adu, info.pattern_rms_adu,
              std::sqrt(sum2 / (double(kWidth) * kHeight)), info.median_bands, info.median_stack_bytes,
              info.description.c_str());
  EXPECT_TRUE(info.median);
  EXPECT_EQ(info.median_frame_ids.size(), static_cast<size_t>(kFrames));
  EXPECT_EQ(with_dark.masks.fixed_pattern.description, "dark frame dark.fits");
  for (const Score* s : {&d, &md}) {
    EXPECT_LE(s->false_fraction(), 0.01);
    EXPECT_GE(s->completeness(), c.completeness() - 0.02);
    EXPECT_LE(s->rms_truth(), 1.1 * c.rms_truth());
    EXPECT_GT(s->compared, 500);
  }
  EXPECT_LE(d.max_clean, 0.05);
  EXPECT_LE(md.max_clean, 0.05);
  // Without removal: visibly worse.
  EXPECT_LT(r.completeness(), c.completeness() - 0.05);
  EXPECT_GT(r.rms_truth(), 1.3 * c.rms_truth());
}

TEST_F(FixedPatternSeries, BandsGiveTheSameMedianAndFewFramesAreRefused) {
  const series::Manifest m = Manifest(patterned_, nullptr);
  FixedPatternOptions one;
  one.mode = FixedPatternMode::kMedian;
  FixedPatternOptions banded = one;
  banded.median_memory_bytes = 1 << 20;  // 1 MiB: 64 rows of 8 frames per band
  const SeriesPattern a = BuildSeriesPattern(m, one), b = BuildSeriesPattern(m, banded);
  EXPECT_EQ(a.info.median_bands, 1);
  EXPECT_EQ(b.info.median_bands, 12);
  EXPECT_LE(b.info.median_stack_bytes, 1 << 20);
  double max_difference = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) max_difference = std::max(max_difference, std::fabs(a.pattern->at(x, y) - b.pattern->at(x, y)));
  EXPECT_EQ(max_difference, 0.0);
  // The estimate against the truth: the pattern less its median, to the noise of a median of 8.
  const double level = image::SpatialMedian(pattern_);
  double sum2 = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) sum2 += std::pow(a.pattern->at(x, y) - (pattern_.at(x, y) - level), 2);
  const double rms = std::sqrt(sum2 / (double(kWidth) * kHeight));
  std::printf("median pattern vs truth: RMS %.2f ADU (background noise 10.7 ADU; 1.25 x 10.7 / sqrt(8) = 4.7)\n", rms);
  EXPECT_LT(rms, 6.0);
  // Fewer than 5 image frames: refused, naming the manifest.
  const series::Manifest few = Manifest(std::vector<image::Image>(patterned_.begin(), patterned_.begin() + 4), nullptr);
  try {
    BuildSeriesPattern(few, one);
    FAIL() << "4 frames accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs at least 5 image frames, the series has 4"), std::string::npos) << e.what();
  }
}

// Through the manifest: camera.dark_frame read from a FITS beside it, the frames from FITS;
// detect.json records the channel and what was subtracted.
TEST_F(FixedPatternSeries, ManifestDarkFrameAndDetectJson) {
  const std::string dir = ::testing::TempDir() + "/fixed_pattern_manifest";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  image::Image dark(kWidth, kHeight, image::PixelFormat::kUint16);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) dark.set(x, y, 100.0 + pattern_.at(x, y));
  image::WriteFits16(dir + "/dark.fits", dark);
  nlohmann::json m = {{"camera", {{"width_px", kWidth}, {"height_px", kHeight}, {"pixel_pitch_um", 6.4},
                                  {"dark_frame", "dark.fits"}, {"channel", "green"}}},
                      {"frames", nlohmann::json::array()}};
  for (int f = 0; f < 5; ++f) {
    image::WriteFits16(dir + "/f" + std::to_string(f) + ".fits", patterned_[f]);
    m["frames"].push_back({{"id", "f" + std::to_string(f)}, {"time_utc", "2020-01-01T00:00:00Z"},
                           {"image", "f" + std::to_string(f) + ".fits"}});
  }
  WriteFileAtomic(dir + "/m.json", m.dump());
  const series::Manifest read = series::ReadManifest(dir + "/m.json");
  SeriesMasks masks;
  const std::vector<FrameDetection> frames = DetectFrames(read, Options(FixedPatternMode::kMedian), dir + "/out", nullptr, &masks);
  const nlohmann::json summary = DetectionSummaryJson(frames, &masks);
  EXPECT_EQ(summary["channel"], "green");
  const nlohmann::json& p = summary["fixed_pattern"];
  EXPECT_EQ(p["dark_frame"], std::filesystem::path(dir + "/dark.fits").lexically_normal().string());
  EXPECT_EQ(p["series_median"], true);
  EXPECT_EQ(p["median_frames"].size(), 5u);
  EXPECT_EQ(p["subtracted"].get<std::string>().rfind("dark frame dark.fits + series median of 5 frames", 0), 0u);
  // The median of the dark-subtracted frames: the sky level (~50 ADU), the residual pattern
  // only the dark's rounding and the noise of a median of 5.
  EXPECT_NEAR(p["median_level_adu"].get<double>(), 50.0, 3.0);
  EXPECT_LT(p["median_pattern_rms_adu"].get<double>(), 8.0);
  EXPECT_EQ(summary["frames_ok"], 5);
  EXPECT_EQ(summary["frames"][0]["channels"], "");  // grey FITS
  std::printf("detect.json fixed_pattern: %s\n", p.dump().c_str());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace starcal::pipeline
