#pragma once
// A calibration against the truth of a simulation (`--truth truth.json`, accuracy.json): per
// series, that series' x0, y0, f against the truth at the series' mean true f (f follows the
// temperature), frames of other series left out; pooled over series (RMS over series,
// frame-weighted for attitudes, max of the maxima).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/accuracy.h"
#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/calibration_result.h"
#include "starcal/sim/simulator.h"

namespace starcal::pipeline {

// One series against the truth.
struct SeriesTruthComparison {
  std::string series;
  calibrate::TruthComparison comparison;
};

struct RunTruthComparison {
  std::vector<SeriesTruthComparison> series;
  // Pooled: mapping RMS and x0/y0/f errors as RMS over series (signed when one series),
  // attitude errors and sigmas frame-weighted, mapping max the max of the maxima.
  calibrate::TruthComparison pooled;
};

// frames: the calibrator's input (result.frames in the same order). Throws InputError naming
// `truth_source` when a frame has no truth.
RunTruthComparison CompareRunWithTruth(const calibrate::CalibrationResult& result,
                                       const std::vector<calibrate::CalibrationFrame>& frames,
                                       const sim::Truth& truth, int distortion_degree,
                                       const std::string& truth_source);

// accuracy.json: the pooled figures, the fit's residuals and the per-series rows.
nlohmann::json AccuracyJson(const RunTruthComparison& comparison, const calibrate::CalibrationResult& result);

}  // namespace starcal::pipeline
