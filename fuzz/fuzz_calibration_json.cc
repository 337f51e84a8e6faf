// libFuzzer target for calibration.json: JSON text -> nlohmann::json -> starcal::Calibration
// (camera, temperature law, colour term, ground models), applied under every condition it has a
// model for (a camera that reads is also written and read back). Every failure must be a
// starcal::Error (InputError, OptionsError, DomainError), never a crash or a non-finite result.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "starcal/calibration/calibration.h"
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
    const Calibration cal = Calibration::FromJson(json, "fuzz.json");
    std::vector<Conditions> conditions(1);
    if (cal.temperature_law().in_model)
      for (double t : {-40.0, cal.temperature_law().reference_c, 80.0}) conditions.emplace_back().temperature_c = t;
    for (const auto& [c, field] : cal.colour_term().classes) conditions.emplace_back().spectral_class = c;
    if (cal.ground_models().pixel_phase.estimated) conditions.emplace_back().pixel_phase = true;
    cal.ground_models().refraction.Apply({0.0, 0.6, 0.8});
    const Eigen::Vector2d pixel(0.3 * cal.sensor().width_px, 0.7 * cal.sensor().height_px);
    for (const Conditions& c : conditions) {
      try {
        const Eigen::Vector3d d = cal.DirectionFromPixel(pixel, c);
        if (!d.allFinite() || std::abs(d.norm() - 1.0) > 1e-9) std::abort();
        const Eigen::Vector2d p = cal.PixelFromDirection(d, c);
        if (!p.allFinite()) std::abort();
      } catch (const Error&) {
      }
    }
  } catch (const Error&) {
  }
  return 0;
}
