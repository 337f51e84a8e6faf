#include "starcal/calibration/calibration.h"

#include <cmath>

#include <fmt/format.h>

#include "starcal/calibration/calibration_schema.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/json_reader.h"

namespace starcal {
namespace {

std::string PixelText(const Eigen::Vector2d& p) { return fmt::format("({:.6g}, {:.6g})", p.x(), p.y()); }

CalibrationUncertainty UncertaintyFromJson(const nlohmann::json& calibration, const std::string& source) {
  CalibrationUncertainty u;
  namespace U = schema::uncertainty;
  if (!calibration.contains(U::kBlock)) return u;
  const JsonReader reader(source);
  const nlohmann::json& block = calibration[U::kBlock];
  auto sigma = [&](const char* key) {
    const double v = reader.Number(block, key, U::kBlock);
    if (!(v >= 0) || !std::isfinite(v)) reader.Fail(JsonReader::Join(U::kBlock, key), "must be a finite number >= 0");
    return v;
  };
  u.principal_point_x_px = sigma(U::kPrincipalPointXPx);
  u.principal_point_y_px = sigma(U::kPrincipalPointYPx);
  u.focal_length_um = sigma(U::kFocalLengthUm);
  u.known = true;
  return u;
}

}  // namespace

Calibration Calibration::Load(const std::string& path) { return FromJson(ReadJsonFile(path), path); }

Calibration Calibration::FromJson(const nlohmann::json& calibration, const std::string& source) {
  if (!calibration.is_object()) throw InputError(source, "is not a JSON object");
  Calibration c;
  c.source_ = source;
  c.camera_ = camera::CameraModelFromJson(calibration, source);
  c.uncertainty_ = UncertaintyFromJson(calibration, source);
  c.temperature_law_ = TemperatureLaw::FromJson(calibration.value(schema::temperature_model::kBlock, nlohmann::json()), source);
  c.colour_term_ = ColourTerm::FromJson(calibration.value(schema::colour_model::kBlock, nlohmann::json()), source);
  c.ground_models_ = GroundModelsFromJson(calibration, source);
  return c;
}

Calibration::Calibration(const camera::CameraModel& camera, const std::string& source)
    : camera_(camera), source_(source) {
  std::string error;
  if (!camera_.IsValid(&error)) throw InputError(source, error);
}

std::optional<double> Calibration::TemperatureOf(const Conditions& conditions) const {
  if (!conditions.temperature_c && conditions.temperatures_c.empty()) return std::nullopt;
  if (conditions.temperature_c && !conditions.temperatures_c.empty())
    throw OptionsError("give either one temperature or temperatures by sensor, not both");
  if (!temperature_law_.in_model)
    throw InputError(source_, "has no temperature model (temperature_model type none): a temperature cannot be applied");
  double t = 0;
  if (conditions.temperature_c) {
    t = *conditions.temperature_c;
  } else {
    const auto it = conditions.temperatures_c.find(temperature_law_.sensor);
    if (it == conditions.temperatures_c.end())
      throw OptionsError(fmt::format("the temperature model follows sensor {}, which the conditions do not give",
                                     temperature_law_.sensor));
    t = it->second;
  }
  if (!std::isfinite(t)) throw OptionsError("the temperature must be a finite number (C)");
  return t;
}

bool Calibration::TemperatureClamped(const Conditions& conditions) const {
  const std::optional<double> t = TemperatureOf(conditions);
  return t && temperature_law_.ClampC(*t) != *t;
}

camera::CameraModel Calibration::CameraFor(const Conditions& conditions) const {
  camera::CameraModel camera = camera_;
  if (const std::optional<double> t = TemperatureOf(conditions)) camera = temperature_law_.CameraAt(camera, *t);
  if (conditions.spectral_class) camera = colour_term_.CameraFor(camera, *conditions.spectral_class, source_);
  return camera;
}

const PixelPhaseCorrection& Calibration::PixelPhaseFor(const Conditions& conditions) const {
  static const PixelPhaseCorrection kNone;
  if (!conditions.pixel_phase) return kNone;
  if (!ground_models_.pixel_phase.estimated)
    throw InputError(source_, "has no pixel_phase block (calibrate --pixel-phase K writes one) for the pixel phase");
  return ground_models_.pixel_phase;
}

bool Calibration::InDomain(const Eigen::Vector2d& pixel_px) const {
  const double w = camera_.sensor.width_px, h = camera_.sensor.height_px;
  const double mx = kDomainMarginFraction * w, my = kDomainMarginFraction * h;
  return pixel_px.allFinite() && pixel_px.x() >= -0.5 - mx && pixel_px.x() <= w - 0.5 + mx &&
         pixel_px.y() >= -0.5 - my && pixel_px.y() <= h - 0.5 + my;
}

Eigen::Vector3d Calibration::DirectionFromPixel(const Eigen::Vector2d& pixel_px, const Conditions& conditions) const {
  if (!InDomain(pixel_px))
    throw DomainError(fmt::format("pixel {} lies outside the calibration's domain (the sensor {} x {} px and {:.0f}% "
                                  "beyond each edge)",
                                  PixelText(pixel_px), camera_.sensor.width_px, camera_.sensor.height_px,
                                  100 * kDomainMarginFraction));
  const camera::CameraModel camera = CameraFor(conditions);
  const Eigen::Vector3d direction = camera.DirectionFromPixel(PixelPhaseFor(conditions).CorrectPx(pixel_px));
  if (!direction.allFinite() || !(direction.z() > 0))
    throw DomainError(fmt::format("pixel {}: the calibrated model gives no direction in front of the camera",
                                  PixelText(pixel_px)));
  return direction;
}

Eigen::Vector2d Calibration::PixelFromDirection(const Eigen::Vector3d& direction_cam, const Conditions& conditions) const {
  const auto text = [&] {
    return fmt::format("direction ({:.6g}, {:.6g}, {:.6g})", direction_cam.x(), direction_cam.y(), direction_cam.z());
  };
  if (!direction_cam.allFinite() || !(direction_cam.norm() > 0))
    throw DomainError(text() + " is not a finite non-zero vector");
  if (!(direction_cam.z() > 0)) throw DomainError(text() + " points behind the camera (Z <= 0)");
  const camera::CameraModel camera = CameraFor(conditions);
  const std::optional<Eigen::Vector2d> pixel = camera.PixelFromDirection(direction_cam);
  if (!pixel || !InDomain(*pixel))
    throw DomainError(text() + " falls outside the calibration's domain (the sensor and " +
                      fmt::format("{:.0f}% beyond each edge)", 100 * kDomainMarginFraction));
  return PixelPhaseFor(conditions).MeasuredPx(*pixel);
}

}  // namespace starcal
