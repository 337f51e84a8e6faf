#pragma once
// A compact C99 header for on-board software: the sensor, the pinhole intrinsics, the
// distortion as polynomial coefficients with their term powers, and a static inline function
// that corrects a measured pixel and returns the camera-frame unit vector (camera_model.h):
//     (u, v) = (c (x - cx), y - cy) * pitch,  (s, t) = (u, v) / R,  c = column_sign
//     (+1 normal readout, -1 flipped parity; also as the macro <PREFIX>_PARITY_FLIPPED),
//     D = sum c_k s^i_k t^j_k,  tangent = (u, v) + D - (u0, v0),  dir = n(tangent, f).
// With a temperature table, a second function interpolates f, (u0, v0) and every coefficient
// linearly in temperature between the table's rows (clamped at its ends).
#include <string>
#include <vector>

#include "starcal/camera/camera_model.h"

namespace starcal::exports {

// A camera model sampled at temperatures (for the temperature-indexed C header).
struct TemperatureTable {
  std::string sensor;                   // temperature sensor the model is indexed by ("T4")
  std::vector<double> temperatures_c;   // strictly increasing
  std::vector<camera::CameraModel> models;  // one per temperature, same sensor geometry
  bool empty() const { return temperatures_c.empty(); }
};

// Options of CHeader.
struct CHeaderOptions {
  std::string prefix = "starcal_cam";  // prefix of every C identifier (a C identifier itself)
  std::string source_note;             // e.g. the calibration file, written in a comment
  bool IsValid(std::string* error) const;
};

// True when `text` can be written as it is inside a C string literal and a C comment: printable
// ASCII (0x20-0x7e) without '"', '\\', '*' or '?' (no closing quote, escape, comment end or
// trigraph). The table's sensor name must be such a text.
bool CHeaderTextSafe(const std::string& text);

// The header text. `table` may be null or empty (no temperature function). Throws
// OptionsError for bad options, an invalid model, a table whose models differ in sensor
// geometry or whose temperatures are not increasing, or a sensor name that is not
// CHeaderTextSafe.
std::string CHeader(const camera::CameraModel& model, const TemperatureTable* table,
                    const CHeaderOptions& options);

}  // namespace starcal::exports
