// Issue 17's acceptance on a whole 20 Mpx frame (5120 x 3840 px, the OG-VT sensor): 1000 stars,
// 500 hot pixels and 200 cosmic-ray hits, rendered twice with the same noise, once clean and
// once hit. Half of the hot pixels and of the hits are placed 2-6 px from a star (where they
// can pull a centroid), the others anywhere. One frame, no series map: the per-frame outlier
// masking (detect/outliers.h: sharp pixels and pixels the fitted PSF cannot explain) alone must
// keep every isolated SNR >= 50 star within 0.05 px of its clean-frame centroid, with the GAIN
// keyword and without it (gain estimated).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "starcal/detect/detect.h"
#include "star_field.h"

namespace starcal::detect {
namespace {

using testing::Nearest;

TEST(Outliers, TwentyMegapixelFrameWith500HotPixelsAnd200CosmicRays) {
  const image::RenderOptions camera = testing::NoisyCamera(5120, 3840, 2.0, 41);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(10, camera.width_px - 10), uy(10, camera.height_px - 10);
  std::uniform_real_distribution<double> log_snr(std::log(20.0), std::log(400.0));
  std::vector<image::RenderStar> stars(1000);
  for (auto& s : stars) {
    s.x_px = ux(rng);
    s.y_px = uy(rng);
    s.flux_e = testing::FluxForSnr(std::exp(log_snr(rng)), s.x_px, s.y_px, camera);
  }
  const image::Image clean = image::RenderStarImage(stars, camera);
  image::Image hit = clean;
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), near(2.0, 6.0), u01(0.0, 1.0);
  std::uniform_real_distribution<double> log_e(std::log(300.0), std::log(20000.0));
  std::uniform_int_distribution<size_t> pick(0, stars.size() - 1);
  // A point near a random star (half of the events: 2-6 px from its centre; the direction away
  // from the star in `outward_rad`) or anywhere (outward_rad random).
  auto place = [&](int k, double* outward_rad) {
    *outward_rad = angle(rng);
    if (k % 2 == 0) return std::pair<double, double>(ux(rng), uy(rng));
    const auto& s = stars[pick(rng)];
    const double r = near(rng);
    return std::pair<double, double>(s.x_px + r * std::cos(*outward_rad), s.y_px + r * std::sin(*outward_rad));
  };
  auto add_e = [&](double x, double y, double e) {
    const int ix = static_cast<int>(std::lround(x)), iy = static_cast<int>(std::lround(y));
    if (ix >= 0 && iy >= 0 && ix < hit.width_px() && iy < hit.height_px())
      hit.set(ix, iy, hit.at(ix, iy) + e / camera.gain_e_per_adu);
  };
  for (int k = 0; k < 500; ++k) {  // hot pixels: one pixel each, 300 .. 20000 e
    double outward;
    const auto [x, y] = place(k, &outward);
    const double e = std::exp(log_e(rng));
    add_e(x, y, e);
  }
  // Cosmic rays: tracks 0-8 px long, 1000 .. 20000 e per px; beside a star they run away from
  // it (within 60 deg of the outward direction), so none crosses its core (see the doc).
  std::uniform_real_distribution<double> turn(-M_PI / 3, M_PI / 3);
  for (int k = 0; k < 200; ++k) {
    double outward;
    const auto [x, y] = place(k, &outward);
    const double a = outward + turn(rng), length = 8.0 * u01(rng), e_per_px = 1000.0 * std::pow(20.0, u01(rng));
    const int steps = 1 + static_cast<int>(2 * length);
    for (int t = 0; t < steps; ++t) {
      const double d = steps > 1 ? length * t / (steps - 1) : 0.0;
      add_e(x + d * std::cos(a), y + d * std::sin(a), e_per_px * (steps > 1 ? 0.5 : 1.0));
    }
  }
  for (const bool with_gain : {true, false}) {
    DetectOptions options;
    options.fwhm_guess_px = 2.0;
    options.gain_e_per_adu = with_gain ? 1.0 : 0.0;
    image::Image clean_copy = clean, hit_copy = hit;
    if (!with_gain) {
      clean_copy.metadata().erase("GAIN");
      hit_copy.metadata().erase("GAIN");
    }
    const std::vector<Detection> a = DetectStars(clean_copy, options, nullptr);
    const auto started = std::chrono::steady_clock::now();
    DetectSummary summary;
    const std::vector<Detection> b = DetectStars(std::move(hit_copy), options, &summary);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    double max_px = 0, sum2 = 0;
    int compared = 0, lost = 0, flagged = 0;
    for (size_t i = 0; i < stars.size(); ++i) {
      const auto& s = stars[i];
      bool isolated = true;
      for (size_t j = 0; j < stars.size() && isolated; ++j)
        if (j != i && std::hypot(stars[j].x_px - s.x_px, stars[j].y_px - s.y_px) < 12) isolated = false;
      const int ia = Nearest(a, s.x_px, s.y_px, 1.0);
      if (!isolated || ia < 0 || !(a[ia].snr >= 50)) continue;
      const int ib = Nearest(b, s.x_px, s.y_px, 1.0);
      if (ib < 0) {
        ++lost;
        continue;
      }
      const double shift = std::hypot(b[ib].x_px - a[ia].x_px, b[ib].y_px - a[ia].y_px);
      max_px = std::max(max_px, shift);
      sum2 += shift * shift;
      ++compared;
      flagged += (b[ib].flags & kFlagOutlierMasked) != 0;
    }
    std::printf("20 Mpx, 1000 stars, 500 hot pixels + 200 cosmic rays (half within 2-6 px of a star), %s: isolated "
                "SNR >= 50 stars %d, shift from the clean frame max %.4f px RMS %.5f px, %d flagged outlier_masked, "
                "%d lost; %d stars detected, %d hot pixels / cosmics rejected, %.3f s\n",
                with_gain ? "GAIN known" : "no GAIN (estimated)", compared, max_px,
                compared ? std::sqrt(sum2 / compared) : 0.0, flagged, lost, summary.stars, summary.hot_pixels, seconds);
    EXPECT_GT(compared, 600);
    EXPECT_EQ(lost, 0);
    EXPECT_LE(max_px, 0.05);
  }
}

}  // namespace
}  // namespace starcal::detect
