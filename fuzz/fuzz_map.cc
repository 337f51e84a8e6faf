// libFuzzer target for `starcal map`'s inputs: a calibration.json and a pixels CSV (x_px,y_px)
// or a directions CSV (X,Y,Z), with the options map takes (--temperature-c, --spectral-class,
// --pixel-phase), applied through the library calls of tools/starcal/run_map.cc in its order:
// Calibration::Load, CameraFor and TemperatureClamped (conditions checked before any row),
// CsvTable::Read, Column, Number, then DirectionFromPixel or PixelFromDirection per row.
//
// Input layout (text): one options line, the calibration JSON, a line "--", the CSV:
//   pixels t=21.5 class=M phase
//   {"model": ...}
//   --
//   x_px,y_px
//   10,20
// The options line holds "pixels" or "directions" (default pixels), "t=<number>" (any text
// strtod reads, nan and inf included), "class=<letter>" and "phase".
//
// Contract: every failure is a starcal::Error with a non-empty message; otherwise every
// output is finite and every direction a unit vector (to 1e-9). Anything else aborts.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "fuzz_support.h"
#include "starcal/calibration/calibration.h"
#include "starcal/core/csv.h"
#include "starcal/core/error.h"

namespace {

using namespace starcal;

struct MapOptions {
  bool directions = false;
  Conditions conditions;
};

MapOptions ParseOptionsLine(const std::string& line) {
  MapOptions o;
  size_t at = 0;
  while (at < line.size()) {
    const size_t end = std::min(line.find(' ', at), line.size());
    const std::string word = line.substr(at, end - at);
    at = end + 1;
    if (word == "directions") o.directions = true;
    else if (word == "phase") o.conditions.pixel_phase = true;
    else if (word.rfind("t=", 0) == 0) o.conditions.temperature_c = std::strtod(word.c_str() + 2, nullptr);
    else if (word.rfind("class=", 0) == 0 && word.size() > 6) o.conditions.spectral_class = word[6];
  }
  return o;
}

// An error must carry a message (main.cc prints it as the only stderr line).
void CheckMessage(const Error& e) {
  if (e.what()[0] == '\0') std::abort();
}

void MapRows(const Calibration& calibration, const MapOptions& o, const std::string& csv_path) {
  const CsvTable t = CsvTable::Read(csv_path);
  if (!o.directions) {
    const size_t cx = t.Column("x_px"), cy = t.Column("y_px");
    for (size_t r = 0; r < t.num_rows(); ++r) {
      const Eigen::Vector2d p(t.Number(r, cx), t.Number(r, cy));
      try {
        const Eigen::Vector3d d = calibration.DirectionFromPixel(p, o.conditions);
        if (!d.allFinite() || std::abs(d.norm() - 1.0) > 1e-9) std::abort();
      } catch (const DomainError& e) {
        CheckMessage(e);  // map stops at this row with "<file>:<line>: <message>"
      }
    }
  } else {
    const size_t cx = t.Column("X"), cy = t.Column("Y"), cz = t.Column("Z");
    for (size_t r = 0; r < t.num_rows(); ++r) {
      const Eigen::Vector3d d(t.Number(r, cx), t.Number(r, cy), t.Number(r, cz));
      try {
        const Eigen::Vector2d p = calibration.PixelFromDirection(d, o.conditions);
        if (!p.allFinite()) std::abort();
      } catch (const DomainError& e) {
        CheckMessage(e);
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string calibration_path = fuzz::ScratchPath(".calibration.json");
  static const std::string csv_path = fuzz::ScratchPath(".map.csv");
  const std::string text(reinterpret_cast<const char*>(data), size);
  const size_t line_end = text.find('\n');
  if (line_end == std::string::npos) return 0;
  const size_t split = text.find("\n--\n", line_end);
  const std::string json_text = text.substr(line_end + 1, split == std::string::npos ? std::string::npos : split - line_end - 1);
  const std::string csv_text = split == std::string::npos ? std::string() : text.substr(split + 4);
  if (!fuzz::WriteInput(calibration_path, reinterpret_cast<const uint8_t*>(json_text.data()), json_text.size()) ||
      !fuzz::WriteInput(csv_path, reinterpret_cast<const uint8_t*>(csv_text.data()), csv_text.size()))
    return 0;
  const MapOptions o = ParseOptionsLine(text.substr(0, line_end));
  try {
    const Calibration calibration = Calibration::Load(calibration_path);
    calibration.CameraFor(o.conditions);  // map refuses conditions without a model before any row
    if (calibration.TemperatureClamped(o.conditions)) {
      const double clamped_c = calibration.temperature_law().ClampC(*o.conditions.temperature_c);
      if (!std::isfinite(clamped_c)) std::abort();  // map prints it in its warning
    }
    MapRows(calibration, o, csv_path);
  } catch (const Error& e) {
    CheckMessage(e);
  }
  return 0;
}
