// Hot pixels and cosmic-ray hits inside star windows (issue 17): the same rendered frame with
// and without one hot pixel 2-4 px from every star and a two-pixel cosmic-ray track beside
// every third, same noise; the centroids of isolated SNR >= 50 stars must not move by more
// than 0.05 px (masked against the fitted PSF, detect/outliers.h). With the masking off the
// same frame shows what the outliers did before.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "starcal/detect/detect.h"
#include "star_field.h"

namespace starcal::detect {
namespace {

using testing::Nearest;

image::RenderOptions Camera(uint64_t seed) { return testing::NoisyCamera(800, 800, 2.0, seed); }

struct Shift {
  double max_px = 0, rms_px = 0;
  int stars = 0, flagged = 0;  // compared (measured SNR >= 50), flagged among them
  int matched = 0;              // found in both frames
  int lost_clean = 0, lost_hit = 0;  // not found in the clean / only in the hit frame
};

// Largest centroid shift between the clean and the hit frame over the stars of SNR >= 50.
Shift Compare(const std::vector<image::RenderStar>& stars, const image::Image& clean, const image::Image& hit,
              double outlier_sigma, bool with_gain) {
  DetectOptions options;
  options.fwhm_guess_px = 2.0;
  options.outlier_sigma = outlier_sigma;
  options.gain_e_per_adu = with_gain ? 1.0 : 0.0;
  image::Image clean_copy = clean, hit_copy = hit;
  if (!with_gain) {
    clean_copy.metadata().erase("GAIN");
    hit_copy.metadata().erase("GAIN");
  }
  const std::vector<Detection> a = DetectStars(clean_copy, options, nullptr);
  const std::vector<Detection> b = DetectStars(hit_copy, options, nullptr);
  Shift s;
  double sum2 = 0;
  for (const auto& star : stars) {
    const int i = Nearest(a, star.x_px, star.y_px, 1.0), j = Nearest(b, star.x_px, star.y_px, 1.0);
    s.lost_clean += i < 0;
    s.lost_hit += i >= 0 && j < 0;
    if (i < 0 || j < 0) continue;
    ++s.matched;
    if (!(a[i].snr >= 50)) continue;
    const double shift = std::hypot(b[j].x_px - a[i].x_px, b[j].y_px - a[i].y_px);
    s.max_px = std::max(s.max_px, shift);
    sum2 += shift * shift;
    ++s.stars;
    s.flagged += (b[j].flags & kFlagOutlierMasked) != 0;
  }
  s.rms_px = s.stars > 0 ? std::sqrt(sum2 / s.stars) : 0.0;
  return s;
}

TEST(Outliers, HotPixelsAndCosmicRaysBesideStarsDoNotMoveCentroids) {
  const image::RenderOptions camera = Camera(31);
  std::vector<image::RenderStar> stars = testing::GridStars(camera, 40.0, 0.0, 17);
  for (size_t i = 0; i < stars.size(); ++i) {
    const double snr = 50.0 * std::pow(8.0, (i % 13) / 12.0);  // 50 .. 400
    stars[i].flux_e = testing::FluxForSnr(snr, stars[i].x_px, stars[i].y_px, camera);
  }
  const image::Image clean = image::RenderStarImage(stars, camera);
  image::Image hit = clean;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), radius(2.0, 4.0), amplitude(200.0, 5000.0);
  int hot = 0, cosmic = 0;
  for (size_t i = 0; i < stars.size(); ++i) {
    const double a = angle(rng), r = radius(rng);
    const int x = static_cast<int>(std::lround(stars[i].x_px + r * std::cos(a)));
    const int y = static_cast<int>(std::lround(stars[i].y_px + r * std::sin(a)));
    hit.set(x, y, hit.at(x, y) + amplitude(rng));
    ++hot;
    if (i % 3 == 0) {  // a two-pixel track on the other side, 3-5 px out
      const double b = a + M_PI, q = radius(rng) + 1.0;
      const int cx = static_cast<int>(std::lround(stars[i].x_px + q * std::cos(b)));
      const int cy = static_cast<int>(std::lround(stars[i].y_px + q * std::sin(b)));
      const double e = amplitude(rng);
      hit.set(cx, cy, hit.at(cx, cy) + e);
      hit.set(cx + 1, cy, hit.at(cx + 1, cy) + 0.6 * e);
      ++cosmic;
    }
  }
  for (const bool with_gain : {true, false}) {
    const Shift before = Compare(stars, clean, hit, 0.0, with_gain);
    const Shift after = Compare(stars, clean, hit, DetectOptions().outlier_sigma, with_gain);
    std::printf("%d hot pixels, %d cosmic tracks beside %zu stars, %s: SNR>=50 centroid shift without masking max "
                "%.3f px RMS %.4f px; with masking max %.4f px RMS %.5f px (%d stars, %d flagged; %d matched, lost %d clean %d hit)\n",
                hot, cosmic, stars.size(), with_gain ? "GAIN known" : "no GAIN", before.max_px, before.rms_px,
                after.max_px, after.rms_px, after.stars, after.flagged, after.matched, after.lost_clean, after.lost_hit);
    EXPECT_GT(before.max_px, 0.1);  // the outliers matter without the masking
    // Without GAIN the gain is estimated from the stars and they are refitted with it
    // (detect/gain_estimate.h); before that, one of the 361 stars moved by 0.10 px.
    EXPECT_LE(after.max_px, 0.05);
    EXPECT_GE(after.matched, static_cast<int>(0.98 * stars.size()));  // no star lost to its outlier
  }
}

}  // namespace
}  // namespace starcal::detect
