#include "starcal/export/temperature_table.h"

#include "starcal/calibration/temperature_law.h"
#include "starcal/core/error.h"

namespace starcal::exports {

TemperatureTable TemperatureTableFromJson(const nlohmann::json& calibration, const camera::CameraModel& model,
                                          const std::string& source, int samples) {
  TemperatureTable table;
  if (samples < 2) throw OptionsError("temperature table needs at least 2 samples");
  if (!calibration.is_object() || !calibration.contains("temperature_model")) return table;
  const TemperatureLaw law = TemperatureLaw::FromJson(calibration["temperature_model"], source);
  if (!law.in_model) return table;
  if (!(law.max_c > law.min_c)) throw InputError(source, "'temperature_model.valid_range_c' must have max > min");
  if (!CHeaderTextSafe(law.sensor))
    throw InputError(source, "'temperature_model.sensor' is not printable ASCII without \", \\, * or ? (it is "
                             "written into the C header's string and comments)");
  table.sensor = law.sensor;
  for (int k = 0; k < samples; ++k) {
    const double t = law.min_c + (law.max_c - law.min_c) * k / (samples - 1);
    table.temperatures_c.push_back(t);
    table.models.push_back(law.CameraAt(model, t));
  }
  return table;
}

}  // namespace starcal::exports
