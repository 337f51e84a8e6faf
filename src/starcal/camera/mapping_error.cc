#include "starcal/camera/mapping_error.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "starcal/core/error.h"
#include "starcal/core/rotation.h"

namespace starcal::camera {

bool MappingErrorOptions::IsValid(std::string* error) const {
  if (grid_cols >= 2 && grid_rows >= 2) return true;
  if (error != nullptr) *error = "mapping error grid must be at least 2 x 2";
  return false;
}

MappingErrorResult MappingError(const CameraModel& reference, const CameraModel& other,
                                const MappingErrorOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw OptionsError(error);
  if (!reference.IsValid(&error)) throw OptionsError("mapping error, reference model: " + error);
  if (!other.IsValid(&error)) throw OptionsError("mapping error, other model: " + error);
  if (reference.sensor.width_px != other.sensor.width_px ||
      reference.sensor.height_px != other.sensor.height_px) {
    throw OptionsError("mapping error: the two models have different sensor sizes");
  }
  if (reference.sensor.parity != other.sensor.parity)
    throw OptionsError("mapping error: the two models have different readout parities (no rotation maps one onto the other)");
  const std::vector<Eigen::Vector2d> grid =
      PixelGridPx(reference.sensor, options.grid_cols, options.grid_rows);
  std::vector<Eigen::Vector3d> reference_dirs, other_dirs;
  reference_dirs.reserve(grid.size());
  other_dirs.reserve(grid.size());
  for (const Eigen::Vector2d& px : grid) {
    reference_dirs.push_back(reference.DirectionFromPixel(px));
    other_dirs.push_back(other.DirectionFromPixel(px));
  }
  const Eigen::Matrix3d reference_from_other = BestRotation(other_dirs, reference_dirs);
  const double um_per_rad = reference.focal_length_mm * 1e3;
  double sum_sq = 0.0;
  MappingErrorResult result;
  for (size_t k = 0; k < grid.size(); ++k) {
    const double error_um =
        AngleBetween(reference_dirs[k], reference_from_other * other_dirs[k]) * um_per_rad;
    sum_sq += error_um * error_um;
    result.max_um = std::max(result.max_um, error_um);
  }
  result.rms_um = std::sqrt(sum_sq / grid.size());
  result.reference_from_other = Eigen::Quaterniond(reference_from_other).normalized();
  return result;
}

}  // namespace starcal::camera
