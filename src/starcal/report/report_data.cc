#include "starcal/report/report_data.h"

#include <algorithm>
#include <cmath>

#include "starcal/camera/sensor_cells.h"
#include "starcal/core/error.h"

namespace starcal::report {

bool CellGrid::IsValid(std::string* error) const {
  if (width_px <= 0 || height_px <= 0) {
    *error = "sensor size must be positive";
    return false;
  }
  if (cells_x <= 0 || cells_y <= 0 || cells_x > width_px || cells_y > height_px) {
    *error = "cell counts must be between 1 and the sensor size";
    return false;
  }
  return true;
}

int CellGrid::CellColumn(double x_px) const {
  return std::clamp(camera::SensorCellAlongAxis(x_px, width_px, cells_x), 0, cells_x - 1);
}

int CellGrid::CellRow(double y_px) const {
  return std::clamp(camera::SensorCellAlongAxis(y_px, height_px, cells_y), 0, cells_y - 1);
}

int CellGrid::CellIndex(const Eigen::Vector2d& px) const {
  return CellRow(px.y()) * cells_x + CellColumn(px.x());
}

Eigen::Vector2d CellGrid::CellCentrePx(int column, int row) const {
  return {camera::SensorCellCentrePx(column, width_px, cells_x), camera::SensorCellCentrePx(row, height_px, cells_y)};
}

namespace {
void CheckGrid(const CellGrid& grid) {
  std::string error;
  if (!grid.IsValid(&error)) throw OptionsError("report cell grid: " + error);
}
}  // namespace

FillMap ComputeFillMap(const std::vector<Eigen::Vector2d>& stars_px, const CellGrid& grid) {
  CheckGrid(grid);
  FillMap map;
  map.grid = grid;
  map.counts.assign(grid.num_cells(), 0);
  for (const auto& p : stars_px)
    if (std::isfinite(p.x()) && std::isfinite(p.y())) ++map.counts[grid.CellIndex(p)];
  map.occupied_cells = static_cast<int>(std::count_if(map.counts.begin(), map.counts.end(),
                                                      [](int n) { return n > 0; }));
  map.fill_coefficient = static_cast<double>(map.occupied_cells) / grid.num_cells();
  return map;
}

BinnedVectors BinVectors(const std::vector<Eigen::Vector2d>& stars_px,
                         const std::vector<Eigen::Vector2d>& residuals_um, const CellGrid& grid) {
  CheckGrid(grid);
  if (stars_px.size() != residuals_um.size())
    throw OptionsError("BinVectors: positions and residuals differ in number");
  BinnedVectors b;
  b.grid = grid;
  b.counts.assign(grid.num_cells(), 0);
  b.mean_um.assign(grid.num_cells(), Eigen::Vector2d::Zero());
  for (size_t i = 0; i < stars_px.size(); ++i) {
    if (!stars_px[i].allFinite() || !residuals_um[i].allFinite()) continue;
    const int c = grid.CellIndex(stars_px[i]);
    ++b.counts[c];
    b.mean_um[c] += residuals_um[i];
  }
  for (int c = 0; c < grid.num_cells(); ++c)
    if (b.counts[c] > 0) b.mean_um[c] /= b.counts[c];
  return b;
}

double ResidualRmsPerAxisUm(const std::vector<Eigen::Vector2d>& residuals_um) {
  double ss = 0;
  size_t n = 0;
  for (const auto& r : residuals_um) {
    if (!r.allFinite()) continue;
    ss += r.squaredNorm();
    ++n;
  }
  return n ? std::sqrt(ss / (2.0 * n)) : NAN;
}

DistortionSurface EvaluateDistortion(const camera::CameraModel& camera, int cols, int rows) {
  if (cols < 2 || rows < 2) throw OptionsError("EvaluateDistortion: need at least 2 x 2 points");
  DistortionSurface s;
  const auto& sensor = camera.sensor;
  for (int c = 0; c < cols; ++c) s.x_px.push_back((sensor.width_px - 1.0) * c / (cols - 1));
  for (int r = 0; r < rows; ++r) s.y_px.push_back((sensor.height_px - 1.0) * r / (rows - 1));
  s.dx_um.assign(rows, std::vector<double>(cols));
  s.dy_um.assign(rows, std::vector<double>(cols));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector2d d_um =
          camera.DistortionMm(sensor.SensorMmFromPixel({s.x_px[c], s.y_px[r]})) * 1e3;
      s.dx_um[r][c] = d_um.x();
      s.dy_um[r][c] = d_um.y();
      s.max_abs_um = std::max(s.max_abs_um, d_um.norm());
    }
  return s;
}

std::map<double, double> RmsPerAxisByKey(const std::vector<double>& keys,
                                         const std::vector<Eigen::Vector2d>& residuals_um) {
  if (keys.size() != residuals_um.size())
    throw OptionsError("RmsPerAxisByKey: keys and residuals differ in number");
  std::map<double, std::vector<Eigen::Vector2d>> groups;
  for (size_t i = 0; i < keys.size(); ++i) groups[keys[i]].push_back(residuals_um[i]);
  std::map<double, double> out;
  for (const auto& [k, v] : groups) out[k] = ResidualRmsPerAxisUm(v);
  return out;
}

}  // namespace starcal::report

namespace starcal::report {

LineFit FitLine(const std::vector<double>& x, const std::vector<double>& y) {
  LineFit fit;
  double sx = 0, sy = 0;
  int n = 0;
  for (size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) sx += x[i], sy += y[i], ++n;
  fit.n = n;
  if (n < 3) return fit;
  const double mx = sx / n, my = sy / n;
  double sxx = 0, syy = 0, sxy = 0;
  for (size_t i = 0; i < x.size() && i < y.size(); ++i)
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      sxx += (x[i] - mx) * (x[i] - mx);
      syy += (y[i] - my) * (y[i] - my);
      sxy += (x[i] - mx) * (y[i] - my);
    }
  if (!(sxx > 0)) return fit;
  fit.slope = sxy / sxx;
  fit.intercept = my - fit.slope * mx;
  fit.correlation = syy > 0 ? sxy / std::sqrt(sxx * syy) : NAN;
  const double residual_ss = std::max(0.0, syy - fit.slope * sxy);
  fit.sigma_slope = std::sqrt(residual_ss / (n - 2) / sxx);
  return fit;
}

}  // namespace starcal::report
