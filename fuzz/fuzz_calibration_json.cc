// libFuzzer target for calibration.json: JSON text -> nlohmann::json -> CameraModel (a model
// that reads is written and read back) and -> the ground models (refraction, pixel phase).
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/ground_models.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace starcal;
  const nlohmann::json json = nlohmann::json::parse(data, data + size, nullptr, false);
  if (json.is_discarded()) return 0;
  try {
    const camera::CameraModel model = camera::CameraModelFromJson(json, "fuzz.json");
    camera::CameraModelFromJson(camera::ToJson(model), "roundtrip.json");
  } catch (const Error&) {
  }
  try {
    const calibrate::GroundModels models = calibrate::GroundModelsFromJson(json, "fuzz.json");
    models.pixel_phase.MeasuredPx(models.pixel_phase.CorrectPx({12.3, 45.6}));
    models.refraction.Apply({0.0, 0.6, 0.8});
  } catch (const Error&) {
  }
  return 0;
}
