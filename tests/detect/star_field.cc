#include "star_field.h"

#include <Eigen/Dense>
#include <cmath>
#include <random>

namespace starcal::detect::testing {

StarBound CramerRao(const image::RenderStar& star, const image::RenderOptions& o) {
  const double s = o.fwhm_px / 2.3548200450309493;
  const int r = static_cast<int>(std::ceil(6 * s)) + 2;
  const int cx = static_cast<int>(std::lround(star.x_px)), cy = static_cast<int>(std::lround(star.y_px));
  // Pixel integral of a unit Gaussian, written out here independently of the renderer.
  auto g = [s](double i, double c) { return 0.5 * (std::erf((i + 0.5 - c) / (std::sqrt(2.0) * s)) - std::erf((i - 0.5 - c) / (std::sqrt(2.0) * s))); };
  const double h = 1e-5;
  Eigen::Matrix<double, 5, 5> fisher = Eigen::Matrix<double, 5, 5>::Zero();
  const double background_e = o.sky_e_per_px + o.dark_current_e_per_s * o.exposure_s;
  for (int y = cy - r; y <= cy + r; ++y)
    for (int x = cx - r; x <= cx + r; ++x) {
      const double gx = g(x, star.x_px), gy = g(y, star.y_px);
      const double mean_e = star.flux_e * gx * gy;
      // Derivatives (e) by central differences of the model.
      Eigen::Matrix<double, 5, 1> d;
      d[0] = star.flux_e * (g(x, star.x_px + h) - g(x, star.x_px - h)) / (2 * h) * gy;
      d[1] = star.flux_e * gx * (g(y, star.y_px + h) - g(y, star.y_px - h)) / (2 * h);
      d[2] = gx * gy;
      auto gs = [&](double ss, double i, double c) { return 0.5 * (std::erf((i + 0.5 - c) / (std::sqrt(2.0) * ss)) - std::erf((i - 0.5 - c) / (std::sqrt(2.0) * ss))); };
      d[3] = star.flux_e * (gs(s + h, x, star.x_px) * gs(s + h, y, star.y_px) - gs(s - h, x, star.x_px) * gs(s - h, y, star.y_px)) / (2 * h);
      d[4] = 1.0;
      const double variance_e2 = mean_e + background_e + o.read_noise_e * o.read_noise_e +
                                 o.gain_e_per_adu * o.gain_e_per_adu / 12.0;
      fisher += d * d.transpose() / variance_e2;
    }
  const Eigen::Matrix<double, 5, 5> covariance = fisher.inverse();
  return {std::sqrt(covariance(0, 0)), std::sqrt(covariance(1, 1)), star.flux_e / std::sqrt(covariance(2, 2))};
}

double FluxForSnr(double snr, double x_px, double y_px, const image::RenderOptions& options) {
  // Secant iteration on log(SNR) vs log(flux) (smooth, slope between 1/2 and 1).
  double f0 = 100.0, f1 = 1000.0;
  double s0 = std::log(CramerRao({x_px, y_px, f0}, options).snr), s1 = std::log(CramerRao({x_px, y_px, f1}, options).snr);
  const double target = std::log(snr);
  for (int i = 0; i < 20 && std::fabs(s1 - target) > 1e-9; ++i) {
    const double slope = (s1 - s0) / (std::log(f1) - std::log(f0));
    const double f2 = f1 * std::exp((target - s1) / slope);
    f0 = f1;
    s0 = s1;
    f1 = f2;
    s1 = std::log(CramerRao({x_px, y_px, f1}, options).snr);
  }
  return f1;
}

std::vector<image::RenderStar> GridStars(const image::RenderOptions& o, double spacing_px, double flux_e, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(-0.5, 0.5);
  std::vector<image::RenderStar> stars;
  for (double y = spacing_px; y < o.height_px - spacing_px / 2; y += spacing_px)
    for (double x = spacing_px; x < o.width_px - spacing_px / 2; x += spacing_px)
      stars.push_back({x + phase(rng), y + phase(rng), flux_e});
  return stars;
}

image::RenderOptions ClippedEightBitCamera(uint64_t seed) {
  image::RenderOptions o;
  o.width_px = 640;
  o.height_px = 640;
  o.fwhm_px = 1.8;
  o.read_noise_e = 150;
  o.gain_e_per_adu = 100;
  o.bias_adu = 0;
  o.format = image::PixelFormat::kUint8;
  o.seed = seed;
  return o;
}

image::RenderOptions NoisyCamera(int width_px, int height_px, double fwhm_px, uint64_t seed) {
  image::RenderOptions o;
  o.width_px = width_px;
  o.height_px = height_px;
  o.fwhm_px = fwhm_px;
  o.sky_e_per_px = 50;
  o.read_noise_e = 8;
  o.gain_e_per_adu = 1.0;
  o.bias_adu = 100;
  o.full_well_e = 60000;
  o.seed = seed;
  return o;
}

int Nearest(const std::vector<Detection>& detections, double x_px, double y_px, double max_distance_px) {
  int best = -1;
  double best_distance = max_distance_px;
  for (size_t i = 0; i < detections.size(); ++i) {
    const double d = std::hypot(detections[i].x_px - x_px, detections[i].y_px - y_px);
    if (d < best_distance) {
      best_distance = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

}  // namespace starcal::detect::testing
