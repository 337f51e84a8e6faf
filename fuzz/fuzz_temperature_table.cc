// libFuzzer target for `starcal export --format c-header`'s temperature block
// (export::TemperatureTableFromJson): JSON text -> nlohmann::json -> the camera it holds
// (camera::CameraModelFromJson; when that fails, a fixed polynomial camera, so the temperature
// block is reached on its own) -> TemperatureTableFromJson at 2 and 11 samples (the default of
// --temperature-samples) -> exports::CHeader of the table, as tools/starcal/run_export.cc does.
//
// Contract: every failure is a starcal::Error with a non-empty message; a table that is not
// empty has strictly increasing finite temperatures and one valid model per row whose sensor
// centre maps to a unit direction; a header that is written is printable ASCII (and newlines)
// whose C comments all close and whose sensor-name string literal holds no quote, backslash
// or comment delimiter.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "fuzz_cameras.h"
#include "starcal/camera/camera_json.h"
#include "starcal/core/error.h"
#include "starcal/export/c_header_export.h"
#include "starcal/export/temperature_table.h"

namespace {

using namespace starcal;

void CheckMessage(const Error& e) {
  if (e.what()[0] == '\0') std::abort();
}

// A header that a C compiler reads as starcal meant it: printable ASCII lines, every "/*"
// closed by a "*/" before the next "/*" and no other "*/", the sensor literal without a quote,
// a backslash or a trigraph.
void CheckHeader(const std::string& h, const exports::TemperatureTable& table) {
  for (char c : h)
    if (c != '\n' && (c < 0x20 || c > 0x7e)) std::abort();
  size_t at = 0, opened = 0, closed = 0;
  for (size_t p = h.find("*/"); p != std::string::npos; p = h.find("*/", p + 2)) ++closed;
  while ((at = h.find("/*", at)) != std::string::npos) {
    const size_t close = h.find("*/", at + 2), next = h.find("/*", at + 2);
    if (close == std::string::npos || (next != std::string::npos && next < close)) std::abort();
    at = close + 2;
    ++opened;
  }
  if (opened != closed) std::abort();
  if (!table.empty() && (table.sensor.find_first_of("\"\\") != std::string::npos ||
                         table.sensor.find("??") != std::string::npos))
    std::abort();
}

void TableAndHeader(const nlohmann::json& json, const camera::CameraModel& cam, int samples) {
  try {
    const exports::TemperatureTable table = exports::TemperatureTableFromJson(json, cam, "fuzz.json", samples);
    if (!table.empty()) {
      if (table.temperatures_c.size() != static_cast<size_t>(samples) || table.models.size() != table.temperatures_c.size())
        std::abort();
      for (size_t k = 0; k < table.models.size(); ++k) {
        if (!std::isfinite(table.temperatures_c[k])) std::abort();
        if (k > 0 && !(table.temperatures_c[k] > table.temperatures_c[k - 1])) std::abort();
        const camera::CameraModel& m = table.models[k];
        if (!m.IsValid(nullptr)) std::abort();
        try {
          const Eigen::Vector3d d = m.DirectionFromPixel(m.sensor.CentrePx());
          if (!d.allFinite() || std::abs(d.norm() - 1.0) > 1e-9) std::abort();
        } catch (const DomainError& e) {
          CheckMessage(e);
        }
      }
    }
    exports::CHeaderOptions options;
    options.source_note = "fuzz.json";
    CheckHeader(exports::CHeader(cam, &table, options), table);
  } catch (const Error& e) {
    CheckMessage(e);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const camera::CameraModel fixed = fuzz::PolynomialCamera();
  const nlohmann::json json = nlohmann::json::parse(data, data + size, nullptr, false);
  if (json.is_discarded()) return 0;
  camera::CameraModel cam = fixed;
  try {
    cam = camera::CameraModelFromJson(json, "fuzz.json");
  } catch (const Error& e) {
    CheckMessage(e);
  }
  for (int samples : {2, 11}) TableAndHeader(json, cam, samples);
  return 0;
}
