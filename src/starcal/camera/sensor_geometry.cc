#include "starcal/camera/sensor_geometry.h"

#include <cmath>

#include "starcal/core/error.h"

namespace starcal::camera {

Eigen::Vector2d SensorGeometry::CentrePx() const {
  return Eigen::Vector2d(0.5 * (width_px - 1), 0.5 * (height_px - 1));
}

Eigen::Vector2d SensorGeometry::SensorMmFromPixel(const Eigen::Vector2d& px) const {
  Eigen::Vector2d mm = (px - CentrePx()) * pixel_pitch_mm();
  mm.x() *= ColumnSign();
  return mm;
}

Eigen::Vector2d SensorGeometry::PixelFromSensorMm(const Eigen::Vector2d& sensor_mm) const {
  Eigen::Vector2d offset_px = sensor_mm / pixel_pitch_mm();
  offset_px.x() *= ColumnSign();
  return offset_px + CentrePx();
}

double SensorGeometry::NormalisationRadiusMm() const {
  return 0.5 * pixel_pitch_mm() *
         std::sqrt(static_cast<double>(width_px) * width_px +
                   static_cast<double>(height_px) * height_px);
}

Eigen::Vector2d SensorGeometry::HalfExtentMm() const {
  return 0.5 * pixel_pitch_mm() * Eigen::Vector2d(width_px, height_px);
}

bool SensorGeometry::IsValid(std::string* error) const {
  std::string problem;
  if (width_px < 1 || height_px < 1) {
    problem = "sensor size must be at least 1 x 1 px, got " + std::to_string(width_px) + " x " +
              std::to_string(height_px);
  } else if (!(pixel_pitch_um > 0.0) || !std::isfinite(pixel_pitch_um)) {
    problem = "pixel pitch must be a positive number of um, got " + std::to_string(pixel_pitch_um);
  } else if (parity != Parity::kNormal && parity != Parity::kFlipped) {
    problem = "sensor parity must be normal or flipped (auto is resolved by identification)";
  }
  if (problem.empty()) return true;
  if (error != nullptr) *error = problem;
  return false;
}

std::vector<Eigen::Vector2d> PixelGridPx(const SensorGeometry& sensor, int cols, int rows) {
  if (cols < 2 || rows < 2) {
    throw OptionsError("pixel grid needs at least 2 x 2 points, got " + std::to_string(cols) +
                       " x " + std::to_string(rows));
  }
  std::vector<Eigen::Vector2d> grid;
  grid.reserve(static_cast<size_t>(cols) * rows);
  const double step_x = (sensor.width_px - 1) / static_cast<double>(cols - 1);
  const double step_y = (sensor.height_px - 1) / static_cast<double>(rows - 1);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) grid.emplace_back(c * step_x, r * step_y);
  }
  return grid;
}

}  // namespace starcal::camera
