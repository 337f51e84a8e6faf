#include "starcal/detect/outliers.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace starcal::detect {
namespace {

// Fractions of a unit 1-D Gaussian (centre c, width s) in the pixels first .. first + count - 1.
void PixelFractions(int first, int count, double c, double s, std::vector<double>* out) {
  out->resize(count);
  const double scale = 1.0 / (std::sqrt(2.0) * s);
  double lower = std::erf((first - 0.5 - c) * scale);
  for (int i = 0; i < count; ++i) {
    const double upper = std::erf((first + i + 0.5 - c) * scale);
    (*out)[i] = 0.5 * (upper - lower);
    lower = upper;
  }
}

}  // namespace

int MaskOutlierPixels(const Centroid& fit, double k_sigma, double relative, StarWindow* w,
                      std::vector<PixelXY>* masked_pixels) {
  if (!fit.ok || !(fit.psf_sigma_px > 0)) return 0;
  std::vector<double> gx, gy;
  PixelFractions(w->x0, w->width, fit.x_px, fit.psf_sigma_px, &gx);
  PixelFractions(w->y0, w->height, fit.y_px, fit.psf_sigma_px, &gy);
  const double noise2 = w->noise_adu * w->noise_adu;
  const double inv_gain = w->gain_e_per_adu > 0 ? 1.0 / w->gain_e_per_adu : 0.0;
  int masked = 0;
  for (int yi = 0; yi < w->height; ++yi)
    for (int xi = 0; xi < w->width; ++xi) {
      const int k = yi * w->width + xi;
      if (!w->usable[k]) continue;
      const double star = std::max(0.0, fit.flux_adu * gx[xi] * gy[yi]);
      const double excess = w->value_adu[k] - (fit.background_adu + star);
      if (excess > k_sigma * std::sqrt(noise2 + star * inv_gain) && excess > relative * star) {
        w->usable[k] = 0;
        ++masked;
        if (masked_pixels != nullptr) masked_pixels->push_back({w->x0 + xi, w->y0 + yi});
      }
    }
  return masked;
}

void CompleteWithModel(const Centroid& fit, const std::vector<char>& keep_out, StarWindow* w) {
  if (!fit.ok || !(fit.psf_sigma_px > 0)) return;
  std::vector<double> gx, gy;
  PixelFractions(w->x0, w->width, fit.x_px, fit.psf_sigma_px, &gx);
  PixelFractions(w->y0, w->height, fit.y_px, fit.psf_sigma_px, &gy);
  for (int yi = 0; yi < w->height; ++yi)
    for (int xi = 0; xi < w->width; ++xi) {
      const int k = yi * w->width + xi;
      if (w->usable[k] || (!keep_out.empty() && keep_out[k])) continue;
      w->value_adu[k] = fit.background_adu + fit.flux_adu * gx[xi] * gy[yi];
      w->usable[k] = 1;
    }
}

SharpPixelTest SharpPixelTest::ForPsfSigma(double min_sigma_px, double k_sigma, double saturation_adu) {
  SharpPixelTest t;
  t.rho = std::exp(-1.0 / (2.0 * (min_sigma_px * min_sigma_px + 1.0 / 12.0)));
  t.k_sigma = k_sigma;
  t.saturation_adu = saturation_adu;
  return t;
}

bool SharpPixelTest::IsSharp(const image::Image& image, int x, int y, double level_adu, double noise_adu,
                             double inv_gain) const {
  const double v = image.at(x, y);
  if (saturation_adu > 0 && v >= saturation_adu - 0.5) return false;
  const double e = v - level_adu;
  const double noise2 = noise_adu * noise_adu;
  // rho e - m can exceed k sigma only where rho e does (m >= 0 up to noise).
  if (!(rho * e > k_sigma * noise_adu * 0.7)) return false;
  const int width = image.width_px(), height = image.height_px();
  // The difference's variance: rho^2 var(e) + var(m), each pixel noise^2 + excess / gain.
  auto sharp_along = [&](double a, double b) {
    const double m = 0.5 * (a + b) - level_adu;
    const double var = rho * rho * (noise2 + std::max(0.0, e) * inv_gain) +
                       0.25 * (2.0 * noise2 + std::max(0.0, a - level_adu) * inv_gain +
                               std::max(0.0, b - level_adu) * inv_gain);
    return rho * e - m > k_sigma * std::sqrt(var);
  };
  if (x > 0 && x < width - 1 && sharp_along(image.at(x - 1, y), image.at(x + 1, y))) return true;
  if (y > 0 && y < height - 1 && sharp_along(image.at(x, y - 1), image.at(x, y + 1))) return true;
  return false;
}

bool SharpPixelTest::EveryNeighbourPsfLike(const image::Image& image, int x, int y, double level_adu,
                                           double noise_adu, double inv_gain, int skip_x, int skip_y) const {
  const double e = image.at(x, y) - level_adu;
  const double noise2 = noise_adu * noise_adu;
  const int offsets[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (const auto& o : offsets) {
    const int u = x + o[0], v = y + o[1];
    if (u < 0 || v < 0 || u >= image.width_px() || v >= image.height_px() || (u == skip_x && v == skip_y)) continue;
    const double n = image.at(u, v) - level_adu;
    const double var = rho * rho * (noise2 + std::max(0.0, e) * inv_gain) + noise2 + std::max(0.0, n) * inv_gain;
    if (rho * e - n > k_sigma * std::sqrt(var)) return false;
  }
  return true;
}

int MaskSharpPixels(const image::Image& image, const SharpPixelTest& test, double level_adu, StarWindow* w,
                    std::vector<PixelXY>* masked) {
  const double inv_gain = w->gain_e_per_adu > 0 ? 1.0 / w->gain_e_per_adu : 0.0;
  const double noise2 = w->noise_adu * w->noise_adu;
  std::vector<char> sharp(w->usable.size(), 0);
  // Round 1: the test as it is. Later rounds (L.A.Cosmic-like): a pixel beside one found sharp
  // is judged along that axis by its other neighbour alone, so that the second pixel of a track
  // two pixels wide is found once the first is.
  auto excess = [&](int x, int y) { return image.at(x, y) - level_adu; };
  auto is_sharp_at = [&](int x, int y) -> int {  // window coordinates of a sharp pixel: 1, else 0
    const int xi = x - w->x0, yi = y - w->y0;
    return xi >= 0 && yi >= 0 && xi < w->width && yi < w->height && sharp[yi * w->width + xi];
  };
  int count = 0;
  for (int round = 0; round < 4; ++round) {
    std::vector<int> found;
    for (int yi = 0; yi < w->height; ++yi)
      for (int xi = 0; xi < w->width; ++xi) {
        const int k = yi * w->width + xi;
        if (!w->usable[k] || sharp[k]) continue;
        const int x = w->x0 + xi, y = w->y0 + yi;
        bool is_sharp = false;
        if (round == 0) {
          is_sharp = test.IsSharp(image, x, y, level_adu, w->noise_adu, inv_gain);
        } else {
          const double v = image.at(x, y);
          if (test.saturation_adu > 0 && v >= test.saturation_adu - 0.5) continue;
          const double e = v - level_adu;
          const int axes[2][2] = {{1, 0}, {0, 1}};
          for (const auto& a : axes) {
            const int ux = x - a[0], uy = y - a[1], vx = x + a[0], vy = y + a[1];
            if (ux < 0 || uy < 0 || vx >= image.width_px() || vy >= image.height_px()) continue;
            const int s_u = is_sharp_at(ux, uy), s_v = is_sharp_at(vx, vy);
            if (s_u + s_v != 1) continue;  // only beside exactly one sharp pixel along this axis
            const double other = s_u ? excess(vx, vy) : excess(ux, uy);
            const double var = test.rho * test.rho * (noise2 + std::max(0.0, e) * inv_gain) + noise2 +
                               std::max(0.0, other) * inv_gain;
            if (test.rho * e - other > test.k_sigma * std::sqrt(var)) is_sharp = true;
          }
        }
        if (is_sharp) found.push_back(k);
      }
    if (found.empty()) break;
    for (const int k : found) {
      sharp[k] = 1;
      w->usable[k] = 0;
      ++count;
      if (masked != nullptr) masked->push_back({w->x0 + k % w->width, w->y0 + k / w->width});
    }
  }
  return count;
}

bool StarBesideHotPixel(const image::Image& image, int hot_x, int hot_y, int radius_px, double level_adu,
                        double min_excess_adu, double neighbour_ratio, int* star_x, int* star_y,
                        const SharpPixelTest* sharp, double noise_adu, double inv_gain) {
  const int width = image.width_px(), height = image.height_px();
  double best = min_excess_adu;
  bool found = false;
  for (int y = std::max(1, hot_y - radius_px); y <= std::min(height - 2, hot_y + radius_px); ++y)
    for (int x = std::max(1, hot_x - radius_px); x <= std::min(width - 2, hot_x + radius_px); ++x) {
      if (x == hot_x && y == hot_y) continue;
      const double excess = image.at(x, y) - level_adu;
      if (!(excess > best)) continue;
      double neighbours = 0;
      int count = 0;
      const int offsets[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
      for (const auto& o : offsets) {
        const int u = x + o[0], v = y + o[1];
        if (u == hot_x && v == hot_y) continue;
        neighbours += image.at(u, v) - level_adu;
        ++count;
      }
      if (neighbours / count < neighbour_ratio * excess) continue;
      if (sharp != nullptr && !sharp->EveryNeighbourPsfLike(image, x, y, level_adu, noise_adu, inv_gain, hot_x, hot_y))
        continue;
      best = excess;
      *star_x = x;
      *star_y = y;
      found = true;
    }
  return found;
}

}  // namespace starcal::detect
