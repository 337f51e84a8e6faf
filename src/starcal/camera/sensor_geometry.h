#pragma once
// Sensor geometry and the pixel <-> sensor-millimetre conversion of SPEC section 3.
//  * Pixel coordinates (x, y) = (column, row), 0-based, integers at pixel centres.
//  * Sensor coordinates (u, v) in mm = M (pixel - sensor centre) * pitch, the sensor centre
//    being ((W-1)/2, (H-1)/2) px, M = diag(c, 1) with c the column sign of the readout parity:
//    normal (c = +1): +u along increasing column; flipped (c = -1, a mirrored readout): +u along
//    DECREASING column. +v along increasing row. Every model (distortion, principal point, focal
//    length, attitude) works in (u, v), so parity is applied here and only here: the camera
//    frame stays right-handed and the attitude a proper rotation (docs/camera-model.md).
//  * Polynomial distortion uses normalised coordinates s = u / R, t = v / R with R the half
//    diagonal of the physical sensor (W * pitch, H * pitch), so |s|, |t| <= 1 on the sensor.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "starcal/core/parity.h"

namespace starcal::camera {

// Size and pixel pitch of an image sensor.
struct SensorGeometry {
  int width_px = 0;             // number of columns W
  int height_px = 0;            // number of rows H
  double pixel_pitch_um = 0.0;  // centre-to-centre distance of pixels (square pixels)
  // Readout parity: kNormal or kFlipped (kAuto is resolved by identification, never a sensor's).
  Parity parity = Parity::kNormal;

  // +1 for normal parity, -1 for flipped: u = ColumnSign() * (x - cx) * pitch.
  double ColumnSign() const { return parity == Parity::kFlipped ? -1.0 : 1.0; }

  // Pixel pitch in mm.
  double pixel_pitch_mm() const { return pixel_pitch_um * 1e-3; }
  // Sensor centre ((W-1)/2, (H-1)/2) in pixel coordinates.
  Eigen::Vector2d CentrePx() const;
  // Sensor coordinates (mm, from the centre) of a pixel position (px).
  Eigen::Vector2d SensorMmFromPixel(const Eigen::Vector2d& px) const;
  // Pixel position (px) of sensor coordinates (mm, from the centre).
  Eigen::Vector2d PixelFromSensorMm(const Eigen::Vector2d& sensor_mm) const;
  // Half the diagonal of the physical sensor, 0.5 * pitch * sqrt(W^2 + H^2), in mm: the
  // radius R that normalises polynomial coordinates (s, t) = (u, v) / R.
  double NormalisationRadiusMm() const;
  // Half width and half height of the physical sensor (W/2 * pitch, H/2 * pitch), mm.
  Eigen::Vector2d HalfExtentMm() const;
  // True when W, H >= 1, the pitch is positive and finite and the parity normal or flipped;
  // else fills *error.
  bool IsValid(std::string* error) const;
};

// A regular grid of pixel positions covering the sensor from corner to corner (the first and
// last columns/rows are the outermost pixel centres, 0 and W-1 / H-1). cols, rows >= 2.
// Ordered row by row. Used by MappingError and CanonicalizeModel.
std::vector<Eigen::Vector2d> PixelGridPx(const SensorGeometry& sensor, int cols, int rows);

}  // namespace starcal::camera
