#include "starcal/detect/peaks.h"

#include <algorithm>
#include <cmath>

namespace starcal::detect {

double BoxSum(const image::Image& image, int x, int y) {
  if (image.is_integer()) {  // exact integer sum, the same value as the generic loop below
    int s = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      const uint16_t* row = image.u16_row(y + dy);
      s += row[x - 1] + row[x] + row[x + 1];
    }
    return s;
  }
  double s = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) s += image.at(x + dx, y + dy);
  return s;
}

// Peaks of one component: local maxima of the box sum that stand out from the path to the
// brightest peak by more than `prominence_sigma` box-sum noise (and 5% of their height).
void ComponentPeaks(const image::Image& image, const BackgroundMap& background, const Component& c,
                    double threshold_sigma, std::vector<Peak>* peaks) {
  if (c.pixel_count < 9 || c.pixel_count > 4000) {
    peaks->push_back({c.peak_x, c.peak_y, false});
    return;
  }
  const double cx = 0.5 * (c.x_min + c.x_max), cy = 0.5 * (c.y_min + c.y_max);
  const double level9 = 9.0 * background.LevelAt(cx, cy), noise3 = 3.0 * background.NoiseAt(cx, cy);
  const int w = c.x_max - c.x_min + 1, h = c.y_max - c.y_min + 1;
  std::vector<double> sum(w * h);
  for (int y = c.y_min; y <= c.y_max; ++y)
    for (int x = c.x_min; x <= c.x_max; ++x) sum[(y - c.y_min) * w + (x - c.x_min)] = BoxSum(image, x, y) - level9;
  auto at = [&](int x, int y) { return sum[(y - c.y_min) * w + (x - c.x_min)]; };
  const double threshold = threshold_sigma * noise3;
  std::vector<Peak> found;
  for (int y = c.y_min + 1; y < c.y_max; ++y)
    for (int x = c.x_min + 1; x < c.x_max; ++x) {
      const double v = at(x, y);
      if (v <= threshold) continue;
      bool maximum = true;
      for (int dy = -1; dy <= 1 && maximum; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const double u = at(x + dx, y + dy);
          if (u > v || (u == v && (dy < 0 || (dy == 0 && dx < 0)))) { maximum = false; break; }
        }
      if (maximum) found.push_back({x, y, false});
    }
  const Peak main{c.peak_x, c.peak_y, false};
  std::vector<Peak> kept{main};
  for (const Peak& p : found) {
    if (std::abs(p.x - main.x) <= 1 && std::abs(p.y - main.y) <= 1) continue;
    const int steps = std::max(std::abs(p.x - main.x), std::abs(p.y - main.y));
    double lowest = at(p.x, p.y);
    for (int s = 1; s < steps; ++s) {
      const int x = static_cast<int>(std::lround(p.x + (main.x - p.x) * double(s) / steps));
      const int y = static_cast<int>(std::lround(p.y + (main.y - p.y) * double(s) / steps));
      lowest = std::min(lowest, at(x, y));
    }
    const double prominence = at(p.x, p.y) - lowest;
    if (prominence > std::max(3.0 * noise3, 0.05 * at(p.x, p.y))) kept.push_back(p);
  }
  const bool blended = kept.size() > 1;
  const int group = static_cast<int>(peaks->size());
  for (Peak& p : kept) {
    p.blended = blended;
    p.group = blended ? group : -1;
    peaks->push_back(p);
  }
}

// Asks the memory system for the pixels of rows [y0, y1] x columns [x0, x1] (clamped to the
// image): star windows are scattered over a frame far larger than the caches, so each is
// fetched from memory; requested a few stars ahead, the fetches overlap the work.
void Prefetch(const image::Image& image, int x0, int x1, int y0, int y1) {
  x0 = std::max(0, x0);
  y0 = std::max(0, y0);
  x1 = std::min(image.width_px() - 1, x1);
  y1 = std::min(image.height_px() - 1, y1);
  if (x0 > x1) return;
  const size_t pixel_bytes = image.is_integer() ? sizeof(uint16_t) : sizeof(float);
  for (int y = y0; y <= y1; ++y) {
    const char* row = image.is_integer() ? reinterpret_cast<const char*>(image.u16_row(y))
                                         : reinterpret_cast<const char*>(image.f32_row(y));
    for (size_t offset = x0 * pixel_bytes; offset <= x1 * pixel_bytes; offset += 64) __builtin_prefetch(row + offset);
    __builtin_prefetch(row + x1 * pixel_bytes);
  }
}

// Brightest pixel in the 3x3 neighbourhood of (x, y), inside the image.
void BrightestNear(const image::Image& image, int* x, int* y) {
  int bx = *x, by = *y;
  double best = image.at(bx, by);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int u = *x + dx, v = *y + dy;
      if (u < 0 || v < 0 || u >= image.width_px() || v >= image.height_px()) continue;
      if (image.at(u, v) > best) { best = image.at(u, v); bx = u; by = v; }
    }
  *x = bx;
  *y = by;
}

}  // namespace starcal::detect
