#pragma once
// Data preparation of the HTML report (SPEC section 7), independent of any plotting: field
// fill K_f on a cell grid (paper eq. 2), binned mean residual vectors, residual RMS, and the
// distortion surfaces of a camera model on a pixel grid. Pixel coordinates are SPEC section 3
// (0-based column, row); residuals are sensor micrometres.
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "starcal/camera/camera_model.h"

namespace starcal::report {

// The sensor split into cells_x x cells_y equal cells (the paper's 20 x 20 grid).
struct CellGrid {
  int width_px = 0, height_px = 0;  // sensor size W, H
  int cells_x = 20, cells_y = 20;   // number of cells across and down

  // True when the sizes and cell counts are positive; else fills *error.
  bool IsValid(std::string* error) const;
  // Cell column/row of a pixel position (camera/sensor_cells.h, the K_f rule), clamped to the grid.
  int CellColumn(double x_px) const;
  int CellRow(double y_px) const;
  // Row-major cell index (row * cells_x + column).
  int CellIndex(const Eigen::Vector2d& px) const;
  // Pixel position of the centre of a cell.
  Eigen::Vector2d CellCentrePx(int column, int row) const;
  int num_cells() const { return cells_x * cells_y; }
};

// Star counts per cell and the fill coefficient K_f = N_s / N_f (cells with >= 1 star over all
// cells).
struct FillMap {
  CellGrid grid;
  std::vector<int> counts;  // row-major, grid.num_cells() entries
  int occupied_cells = 0;   // N_s
  double fill_coefficient = 0;  // K_f
};

// Fill map of a set of star positions (px). Throws OptionsError for an invalid grid.
FillMap ComputeFillMap(const std::vector<Eigen::Vector2d>& stars_px, const CellGrid& grid);

// Mean residual vector per cell (um) of the stars falling in it; cells without stars have
// count 0 and a zero mean.
struct BinnedVectors {
  CellGrid grid;
  std::vector<int> counts;                // row-major
  std::vector<Eigen::Vector2d> mean_um;   // row-major
};

// Bins residual vectors (um) by the cell of their star position (px). Sizes must agree.
BinnedVectors BinVectors(const std::vector<Eigen::Vector2d>& stars_px,
                         const std::vector<Eigen::Vector2d>& residuals_um, const CellGrid& grid);

// Residual RMS per axis, sqrt(sum(dx^2 + dy^2) / (2 n)) (um): the convention of the
// calibration's residual_rms_um. NaN for no residuals.
double ResidualRmsPerAxisUm(const std::vector<Eigen::Vector2d>& residuals_um);

// Distortion D of a camera model on a regular pixel grid from corner pixel to corner pixel.
struct DistortionSurface {
  std::vector<double> x_px, y_px;           // grid columns and rows
  std::vector<std::vector<double>> dx_um;   // [row][column]
  std::vector<std::vector<double>> dy_um;
  double max_abs_um = 0;                    // max |D| over the grid
};

// Evaluates camera.DistortionMm at cols x rows pixel positions (cols, rows >= 2).
DistortionSurface EvaluateDistortion(const camera::CameraModel& camera, int cols, int rows);

// Values grouped by a key, in key order, with their RMS-per-axis: used for the per-exposure
// statistics. Each group holds the residuals of every star of the frames with that key.
std::map<double, double> RmsPerAxisByKey(const std::vector<double>& keys,
                                         const std::vector<Eigen::Vector2d>& residuals_um);

}  // namespace starcal::report

namespace starcal::report {

// Least-squares line y = intercept + slope * x with the correlation coefficient r and the
// 1-sigma of the slope from the scatter about the line. n < 3 or constant x gives NaNs.
struct LineFit {
  double slope = NAN, intercept = NAN, correlation = NAN, sigma_slope = NAN;
  int n = 0;
};
LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace starcal::report
