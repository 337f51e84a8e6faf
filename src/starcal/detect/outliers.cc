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

bool StarBesideHotPixel(const image::Image& image, int hot_x, int hot_y, int radius_px, double level_adu,
                        double min_excess_adu, double neighbour_ratio, int* star_x, int* star_y) {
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
      best = excess;
      *star_x = x;
      *star_y = y;
      found = true;
    }
  return found;
}

}  // namespace starcal::detect
