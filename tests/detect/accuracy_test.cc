// Centroid accuracy on rendered OG-VT-like frames against the per-star Cramer-Rao bound,
// the S-curve (error vs sub-pixel phase), completeness at SNR 10 and false detections on noise.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "starcal/detect/detect.h"
#include "star_field.h"

namespace starcal::detect {
namespace {

using testing::CramerRao;
using testing::GridStars;
using testing::Nearest;

// OG-VT-like noise: read noise 8 e, sky 50 e per pixel, gain 1 e/ADU, bias 100 ADU.
image::RenderOptions Camera(double fwhm_px, int size_px, uint64_t seed) {
  return testing::NoisyCamera(size_px, size_px, fwhm_px, seed);
}

DetectOptions Options(double fwhm_px, CentroidMethod method) {
  DetectOptions d;
  d.fwhm_guess_px = fwhm_px;
  d.gain_e_per_adu = 1.0;
  d.centroid = method;
  return d;
}

struct Accuracy {
  double rms_ratio = 0;      // RMS of (error / CRB) over both axes
  double max_bias_px = 0;    // largest |mean error| over phase bins (S-curve amplitude)
  double sigma_ratio = 0;    // mean reported sigma_px / CRB
  int no_sigma = 0;          // matched stars without a sigma_px (PSF fit failed)
  int matched = 0, total = 0;
};

// Stars with SNR from 50 to ~400 on frames of FWHM `fwhm_px`; errors normalised by each
// star's bound; S-curve from 8 phase bins per axis.
Accuracy Measure(double fwhm_px, CentroidMethod method, int frames) {
  Accuracy a;
  double sum_ratio2 = 0, sum_sigma_ratio = 0;
  int n_ratio = 0;
  const int bins = 8;
  std::vector<double> bias_sum(bins, 0.0);
  std::vector<int> bias_n(bins, 0);
  for (int f = 0; f < frames; ++f) {
    image::RenderOptions camera = Camera(fwhm_px, 640, 100 + f);
    std::vector<image::RenderStar> stars = GridStars(camera, 20.0, 0.0, 7 + f);
    for (size_t i = 0; i < stars.size(); ++i) {
      const double snr = 50.0 * std::pow(8.0, (i % 16) / 15.0);  // 50 .. 400
      stars[i].flux_e = testing::FluxForSnr(snr, stars[i].x_px, stars[i].y_px, camera);
    }
    const image::Image frame = image::RenderStarImage(stars, camera);
    const std::vector<Detection> found = DetectStars(frame, Options(fwhm_px, method), nullptr);
    for (const auto& star : stars) {
      ++a.total;
      const int k = Nearest(found, star.x_px, star.y_px, 1.0);
      if (k < 0) continue;
      ++a.matched;
      const testing::StarBound bound = CramerRao(star, camera);
      const double ex = found[k].x_px - star.x_px, ey = found[k].y_px - star.y_px;
      sum_ratio2 += ex * ex / (bound.sigma_x_px * bound.sigma_x_px) + ey * ey / (bound.sigma_y_px * bound.sigma_y_px);
      n_ratio += 2;
      if (std::isfinite(found[k].sigma_px)) {
        sum_sigma_ratio += found[k].sigma_px / (0.5 * (bound.sigma_x_px + bound.sigma_y_px));
      } else {
        ++a.no_sigma;
      }
      const double phase_x = star.x_px - std::floor(star.x_px + 0.5) + 0.5, phase_y = star.y_px - std::floor(star.y_px + 0.5) + 0.5;
      const int bx = std::min(bins - 1, static_cast<int>(phase_x * bins)), by = std::min(bins - 1, static_cast<int>(phase_y * bins));
      bias_sum[bx] += ex;
      ++bias_n[bx];
      bias_sum[by] += ey;
      ++bias_n[by];
    }
  }
  a.rms_ratio = std::sqrt(sum_ratio2 / n_ratio);
  a.sigma_ratio = sum_sigma_ratio / (n_ratio / 2 - a.no_sigma);
  for (int b = 0; b < bins; ++b)
    if (bias_n[b] > 0) a.max_bias_px = std::max(a.max_bias_px, std::fabs(bias_sum[b] / bias_n[b]));
  return a;
}

class CentroidAccuracy : public ::testing::TestWithParam<double> {};

TEST_P(CentroidAccuracy, PsfFitAtTheCramerRaoBound) {
  const double fwhm = GetParam();
  const Accuracy a = Measure(fwhm, CentroidMethod::kPsfFit, 3);
  std::printf("FWHM %.1f psf-fit: error/CRB RMS %.3f, S-curve max |bias| %.4f px, sigma_px/CRB %.3f, matched %d/%d, no sigma %d\n",
              fwhm, a.rms_ratio, a.max_bias_px, a.sigma_ratio, a.matched, a.total, a.no_sigma);
  RecordProperty("rms_ratio", std::to_string(a.rms_ratio));
  EXPECT_EQ(a.matched, a.total);
  EXPECT_LE(a.rms_ratio, 1.1);
  EXPECT_GE(a.rms_ratio, 0.9);  // below the bound would mean the bound (or the test) is wrong
  EXPECT_LE(a.max_bias_px, 0.01);
  EXPECT_NEAR(a.sigma_ratio, 1.0, 0.1);  // reported sigma_px is the bound
  EXPECT_EQ(a.no_sigma, 0);
}

TEST_P(CentroidAccuracy, WindowedAndFirstMomentReported) {
  const double fwhm = GetParam();
  const Accuracy w = Measure(fwhm, CentroidMethod::kWindowed, 2);
  const Accuracy m = Measure(fwhm, CentroidMethod::kFirstMoment, 2);
  std::printf("FWHM %.1f windowed: error/CRB RMS %.3f, S-curve %.4f px; first-moment: %.3f, S-curve %.4f px\n", fwhm,
              w.rms_ratio, w.max_bias_px, m.rms_ratio, m.max_bias_px);
  EXPECT_EQ(w.matched, w.total);
  EXPECT_EQ(m.matched, m.total);
  // Both stay unbiased to 0.01 px at these SNRs and within 1.5x of the bound (the PSF fit is
  // at the bound); measured figures are in docs/detection.md.
  EXPECT_LE(w.max_bias_px, 0.01);
  EXPECT_LE(w.rms_ratio, 1.5);
  EXPECT_LE(m.max_bias_px, 0.01);
  EXPECT_LE(m.rms_ratio, 1.5);
}

INSTANTIATE_TEST_SUITE_P(Fwhm, CentroidAccuracy, ::testing::Values(1.5, 2.0, 3.0));

TEST(Completeness, AtSnr10) {
  for (double fwhm : {1.5, 3.0}) {
    int found_count = 0, total = 0, spurious = 0;
    for (int f = 0; f < 2; ++f) {
      image::RenderOptions camera = Camera(fwhm, 800, 300 + f);
      std::vector<image::RenderStar> stars = GridStars(camera, 20.0, 0.0, 50 + f);
      for (auto& s : stars) s.flux_e = testing::FluxForSnr(10.0, s.x_px, s.y_px, camera);
      const image::Image frame = image::RenderStarImage(stars, camera);
      const std::vector<Detection> found = DetectStars(frame, Options(fwhm, CentroidMethod::kPsfFit), nullptr);
      for (const auto& s : stars) found_count += Nearest(found, s.x_px, s.y_px, 1.5) >= 0;
      total += static_cast<int>(stars.size());
      for (const auto& d : found) {
        bool near_star = false;
        for (const auto& s : stars) near_star |= std::hypot(d.x_px - s.x_px, d.y_px - s.y_px) < 1.5;
        spurious += !near_star;
      }
    }
    const double completeness = double(found_count) / total;
    std::printf("FWHM %.1f SNR 10: completeness %.4f (%d/%d), spurious %d\n", fwhm, completeness, found_count, total, spurious);
    EXPECT_GE(completeness, 0.99);
    EXPECT_LE(spurious, 2);
  }
}

TEST(FalseDetections, PureNoiseFullFrame) {
  int false_total = 0;
  const int frames = 4;
  for (int f = 0; f < frames; ++f) {
    image::RenderOptions camera = Camera(2.0, 0, 900 + f);
    camera.width_px = 5120;
    camera.height_px = 3840;
    const image::Image frame = image::RenderStarImage({}, camera);
    DetectSummary summary;
    const std::vector<Detection> found = DetectStars(frame, Options(2.0, CentroidMethod::kPsfFit), &summary);
    false_total += static_cast<int>(found.size());
    EXPECT_FALSE(summary.usable);
    EXPECT_NEAR(summary.noise_median_adu, std::sqrt(50.0 + 64.0 + 1.0 / 12), 0.3);
    EXPECT_NEAR(summary.background_median_adu, 150.0, 0.3);
  }
  std::printf("pure noise 5120x3840: %d false detections in %d frames\n", false_total, frames);
  EXPECT_LE(false_total, frames);
}

}  // namespace
}  // namespace starcal::detect
