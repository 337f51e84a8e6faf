#pragma once
// JSON form of a CameraModel: the camera keys of calibration.json (SPEC section 5).
//   model                      {"name": kCameraModelName, "version": kCameraModelVersion}
//   image_size_px              [W, H]
//   pixel_pitch_um             number
//   focal_length_mm            number
//   principal_point_px         [x0, y0] (0-based pixel coordinates)
//   principal_point_offset_mm  [u0, v0] from the sensor centre (authoritative on reading;
//                              principal_point_px, when present, must agree to 1e-6 px)
//   parity                     "flipped" for a mirrored readout (written only then, with
//                              parity_convention); absent or "normal": the normal readout
//   distortion                 {"type": "none" | "polynomial" | "brown_conrady", ...}
// Polynomial distortion: "gauge" (text), "gauge_components_um", "degree", "normalisation"
// {"radius_mm", "centre", "centre_px"}, "form" (text) and "terms": a list of
// {"axis": "dx" | "dy", "term": "s^2*t", "i": 2, "j": 1, "coefficient_um": c}, one per
// monomial and axis (terms missing on reading are 0; duplicates are an error).
// Brown-Conrady: "normalisation", "form" and "parameters" {"k1", "k2", "k3", "p1", "p2"}.
// See docs/camera-model.md.
#include <nlohmann/json.hpp>
#include <string>

#include "starcal/camera/camera_model.h"

namespace starcal::camera {

constexpr const char* kCameraModelName = "smetanin2017-generalized-distortion";
constexpr int kCameraModelVersion = 1;
// The text written as parity_convention next to "parity": "flipped".
constexpr const char* kFlippedParityConvention =
    "the sensor x axis is reversed before the model: u = -(x - (W-1)/2) * pitch, v = (y - (H-1)/2) * pitch "
    "(x, y pixel column and row); distortion, principal point offset and focal length act on (u, v); the camera "
    "frame (+X along +u, +Y along +v, +Z boresight) is right-handed and the attitude a proper rotation";

// JSON object with the keys above. Doubles are written so that reading gives them back exactly.
nlohmann::json ToJson(const CameraModel& model);
// Reads the keys above from a JSON object (extra keys ignored). Throws InputError(source, ...)
// naming the key for missing keys, wrong types or an invalid model.
CameraModel CameraModelFromJson(const nlohmann::json& json, const std::string& source);

}  // namespace starcal::camera
