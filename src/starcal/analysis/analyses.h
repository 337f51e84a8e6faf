#pragma once
// All series analyses of docs/analyses.md in one call: field fill and frame selection,
// temperature regressions and model, per-series distortion at different temperatures,
// spectral classes, attitude accuracy per exposure, design-grid comparison, series
// repeatability. Each analysis that cannot run on the data is skipped with its reason (in
// summary.json); none throws for bad data. Files go to <out_dir>/analysis/.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/analysis/attitude_accuracy.h"
#include "starcal/analysis/colour_model.h"
#include "starcal/analysis/distortion_maps.h"
#include "starcal/analysis/field_fill.h"
#include "starcal/analysis/temperature.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/calibrate/joint_calibration.h"

namespace starcal::analysis {

struct AnalysisOptions {
  FillGrid fill_grid;                  // K_f grid (default 20 x 20)
  SelectionOptions selection;          // target K_f 0.99, 400 points
  TemperatureOptions temperature;
  SpectralClassOptions classes;
  calibrate::JointOptions series_fit;  // per-series distortion fits (temperature maps)
  bool series_distortion_maps = true;  // calibrate each series alone (costs one fit per series)
  int map_cols = 16, map_rows = 12;    // grid of the difference maps (pixels, corner to corner)
  std::string design_grid_path;        // design distortion CSV; empty: skipped
  bool IsValid(std::string* error) const;
};

// frames, result: the calibration (joint, per-series intrinsics); contexts[i] for frames[i];
// focal_start_mm starts the per-series fits.
struct AnalysisInput {
  const std::vector<calibrate::CalibrationFrame>* frames = nullptr;
  const calibrate::CalibrationResult* result = nullptr;
  std::vector<FrameContext> contexts;
  double focal_start_mm = 0;
};

struct AnalysisOutcome {
  nlohmann::json summary;                          // also written as analysis/summary.json
  std::optional<TemperatureModel> temperature_model;
  // The `colour_model` block for calibration.json (colour_model.h; type "none" with the reason
  // when the data do not support a colour term); empty when the class analysis was skipped.
  std::optional<nlohmann::json> colour_model;
  std::vector<std::string> files;                  // written, relative to out_dir
};

// Runs every analysis and writes <out_dir>/analysis/*.csv|json atomically. Throws only for
// invalid options or unwritable output.
AnalysisOutcome RunAnalyses(const AnalysisInput& input, const AnalysisOptions& options, const std::string& out_dir);

// Mapping error (um RMS and max over the sensor, after the best rotation) of the calibrated
// camera with the temperature model applied at each temperature, against a true camera
// whose f follows the sensor: f_true(T) = f_true_ref + slope (T - T_ref).
struct TemperatureCheck {
  double temperature_c = 0, rms_um = 0, max_um = 0;
};
std::vector<TemperatureCheck> CheckTemperatureModel(const camera::CameraModel& calibrated,
                                                    const nlohmann::json& model_block,
                                                    const camera::CameraModel& truth_at_reference,
                                                    double truth_slope_um_per_c, double truth_reference_c,
                                                    const std::vector<double>& temperatures_c);

}  // namespace starcal::analysis
