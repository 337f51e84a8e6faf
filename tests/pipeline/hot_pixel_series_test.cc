// The series hot-pixel map (issue 17) on a rendered 24-frame series whose sky moves: static hot
// pixels at the renderer's map (hot_pixel_fraction / hot_pixel_seed, 500 per 20 Mpx), each with
// its own brightness, added to frames rendered without them (so the clean and the hit frame
// share their noise). pipeline::DetectFrames must find >= 99 % of them with < 0.1 % false (map
// pixels that are not hot, relative to the number of hot pixels), and with the map applied no
// isolated SNR >= 50 star may move by more than 0.05 px from its clean-frame centroid.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <set>

#include "starcal/core/atomic_file.h"
#include "starcal/detect/detect.h"
#include "starcal/image/image_io.h"
#include "starcal/image/render.h"
#include "starcal/pipeline/detect_frames.h"
#include "starcal/series/detections_csv.h"
#include "../detect/star_field.h"

namespace starcal::pipeline {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 24;
constexpr double kHotFraction = 500.0 / 20e6;  // 500 per 20 Mpx

image::RenderOptions SeriesCamera(uint64_t seed) { return detect::testing::NoisyCamera(2048, 1536, 2.0, seed); }

struct Shift {
  double max_px = 0, sum2 = 0;
  int stars = 0;
  void Add(double s) {
    max_px = std::max(max_px, s);
    sum2 += s * s;
    ++stars;
  }
  double rms() const { return stars ? std::sqrt(sum2 / stars) : 0.0; }
};

TEST(HotPixelMap, RecoversStaticHotPixelsOfAMovingSkySeries) {
  const auto started = std::chrono::steady_clock::now();
  const std::string dir = ::testing::TempDir() + "/hot_pixel_series";
  fs::remove_all(dir);
  fs::create_directories(dir + "/frames");
  const image::RenderOptions base = SeriesCamera(0);
  const int width = base.width_px, height = base.height_px;
  // The truth: the renderer's hot-pixel map, each pixel with its own excess (300 .. 20000 e,
  // 27 .. 1800 x the background noise), the same in every frame.
  image::RenderOptions map_only = base;
  map_only.sky_e_per_px = 0;
  map_only.hot_pixel_fraction = kHotFraction;
  map_only.hot_pixel_e_per_s = 1.0;
  const image::Image expected = image::RenderExpectedElectrons({}, map_only);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> log_amplitude(std::log(300.0), std::log(20000.0));
  std::vector<std::pair<int, int>> hot;
  std::vector<double> amplitude_e;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (expected.at(x, y) > 0) {
        hot.emplace_back(x, y);
        amplitude_e.push_back(std::exp(log_amplitude(rng)));
      }
  ASSERT_GT(hot.size(), 60u);
  // The sky: stars (1000 per frame, 1e3 .. 1e5 e: SNR ~20-300) on a plane that moves by
  // (53.7, 31.3) px per frame.
  const double step_x = 53.7, step_y = 31.3;
  const double plane_w = width + step_x * kFrames, plane_h = height + step_y * kFrames;
  std::uniform_real_distribution<double> ux(0, plane_w), uy(0, plane_h), log_flux(std::log(1e3), std::log(1e5));
  std::vector<image::RenderStar> sky(static_cast<size_t>(1000.0 * plane_w * plane_h / (double(width) * height)));
  for (auto& s : sky) s = {ux(rng), uy(rng), std::exp(log_flux(rng))};
  series::Manifest m;
  m.path = dir + "/manifest.json";
  m.folder = dir;
  m.camera.width_px = width;
  m.camera.height_px = height;
  m.camera.pixel_pitch_um = 6.4;
  std::vector<std::vector<image::RenderStar>> truth(kFrames);
  std::vector<std::vector<detect::Detection>> clean_found(kFrames), hit_found(kFrames);
  detect::DetectOptions options;
  options.fwhm_guess_px = 2.0;
  for (int f = 0; f < kFrames; ++f) {
    for (const auto& s : sky) {
      const double x = s.x_px - step_x * f, y = s.y_px - step_y * f;
      if (x > -5 && y > -5 && x < width + 5 && y < height + 5) truth[f].push_back({x, y, s.flux_e});
    }
    const image::Image clean = image::RenderStarImage(truth[f], SeriesCamera(100 + f));
    image::Image frame = clean;
    for (size_t k = 0; k < hot.size(); ++k) {
      const auto [x, y] = hot[k];
      frame.set(x, y, frame.at(x, y) + amplitude_e[k] / base.gain_e_per_adu);
    }
    clean_found[f] = detect::DetectStars(clean, options, nullptr);
    hit_found[f] = detect::DetectStars(frame, options, nullptr);  // per frame only, no map
    series::FrameSpec spec;
    spec.id = "f" + std::to_string(f);
    spec.image_path = dir + "/frames/" + spec.id + ".fits";
    image::WriteFits16(spec.image_path, frame);
    m.frames.push_back(spec);
  }
  const double render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  DetectFramesOptions o;
  o.detect = options;
  o.num_threads = 2;
  SeriesMasks masks;
  const auto detect_started = std::chrono::steady_clock::now();
  const std::vector<FrameDetection> frames = DetectFrames(m, o, dir + "/out", nullptr, &masks);
  const double detect_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - detect_started).count();
  DetectFramesOptions no_map = o;  // the cost of the map: the same frames detected once
  no_map.hot_pixel_map = false;
  const auto once_started = std::chrono::steady_clock::now();
  DetectFrames(m, no_map, dir + "/out_no_map", nullptr);
  const double once_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - once_started).count();
  // The map against the truth.
  std::set<std::pair<int, int>> truth_set(hot.begin(), hot.end()), found_set;
  for (const auto& h : masks.hot_pixels) found_set.insert({h.x_px, h.y_px});
  int recovered = 0, false_pixels = 0;
  for (const auto& p : truth_set) recovered += found_set.count(p) > 0;
  for (const auto& p : found_set) false_pixels += truth_set.count(p) == 0;
  std::vector<std::pair<int, int>> missed;
  for (const auto& p : truth_set)
    if (!found_set.count(p)) missed.push_back(p);
  // Isolated stars (no other true star within 12 px, 8 px from the border) of clean-frame SNR >= 50.
  Shift with_map, without_map, vs_truth;
  int flagged_masked = 0;
  for (int f = 0; f < kFrames; ++f) {
    ASSERT_EQ(frames[f].status, "ok") << frames[f].reason;
    const std::vector<detect::Detection> mapped = series::ReadDetectionsCsv(frames[f].detections_path);
    for (size_t i = 0; i < truth[f].size(); ++i) {
      const auto& s = truth[f][i];
      if (s.x_px < 8 || s.y_px < 8 || s.x_px > width - 9 || s.y_px > height - 9) continue;
      bool isolated = true;
      for (size_t j = 0; j < truth[f].size() && isolated; ++j)
        if (j != i && std::hypot(truth[f][j].x_px - s.x_px, truth[f][j].y_px - s.y_px) < 12) isolated = false;
      if (!isolated) continue;
      const int a = detect::testing::Nearest(clean_found[f], s.x_px, s.y_px, 1.0);
      if (a < 0 || !(clean_found[f][a].snr >= 50)) continue;
      const int b = detect::testing::Nearest(mapped, s.x_px, s.y_px, 1.0);
      const int c = detect::testing::Nearest(hit_found[f], s.x_px, s.y_px, 1.0);
      ASSERT_GE(b, 0) << "frame " << f << " lost the star at " << s.x_px << ", " << s.y_px;
      const detect::Detection& ref = clean_found[f][a];
      with_map.Add(std::hypot(mapped[b].x_px - ref.x_px, mapped[b].y_px - ref.y_px));
      if (c >= 0) without_map.Add(std::hypot(hit_found[f][c].x_px - ref.x_px, hit_found[f][c].y_px - ref.y_px));
      vs_truth.Add(std::hypot(mapped[b].x_px - s.x_px, mapped[b].y_px - s.y_px));
      flagged_masked += (mapped[b].flags & detect::kFlagMaskedPixel) != 0;
    }
  }
  std::printf("%d x %d px, %d frames, %zu static hot pixels (%.1f per 20 Mpx): map %zu pixels (events in >= %d of %d "
              "frames), recovered %d (%.2f %%), false %d (%.3f %% of the hot pixels); %d frames detected again; "
              "render %.1f s, DetectFrames %.2f s (%.2f s without the map)\n",
              width, height, kFrames, hot.size(), hot.size() * 20e6 / (double(width) * height), found_set.size(),
              masks.min_frames_seen, masks.frames_searched, recovered, 100.0 * recovered / hot.size(), false_pixels,
              100.0 * false_pixels / hot.size(), masks.frames_redetected, render_s, detect_s, once_s);
  for (const auto& p : missed) std::printf("  missed hot pixel (%d, %d)\n", p.first, p.second);
  std::printf("isolated SNR >= 50 stars: %d; shift from the clean frame with the map max %.4f px RMS %.5f px (%d "
              "flagged masked_pixel); per-frame only (no map) max %.4f px RMS %.5f px; error vs truth with the map "
              "RMS %.4f px\n",
              with_map.stars, with_map.max_px, with_map.rms(), flagged_masked, without_map.max_px, without_map.rms(),
              vs_truth.rms());
  EXPECT_GE(recovered, 0.99 * hot.size());
  EXPECT_LT(false_pixels, 0.001 * hot.size());
  EXPECT_GT(with_map.stars, 2000);  // ~11000
  EXPECT_LE(with_map.max_px, 0.05);
  EXPECT_EQ(masks.frames_searched, kFrames);
  EXPECT_TRUE(fs::exists(dir + "/out/hot_pixels.csv"));
  EXPECT_EQ(frames.size(), static_cast<size_t>(kFrames));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace starcal::pipeline
