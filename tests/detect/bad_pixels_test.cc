// Masked pixels in detection (issue 17): a given bad-pixel mask, non-finite pixels of float
// data and saturated pixels never enter a centroid. Checked by changing the values of exactly
// those pixels: every centroid must stay the same to rounding, whatever they hold.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "starcal/detect/detect.h"
#include "star_field.h"

namespace starcal::detect {
namespace {

using testing::Nearest;

image::RenderOptions MaskCamera() { return testing::NoisyCamera(640, 640, 2.0, 5); }

// Stars on a 32 px grid, SNR 50 .. 400.
std::vector<image::RenderStar> MaskStars(const image::RenderOptions& camera) {
  std::vector<image::RenderStar> stars = testing::GridStars(camera, 32.0, 0.0, 23);
  for (size_t i = 0; i < stars.size(); ++i)
    stars[i].flux_e = testing::FluxForSnr(50.0 * std::pow(8.0, (i % 7) / 6.0), stars[i].x_px, stars[i].y_px, camera);
  return stars;
}

// Largest centroid difference between two detection lists over the true stars found in both.
struct Difference {
  double max_px = 0;
  int compared = 0, flagged = 0;
};
Difference Compare(const std::vector<image::RenderStar>& stars, const std::vector<Detection>& a,
                   const std::vector<Detection>& b) {
  Difference d;
  for (const auto& s : stars) {
    const int i = Nearest(a, s.x_px, s.y_px, 1.0), j = Nearest(b, s.x_px, s.y_px, 1.0);
    if (i < 0 || j < 0) continue;
    d.max_px = std::max(d.max_px, std::hypot(a[i].x_px - b[j].x_px, a[i].y_px - b[j].y_px));
    ++d.compared;
    d.flagged += (b[j].flags & kFlagMaskedPixel) != 0;
  }
  return d;
}

// A pixel 0..3 px from every star (the core included) is set hot (+300 .. +20000 ADU) and marked
// in the mask: the centroids equal those of the clean frame with the same mask (to rounding),
// for every centroid method, and stay within the noise of the clean frame's unmasked centroids.
TEST(BadPixelMask, MaskedHotPixelsNeverInfluenceACentroid) {
  const image::RenderOptions camera = MaskCamera();
  const std::vector<image::RenderStar> stars = MaskStars(camera);
  const image::Image clean = image::RenderStarImage(stars, camera);
  image::Image hot = clean;
  image::PixelMask mask(camera.width_px, camera.height_px);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI), radius(0.0, 3.0), amplitude(300.0, 20000.0);
  for (const auto& s : stars) {
    const double a = angle(rng), r = radius(rng);
    const int x = static_cast<int>(std::lround(s.x_px + r * std::cos(a)));
    const int y = static_cast<int>(std::lround(s.y_px + r * std::sin(a)));
    hot.set(x, y, hot.at(x, y) + amplitude(rng));
    mask.Set(x, y);
  }
  for (const CentroidMethod method : {CentroidMethod::kPsfFit, CentroidMethod::kWindowed, CentroidMethod::kFirstMoment}) {
    DetectOptions options;
    options.fwhm_guess_px = 2.0;
    options.centroid = method;
    DetectSummary summary;
    const std::vector<Detection> reference = DetectStars(clean, options, nullptr, &mask);
    const std::vector<Detection> masked = DetectStars(hot, options, &summary, &mask);
    const std::vector<Detection> unmasked_clean = DetectStars(clean, options, nullptr);
    const Difference same = Compare(stars, reference, masked);
    const Difference near = Compare(stars, unmasked_clean, masked);
    std::printf("%s: %zu stars, %d compared; masked hot frame vs clean frame with the mask: max %.2e px; vs clean "
                "frame without mask: max %.4f px; %d flagged masked_pixel; summary masked %lld\n",
                CentroidMethodName(method), stars.size(), same.compared, same.max_px, near.max_px, same.flagged,
                summary.masked_pixels);
    EXPECT_EQ(same.compared, static_cast<int>(stars.size()));
    EXPECT_LT(same.max_px, 1e-6);
    EXPECT_EQ(same.flagged, static_cast<int>(stars.size()));
    EXPECT_EQ(summary.masked_pixels, mask.count());
    // One pixel fewer moves an SNR >= 50 star by a fraction of its noise (~0.02 px at SNR 50).
    EXPECT_LT(near.max_px, method == CentroidMethod::kFirstMoment ? 0.15 : 0.06);
  }
  // Without the mask the same hot pixels do move centroids (the test can fail).
  DetectOptions options;
  options.fwhm_guess_px = 2.0;
  options.outlier_sigma = 0;
  const Difference unprotected = Compare(stars, DetectStars(clean, options, nullptr), DetectStars(hot, options, nullptr));
  EXPECT_GT(unprotected.max_px, 0.1);
}

// NaN and Inf pixels of float data are masked: a star with non-finite pixels in its window is
// measured as if those pixels were masked on a finite copy; a frame mostly non-finite is unusable.
TEST(BadPixelMask, NonFinitePixelsAreMasked) {
  const image::RenderOptions camera = MaskCamera();
  const std::vector<image::RenderStar> stars = MaskStars(camera);
  const image::Image rendered = image::RenderStarImage(stars, camera);
  image::Image finite(camera.width_px, camera.height_px, image::PixelFormat::kFloat32);
  for (int y = 0; y < camera.height_px; ++y)
    for (int x = 0; x < camera.width_px; ++x) finite.set(x, y, rendered.at(x, y));
  finite.metadata() = rendered.metadata();
  image::Image blank = finite;
  image::PixelMask mask(camera.width_px, camera.height_px);
  for (size_t i = 0; i < stars.size(); ++i) {
    const int x = static_cast<int>(std::lround(stars[i].x_px)) + static_cast<int>(i % 3) - 1;
    const int y = static_cast<int>(std::lround(stars[i].y_px)) + 1;
    blank.set(x, y, i % 2 ? std::numeric_limits<double>::quiet_NaN() : std::numeric_limits<double>::infinity());
    mask.Set(x, y);
  }
  DetectOptions options;
  options.fwhm_guess_px = 2.0;
  DetectSummary summary;
  const std::vector<Detection> with_nan = DetectStars(blank, options, &summary);
  const std::vector<Detection> reference = DetectStars(finite, options, nullptr, &mask);
  const Difference d = Compare(stars, reference, with_nan);
  EXPECT_EQ(d.compared, static_cast<int>(stars.size()));
  EXPECT_LT(d.max_px, 1e-6);
  EXPECT_EQ(summary.non_finite_pixels, static_cast<long long>(stars.size()));
  for (const Detection& det : with_nan) EXPECT_TRUE(std::isfinite(det.x_px) && std::isfinite(det.flux));
  // Three quarters blank: reported unusable with the reason, nothing thrown.
  image::Image mostly = finite;
  for (int y = 0; y < camera.height_px * 3 / 4; ++y)
    for (int x = 0; x < camera.width_px; ++x) mostly.set(x, y, std::numeric_limits<double>::quiet_NaN());
  DetectSummary mostly_summary;
  EXPECT_TRUE(DetectStars(mostly, options, &mostly_summary).empty());
  EXPECT_FALSE(mostly_summary.usable);
  EXPECT_EQ(mostly_summary.reason.rfind("masked: 75% of the pixels", 0), 0u) << mostly_summary.reason;
  // A mask of another size is a caller's error.
  const image::PixelMask wrong(10, 10);
  image::PixelMask wrong_set = wrong;
  wrong_set.Set(1, 1);
  EXPECT_THROW(DetectStars(finite, options, nullptr, &wrong_set), OptionsError);
}

// Saturated pixels are left out of every centroid, not clipped into it: bright stars rendered
// past the full well are flagged kFlagSaturated, and raising their saturated pixels to any
// other value above the saturation level (all to the top code) changes no centroid. The fit of
// the unsaturated ring finds the true centre.
TEST(Saturation, SaturatedCoresAreLeftOutOfEveryCentroid) {
  image::RenderOptions camera = MaskCamera();
  camera.full_well_e = 20000;
  std::vector<image::RenderStar> stars = testing::GridStars(camera, 40.0, 0.0, 29);
  for (size_t i = 0; i < stars.size(); ++i) stars[i].flux_e = 2e5 * std::pow(10.0, (i % 5) / 4.0);  // peak 2.3-23x full well
  const image::Image frame = image::RenderStarImage(stars, camera);
  const double saturation = frame.saturation_adu();
  image::Image raised = frame;  // every saturated pixel at the top code instead of full well + read noise
  int saturated_pixels = 0;
  for (int y = 0; y < camera.height_px; ++y)
    for (int x = 0; x < camera.width_px; ++x)
      if (frame.at(x, y) >= saturation - 0.5) {
        raised.set(x, y, 65535);
        ++saturated_pixels;
      }
  ASSERT_GT(saturated_pixels, static_cast<int>(3 * stars.size()));
  for (const CentroidMethod method : {CentroidMethod::kPsfFit, CentroidMethod::kWindowed, CentroidMethod::kFirstMoment}) {
    DetectOptions options;
    options.fwhm_guess_px = 2.0;
    options.centroid = method;
    const std::vector<Detection> a = DetectStars(frame, options, nullptr);
    const std::vector<Detection> b = DetectStars(raised, options, nullptr);
    const Difference d = Compare(stars, a, b);
    int flagged = 0;
    double error2 = 0, max_error = 0;
    for (const auto& s : stars) {
      const int i = Nearest(a, s.x_px, s.y_px, 1.0);
      if (i < 0) continue;
      flagged += (a[i].flags & kFlagSaturated) != 0;
      const double e = std::hypot(a[i].x_px - s.x_px, a[i].y_px - s.y_px);
      error2 += e * e;
      max_error = std::max(max_error, e);
    }
    std::printf("%s: %zu saturated stars, %d found, %d flagged saturated, centroid error RMS %.4f max %.4f px; "
                "saturated pixels raised: max change %.1e px\n",
                CentroidMethodName(method), stars.size(), d.compared, flagged, std::sqrt(error2 / d.compared),
                max_error, d.max_px);
    EXPECT_EQ(d.compared, static_cast<int>(stars.size()));
    EXPECT_EQ(flagged, static_cast<int>(stars.size()));
    EXPECT_LT(d.max_px, 1e-9);
    // Centred on the plateau and fitted (the moments completed by the fit) from the unsaturated
    // ring: measured 0.0065-0.0068 px at most (before, centred on a plateau pixel: PSF fit 0.46 px).
    EXPECT_LT(max_error, 0.02);
  }
}

}  // namespace
}  // namespace starcal::detect
