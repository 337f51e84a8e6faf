#pragma once
// The ground models of a calibration (calibration/ground_models.h: refraction estimated from the
// stars, pixel-phase centroid bias) applied to the stars of a frame before a fit.
#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibration/ground_models.h"

namespace starcal::calibrate {

using ::starcal::GroundModels;
using ::starcal::GroundModelsFromJson;

// Every star of `frame`: catalogue direction (ICRS axes) refracted by models.refraction,
// measured centroid (px) corrected by models.pixel_phase.
void ApplyGroundModels(const GroundModels& models, CalibrationFrame* frame);

}  // namespace starcal::calibrate
