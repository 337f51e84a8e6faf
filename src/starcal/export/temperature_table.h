#pragma once
// The temperature model of calibration.json sampled into a TemperatureTable for the C header.
// The block is the one analysis/temperature.h writes (type "polynomial": f, u0, v0 as
// polynomials of T - reference_temperature_c, over valid_range_c, of the sensor named by
// "sensor"); the cameras at the sampled temperatures come from TemperatureLaw::CameraAt
// (calibration/temperature_law.h), the law `starcal map --temperature-c` applies.
#include <nlohmann/json.hpp>
#include <string>

#include "starcal/camera/camera_model.h"
#include "starcal/export/c_header_export.h"

namespace starcal::exports {

// Samples calibration["temperature_model"] at `samples` (>= 2) evenly spaced temperatures over
// its valid_range_c. Returns an empty table when
// the block is absent or of type "none". `model` is the camera read from the same JSON.
// Throws InputError(source, ...) for a malformed block or a sensor name that is not
// CHeaderTextSafe (c_header_export.h).
TemperatureTable TemperatureTableFromJson(const nlohmann::json& calibration,
                                          const camera::CameraModel& model,
                                          const std::string& source, int samples = 11);

}  // namespace starcal::exports
