// Faint, clipped 8-bit frames (issue 21): bias 0, read noise 1.5 DN, so most background pixels
// are stored as 0. Checks the clipped, quantised noise model (detect/clipped_noise.h) against
// the renderer's truth, and detection on such frames: completeness, false detections, and the
// centroids against the Cramer-Rao bound of the clipped data (computed here from the pmf of
// the stored integers).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>

#include "starcal/detect/clipped_noise.h"
#include "starcal/detect/detect.h"
#include "star_field.h"

namespace starcal::detect {
namespace {

using testing::Nearest;

double Phi(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }

// Fisher information about the mean of one pixel stored as clamp(round(x), 0, 255) with
// x ~ N(m, (read^2 + photon) / gain^2) (ADU), by central differences of the pmf in m.
double PixelInformation(double mean_e, const image::RenderOptions& o) {
  auto pmf = [&](double m_e, int k) {
    const double m = m_e / o.gain_e_per_adu + o.bias_adu;
    const double s = std::sqrt(o.read_noise_e * o.read_noise_e + std::max(m_e, 0.0)) / o.gain_e_per_adu;
    const double hi = k >= 255 ? 1.0 : Phi((k + 0.5 - m) / s), lo = k <= 0 ? 0.0 : Phi((k - 0.5 - m) / s);
    return std::max(hi - lo, 1e-300);
  };
  const double h = 1e-3 * o.gain_e_per_adu;
  double information = 0;
  for (int k = 0; k <= 255; ++k) {
    const double p = pmf(mean_e, k);
    if (p < 1e-16) continue;
    const double dp = (pmf(mean_e + h, k) - pmf(mean_e - h, k)) / (2 * h);
    information += dp * dp / p;
  }
  return information;  // per e^2
}

// Cramer-Rao position bound (px per axis, mean of x and y) of a star in the clipped data,
// (x, y, flux, sigma, background) free, background at its true level (no sky here).
double ClippedBound(const image::RenderStar& star, const image::RenderOptions& o) {
  const double s = o.fwhm_px / 2.3548200450309493;
  const int r = 5, cx = static_cast<int>(std::lround(star.x_px)), cy = static_cast<int>(std::lround(star.y_px));
  auto g = [](double ss, double i, double c) {
    return 0.5 * (std::erf((i + 0.5 - c) / (std::sqrt(2.0) * ss)) - std::erf((i - 0.5 - c) / (std::sqrt(2.0) * ss)));
  };
  const double h = 1e-5;
  Eigen::Matrix<double, 5, 5> fisher = Eigen::Matrix<double, 5, 5>::Zero();
  for (int y = cy - r; y <= cy + r; ++y)
    for (int x = cx - r; x <= cx + r; ++x) {
      const double gx = g(s, x, star.x_px), gy = g(s, y, star.y_px);
      Eigen::Matrix<double, 5, 1> d;
      d[0] = star.flux_e * (g(s, x, star.x_px + h) - g(s, x, star.x_px - h)) / (2 * h) * gy;
      d[1] = star.flux_e * gx * (g(s, y, star.y_px + h) - g(s, y, star.y_px - h)) / (2 * h);
      d[2] = gx * gy;
      d[3] = star.flux_e * (g(s + h, x, star.x_px) * g(s + h, y, star.y_px) - g(s - h, x, star.x_px) * g(s - h, y, star.y_px)) / (2 * h);
      d[4] = 1.0;
      fisher += PixelInformation(star.flux_e * gx * gy, o) * d * d.transpose();
    }
  const Eigen::Matrix<double, 5, 5> covariance = fisher.inverse();
  return 0.5 * (std::sqrt(covariance(0, 0)) + std::sqrt(covariance(1, 1)));
}

TEST(ClippedNoiseModel, RecoversTheGaussianBehindClippedQuantisedSamples) {
  std::mt19937 rng(5);
  for (const double mu : {-1.0, 0.0, 0.7, 3.0}) {
    for (const double sigma : {0.6, 1.5, 4.0}) {
      // Identifiable only when some background pixels reach 2 (with 0 and 1 alone, one ratio
      // fits a family of (mu, sigma)): cases where fewer than 0.1 % do are left out.
      if (1.0 - Phi((1.5 - mu) / sigma) < 1e-3) continue;
      std::normal_distribution<double> normal(mu, sigma);
      std::vector<unsigned> counts(64, 0);
      for (int i = 0; i < 20000; ++i) ++counts[std::clamp(static_cast<int>(std::lround(normal(rng))), 0, 63)];
      counts[40] += 400;  // star pixels far up the tail, left out by the truncation
      ClippedGaussianFit fit;
      ASSERT_TRUE(FitClippedGaussian(counts.data(), 0, 64, 3.0, &fit));
      // Expected stored value of a background pixel, from the same model by summation.
      double mean = 0;
      for (int k = 1; k < 64; ++k) mean += 1.0 - Phi((k - 0.5 - mu) / sigma);
      EXPECT_NEAR(fit.mu_adu, mu, 0.05 * sigma + 0.03) << mu << " " << sigma;
      EXPECT_NEAR(fit.sigma_adu, sigma, 0.04 * sigma) << mu << " " << sigma;
      EXPECT_NEAR(fit.mean_adu, mean, 0.03 * sigma) << mu << " " << sigma;
      EXPECT_NEAR(fit.clipped_fraction, Phi((0.5 - mu) / sigma), 0.02);
      EXPECT_TRUE(fit.censored);
    }
  }
}

TEST(ClippedFrames, EightBitBiasZeroReadNoise1p5) {
  int present_10 = 0, found_10 = 0, detections = 0, false_detections = 0, present = 0;
  double ratio2_30 = 0;
  int n_30 = 0;
  for (int f = 0; f < 3; ++f) {
    const image::RenderOptions camera = testing::ClippedEightBitCamera(400 + f);
    std::vector<image::RenderStar> stars = testing::GridStars(camera, 24.0, 0.0, 80 + f);
    std::vector<double> snr(stars.size());
    for (size_t i = 0; i < stars.size(); ++i) {
      snr[i] = 5.0 * std::pow(40.0, (i % 23) / 22.0);  // 5 .. 200
      stars[i].flux_e = testing::FluxForSnr(snr[i], stars[i].x_px, stars[i].y_px, camera);
    }
    const image::Image frame = image::RenderStarImage(stars, camera);
    DetectOptions options;
    options.fwhm_guess_px = 2.5;  // the default guess, not the true 1.8
    DetectSummary summary;
    const std::vector<Detection> found = DetectStars(frame, options, &summary);
    EXPECT_NEAR(summary.latent_noise_adu, 1.5, 0.1);
    EXPECT_NEAR(summary.latent_level_adu, 0.0, 0.15);
    EXPECT_GT(summary.clipped_model_tiles, 0.9);
    EXPECT_NEAR(summary.clipped_fraction, Phi(0.5 / 1.5), 0.05);
    present += static_cast<int>(stars.size());
    detections += static_cast<int>(found.size());
    for (const auto& d : found) {
      bool near_star = false;
      for (const auto& s : stars) near_star |= std::hypot(d.x_px - s.x_px, d.y_px - s.y_px) < 1.5;
      false_detections += !near_star;
    }
    for (size_t i = 0; i < stars.size(); ++i) {
      const int k = Nearest(found, stars[i].x_px, stars[i].y_px, 1.5);
      if (snr[i] >= 10) {
        ++present_10;
        found_10 += k >= 0;
      }
      if (snr[i] >= 30 && k >= 0) {
        const double bound = ClippedBound(stars[i], camera);
        const double ex = found[k].x_px - stars[i].x_px, ey = found[k].y_px - stars[i].y_px;
        ratio2_30 += (ex * ex + ey * ey) / (bound * bound);
        n_30 += 2;
      }
    }
    if (f == 0)
      std::printf("clipped frame: noise model tiles %.2f, latent level %.3f sigma %.3f ADU, clipped %.3f, "
                  "level %.3f noise %.3f ADU\n",
                  summary.clipped_model_tiles, summary.latent_level_adu, summary.latent_noise_adu,
                  summary.clipped_fraction, summary.background_median_adu, summary.noise_median_adu);
  }
  const double completeness = double(found_10) / present_10;
  const double false_fraction = double(false_detections) / detections;
  const double rms_ratio = std::sqrt(ratio2_30 / n_30);
  std::printf("clipped 8-bit: %d stars, %d detections (%.2fx), completeness SNR>=10 %.4f (%d/%d), false %.4f (%d), "
              "centroid RMS/CRB(clipped) SNR>=30 %.3f (%d axes)\n",
              present, detections, double(detections) / present, completeness, found_10, present_10, false_fraction,
              false_detections, rms_ratio, n_30);
  EXPECT_GE(completeness, 0.98);
  EXPECT_LE(false_fraction, 0.01);
  EXPECT_LE(detections, 3 * present);
  EXPECT_LE(rms_ratio, 1.2);
}

}  // namespace
}  // namespace starcal::detect
