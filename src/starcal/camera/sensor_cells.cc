#include "starcal/camera/sensor_cells.h"

#include <climits>
#include <cmath>

namespace starcal::camera {

int SensorCellAlongAxis(double px, int size_px, int cells) {
  const double c = std::floor((px + 0.5) * cells / size_px);
  if (!(c > INT_MIN && c < INT_MAX)) return c > 0 ? INT_MAX : INT_MIN;  // NaN -> INT_MIN
  return static_cast<int>(c);
}

double SensorCellCentrePx(int cell, int size_px, int cells) {
  return -0.5 + (cell + 0.5) * static_cast<double>(size_px) / cells;
}

}  // namespace starcal::camera
