#pragma once
// Tiled, sigma-clipped background and noise maps with bilinear interpolation between tile
// centres (SExtractor-like; the clipping and 3x3 median filtering of the tile grid are the
// standard recipe, Bertin & Arnouts 1996).
#include <vector>

#include "starcal/image/image.h"

namespace starcal::detect {

struct ClippedGaussianFit;

class BackgroundMap {
 public:
  // Estimates the maps from `image`: per tile of tile_px x tile_px, ~400 sampled pixels,
  // clipped at clip_sigma around the median until stable (level = clipped mean, noise = clipped
  // std corrected for the truncation); outlying tiles of the grid are median-filtered 3x3.
  // Pixels >= saturation_adu are left out and counted.
  BackgroundMap(const image::Image& image, int tile_px, double clip_sigma, double saturation_adu);

  // Background level (ADU) and per-pixel noise (ADU, 1 sigma) at pixel (x, y).
  double LevelAt(double x_px, double y_px) const { return Interpolate(level_, x_px, y_px); }
  double NoiseAt(double x_px, double y_px) const { return Interpolate(noise_, x_px, y_px); }

  // Row y of level_weight * level + noise_weight * noise, for every column, in `out`.
  void Row(int y, float level_weight, float noise_weight, float* out) const;

  // Rows [*first_row, *last_row] around row y over which the maps are linear in y (between two
  // rows of tile centres), so any combination of them lies between its values at the two ends.
  void LinearRowRange(int y, int* first_row, int* last_row) const {
    int j0, j1;
    RowInterval(y, &j0, &j1, first_row, last_row);
  }

  double median_level_adu() const { return median_level_; }
  double median_noise_adu() const { return median_noise_; }
  double saturated_fraction() const { return saturated_fraction_; }
  // The noise model of integer data clipped at zero or quantised (noise < 2 ADU): the
  // censored, quantised Gaussian of detect/clipped_noise.h, fitted per tile where it applies.
  // Its tiles' level is the expected stored value E[q], their noise sqrt(sigma^2 + 1/12).
  // Fraction of the tiles fitted with it, and medians over all tiles of the latent Gaussian's
  // level and sigma (ADU; plain tiles: the clipped mean and std) and of the model's fraction
  // of background pixels stored as 0.
  double clipped_model_tile_fraction() const { return clipped_model_tile_fraction_; }
  double median_latent_level_adu() const { return median_latent_level_; }
  double median_latent_sigma_adu() const { return median_latent_sigma_; }
  double median_clipped_fraction() const { return median_clipped_fraction_; }

 private:
  friend class CombinedRows;
  // Grid-row interval holding y: rows [row_start, row_end] are interpolated between grid rows
  // j0 and j1 = j0 + 1 (j1 == j0 where the map is constant in y).
  void RowInterval(int y, int* j0, int* j1, int* row_start, int* row_end) const;
  double Interpolate(const std::vector<float>& grid, double x_px, double y_px) const;
  // Index i0 and weight t of coordinate v between tile centres c[i0] and c[i0 + 1].
  static void GridCoordinate(const std::vector<double>& centres, double v, int* i0, double* t);
  // Tile `tile` takes the clipped model's level and noise (defined in clipped_noise.cc).
  void ApplyClippedFit(const ClippedGaussianFit& fit, int tile);
  // The medians of the noise model over the valid tiles (defined in clipped_noise.cc).
  void SummariseNoiseModel(const std::vector<char>& valid);

  int width_ = 0, height_ = 0, tile_ = 0, nx_ = 0, ny_ = 0;
  std::vector<double> centre_x_, centre_y_;       // tile centres (px)
  std::vector<float> level_, noise_;              // ny_ x nx_ grids
  std::vector<int> column_tile_;                  // per column: grid column at or left of it
  std::vector<float> column_weight_;              // per column: weight of the next grid column
  double median_level_ = 0, median_noise_ = 0, saturated_fraction_ = 0;
  std::vector<float> latent_level_, latent_sigma_, clipped_;  // per tile, the noise model
  std::vector<char> model_tile_;                              // per tile: clipped model used
  double clipped_model_tile_fraction_ = 0, median_latent_level_ = 0, median_latent_sigma_ = 0;
  double median_clipped_fraction_ = 0;
};

// Rows of level_weight * level + noise_weight * noise for increasing y, one add per pixel
// (the bilinear map is linear in y between tile centres, so consecutive rows differ by a step).
class CombinedRows {
 public:
  CombinedRows(const BackgroundMap& map, float level_weight, float noise_weight);
  // Row y (y must not decrease between calls); valid until the next call.
  const float* Row(int y);

 private:
  void StartInterval(int y);
  const BackgroundMap& map_;
  float level_weight_, noise_weight_;
  int interval_end_ = -1, current_y_ = -1;
  std::vector<float> current_, step_;
};

}  // namespace starcal::detect
