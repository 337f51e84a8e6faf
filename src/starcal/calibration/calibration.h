#pragma once
// starcal::Calibration: a calibrated camera as calibration.json holds it, applied. One object
// evaluates the whole model, without Ceres and without the fitting modules:
//   - the camera of SPEC eq. (1) (principal point, focal length, distortion), camera/;
//   - the temperature law f(T), u0(T), v0(T) of one sensor (temperature_law.h; clamped to the
//     calibrated range);
//   - the colour term of a star's spectral class (colour_term.h);
//   - the pixel-phase correction of centroids measured by the calibration's own chain
//     (pixel_phase.h), and the refraction estimated from the stars (refraction.h), the ground
//     models that `starcal attitude` applies to frames of the same night.
// `starcal map`, `export`, `attitude`, the report and the Python module all use it.
//
// Domain: pixels within the sensor extended by kDomainMarginFraction of its size on each side,
// directions with Z > 0 whose pixel lies in that domain. Anything else (non-finite values,
// behind the camera, far outside the field) throws DomainError: the model is never
// extrapolated silently.
#include <map>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "starcal/calibration/colour_term.h"
#include "starcal/calibration/ground_models.h"
#include "starcal/calibration/temperature_law.h"
#include "starcal/camera/camera_model.h"
#include "starcal/core/error.h"

namespace starcal {

// The conditions of one observation the applied model depends on. Empty = the reference camera.
struct Conditions {
  // Temperature (C) of the temperature law's own sensor.
  std::optional<double> temperature_c;
  // Temperatures (C) by sensor name; the law's sensor is taken from it (it must be there).
  // Give either this or temperature_c.
  std::map<std::string, double> temperatures_c;
  // Spectral class of the star ('B', 'A', 'F', 'G', 'K', 'M'): the colour term of that class.
  std::optional<char> spectral_class;
  // The pixels are centroids measured like the calibration's own (same detector and centroider):
  // correct them by its pixel-phase block (DirectionFromPixel), or give such centroids
  // (PixelFromDirection).
  bool pixel_phase = false;
};

// 1-sigma of the reference camera's parameters (calibration.json `uncertainty`).
struct CalibrationUncertainty {
  bool known = false;                 // false: the file has no uncertainty block
  double principal_point_x_px = 0.0;  // 1-sigma of x0 (px)
  double principal_point_y_px = 0.0;  // 1-sigma of y0 (px)
  double focal_length_um = 0.0;       // 1-sigma of f (um)
};

class Calibration {
 public:
  // Fraction of the sensor's width/height beyond each edge still inside the model's domain.
  static constexpr double kDomainMarginFraction = 0.1;

  // Reads a calibration.json. Throws InputError("<path>", "<problem>") naming the key.
  static Calibration Load(const std::string& path);
  // From a parsed calibration.json; `source` names it in errors.
  static Calibration FromJson(const nlohmann::json& calibration, const std::string& source);
  // A calibration of one camera with no temperature law, colour term or ground models.
  explicit Calibration(const camera::CameraModel& camera, const std::string& source = "camera");

  // Unit direction (camera frame: +Z boresight, +X columns, +Y rows; +X along decreasing
  // columns for a flipped readout parity, sensor_geometry.h) of a measured pixel position (px,
  // 0-based, SPEC section 3). Throws DomainError outside the domain,
  // InputError(source, ...) for conditions the calibration has no model for, OptionsError for
  // a non-finite temperature.
  Eigen::Vector3d DirectionFromPixel(const Eigen::Vector2d& pixel_px, const Conditions& conditions = {}) const;
  // The pixel (px) where a direction (camera frame, any length) is measured; the inverse of
  // DirectionFromPixel to 1e-9 px. Throws like DirectionFromPixel.
  Eigen::Vector2d PixelFromDirection(const Eigen::Vector3d& direction_cam, const Conditions& conditions = {}) const;
  // The camera model under `conditions` (temperature law and colour term applied; the pixel
  // phase is not part of the camera).
  camera::CameraModel CameraFor(const Conditions& conditions) const;
  // True when the temperature of `conditions` lies outside the law's valid range (the law is
  // then evaluated at the range's nearest end). False without a temperature.
  bool TemperatureClamped(const Conditions& conditions) const;

  // The reference camera (the top level of calibration.json).
  const camera::CameraModel& camera() const { return camera_; }
  const camera::SensorGeometry& sensor() const { return camera_.sensor; }
  double focal_length_mm() const { return camera_.focal_length_mm; }
  Eigen::Vector2d principal_point_px() const { return camera_.principal_point_px(); }
  const CalibrationUncertainty& uncertainty() const { return uncertainty_; }
  const TemperatureLaw& temperature_law() const { return temperature_law_; }
  const ColourTerm& colour_term() const { return colour_term_; }
  const GroundModels& ground_models() const { return ground_models_; }
  // The file (or name) the calibration came from, as errors name it.
  const std::string& source() const { return source_; }

 private:
  Calibration() = default;
  // The temperature (C) `conditions` give for the law's sensor, if any. Throws when a
  // temperature is given but the calibration has no law, or the law's sensor is missing.
  std::optional<double> TemperatureOf(const Conditions& conditions) const;
  const PixelPhaseCorrection& PixelPhaseFor(const Conditions& conditions) const;
  bool InDomain(const Eigen::Vector2d& pixel_px) const;

  camera::CameraModel camera_;
  CalibrationUncertainty uncertainty_;
  TemperatureLaw temperature_law_;
  ColourTerm colour_term_;
  GroundModels ground_models_;
  std::string source_;
};

}  // namespace starcal
