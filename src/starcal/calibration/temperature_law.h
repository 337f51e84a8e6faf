#pragma once
// The temperature law of a calibration (calibration.json `temperature_model`, fitted by
// analysis/temperature.h): f, u0 and v0 as polynomials of T - T_ref for one temperature sensor,
//     p(T) = c0 + c1 (T - T_ref) + c2 (T - T_ref)^2 + ...,
// valid over the temperatures the data covered, [min_c, max_c]. Outside that range the law is
// evaluated at the nearest end (clamped), the same rule as the C header's table
// (export/c_header_export.h): a calibration never extrapolates beyond its data. The distortion
// is temperature-independent in this model.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/camera/camera_model.h"

namespace starcal {

struct TemperatureLaw {
  bool in_model = false;                 // false: type "none" (or absent): no temperature law
  std::string sensor;                    // the sensor the law follows, e.g. "T4"
  double reference_c = 0.0;              // T_ref (C)
  double min_c = 0.0, max_c = 0.0;       // valid range (C), min_c <= max_c
  std::vector<double> focal_length_mm;   // c0, c1, ... of f (mm, mm/C, ...)
  std::vector<double> principal_point_u_mm;  // of u0 (mm from the sensor centre)
  std::vector<double> principal_point_v_mm;  // of v0

  // The law of a `temperature_model` block; absent / type "none": in_model false. Throws
  // InputError(source, "'temperature_model.<key>' <problem>") for a malformed block.
  static TemperatureLaw FromJson(const nlohmann::json& block, const std::string& source);
  // temperature_c clamped to [min_c, max_c].
  double ClampC(double temperature_c) const;
  // The camera at temperature_c (C; clamped): f, u0, v0 from the law, the rest of `camera`
  // unchanged. Requires in_model and a finite temperature (OptionsError otherwise).
  camera::CameraModel CameraAt(const camera::CameraModel& camera, double temperature_c) const;
};

}  // namespace starcal
