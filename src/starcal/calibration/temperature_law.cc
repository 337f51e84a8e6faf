#include "starcal/calibration/temperature_law.h"

#include <algorithm>
#include <cmath>

#include "starcal/calibration/calibration_schema.h"
#include "starcal/core/error.h"
#include "starcal/core/json_reader.h"

namespace starcal {
namespace {

namespace T = schema::temperature_model;
constexpr const char* kTemperatureBlock = T::kBlock;

std::vector<double> Coefficients(const JsonReader& reader, const nlohmann::json& block, const char* key) {
  const std::string path = JsonReader::Join(kTemperatureBlock, key);
  const std::vector<double> c = reader.NumberArray(reader.Get(block, key, kTemperatureBlock), T::kCoefficients, path);
  if (c.empty()) reader.Fail(JsonReader::Join(path, T::kCoefficients), "is empty");
  for (double v : c)
    if (!std::isfinite(v)) reader.Fail(JsonReader::Join(path, T::kCoefficients), "must be finite numbers");
  return c;
}

double Evaluate(const std::vector<double>& coefficients, double dt) {
  double value = 0, power = 1;
  for (double c : coefficients) {
    value += c * power;
    power *= dt;
  }
  return value;
}

}  // namespace

TemperatureLaw TemperatureLaw::FromJson(const nlohmann::json& block, const std::string& source) {
  const JsonReader reader(source);
  TemperatureLaw law;
  if (block.is_null()) return law;
  if (!block.is_object()) reader.Fail(kTemperatureBlock, "is not a JSON object");
  const std::string type = block.contains(T::kType) ? reader.String(block, T::kType, kTemperatureBlock) : T::kTypeNone;
  if (type == T::kTypeNone) return law;
  if (type != T::kTypePolynomial) reader.Fail(JsonReader::Join(kTemperatureBlock, T::kType), "'" + type + "' is not supported");
  law.in_model = true;
  law.sensor = reader.String(block, T::kSensor, kTemperatureBlock);
  law.reference_c = reader.Number(block, T::kReferenceTemperatureC, kTemperatureBlock);
  if (!std::isfinite(law.reference_c)) reader.Fail(JsonReader::Join(kTemperatureBlock, T::kReferenceTemperatureC), "must be finite");
  const Eigen::Vector2d range = reader.NumberPair(block, T::kValidRangeC, kTemperatureBlock);
  if (!range.allFinite() || !(range[0] <= range[1]))
    reader.Fail(JsonReader::Join(kTemperatureBlock, T::kValidRangeC), "must be [min, max] with finite min <= max");
  law.min_c = range[0];
  law.max_c = range[1];
  law.focal_length_mm = Coefficients(reader, block, T::kFocalLengthMm);
  law.principal_point_u_mm = Coefficients(reader, block, T::kPrincipalPointUMm);
  law.principal_point_v_mm = Coefficients(reader, block, T::kPrincipalPointVMm);
  return law;
}

double TemperatureLaw::ClampC(double temperature_c) const { return std::clamp(temperature_c, min_c, max_c); }

camera::CameraModel TemperatureLaw::CameraAt(const camera::CameraModel& camera, double temperature_c) const {
  if (!in_model) throw OptionsError("the calibration has no temperature model");
  if (!std::isfinite(temperature_c)) throw OptionsError("the temperature must be a finite number (C)");
  const double dt = ClampC(temperature_c) - reference_c;
  camera::CameraModel c = camera;
  c.focal_length_mm = Evaluate(focal_length_mm, dt);
  c.principal_point_mm = {Evaluate(principal_point_u_mm, dt), Evaluate(principal_point_v_mm, dt)};
  std::string error;
  if (!c.IsValid(&error)) throw OptionsError("the temperature model gives an invalid camera: " + error);
  return c;
}

}  // namespace starcal
