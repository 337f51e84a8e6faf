#pragma once
// Temperature analyses (paper fig. 10, SPEC section 7): per-frame focal length and principal
// point re-fitted with the calibrated distortion held fixed, regressions of f, x0, y0 against
// every temperature sensor (per frame and per series), the best sensor, and a temperature model
// f(T), x0(T), y0(T) fitted over all series, with covariance, that calibration.json carries
// under `temperature_model` (evaluated by calibration/temperature_law.h: `starcal map
// --temperature-c`, starcal::Calibration).
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/analysis/regression.h"
#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/camera/camera_model.h"

namespace starcal::analysis {

// Intrinsics of one frame fitted with the calibration's distortion held fixed.
struct FrameIntrinsics {
  bool ok = false;
  double f_mm = 0, sigma_f_mm = 0;            // 4-parameter fit (f + attitude; x0, y0 of the series)
  double u0_mm = 0, v0_mm = 0;                // 6-parameter fit (x0, y0, f + attitude), mm from centre
  double sigma_u0_mm = 0, sigma_v0_mm = 0;
};

// One FrameIntrinsics per frame of `result` (used stars only; unused frames ok = false).
std::vector<FrameIntrinsics> FitFrameIntrinsics(const std::vector<calibrate::CalibrationFrame>& frames,
                                                const calibrate::CalibrationResult& result);

// One regression of a parameter against a sensor.
struct SensorRegression {
  std::string sensor;       // e.g. "T4"
  std::string parameter;    // "f" | "x0" | "y0" (regressed in um)
  std::string level;        // "frame" | "series"
  PolynomialFit fit;        // y in um, x in C (degree 1)
};

// How f(T) is modelled.
struct TemperatureOptions {
  std::string focal_model = "auto";  // linear | quadratic | auto (quadratic when c2 > 3 sigma)
  int min_series = 3;                // fewer series: the analysis is skipped
  bool IsValid(std::string* error) const;
};

// f(T), u0(T), v0(T) about a reference temperature of one sensor.
struct TemperatureModel {
  std::string sensor;
  double reference_c = 0;
  double min_c = 0, max_c = 0;    // temperatures covered by the data (C)
  PolynomialFit focal_mm;         // f (mm) vs T (C)
  PolynomialFit u0_mm, v0_mm;     // principal point offset from the sensor centre (mm) vs T
};

struct TemperatureAnalysis {
  bool ok = false;
  std::string reason;                      // why skipped
  std::vector<std::string> skipped_sensors;  // "T3: missing on 4 frames"
  std::vector<SensorRegression> regressions;
  std::string best_sensor;
  TemperatureModel model;
};

// Regressions and model. Frames without a solution or intrinsics are left out. Skips (ok =
// false, reason) when fewer than options.min_series series, or no sensor is on every frame.
TemperatureAnalysis AnalyseTemperature(const std::vector<calibrate::CalibrationFrame>& frames,
                                       const calibrate::CalibrationResult& result,
                                       const std::vector<FrameIntrinsics>& intrinsics,
                                       const TemperatureOptions& options);

// The `temperature_model` block of calibration.json (type "polynomial": coefficients about
// the reference temperature, their covariance, the range).
nlohmann::json TemperatureModelJson(const TemperatureModel& model);
}  // namespace starcal::analysis
