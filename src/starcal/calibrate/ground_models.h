#pragma once
// The ground models of a joint calibration that are not part of the camera: the refraction
// estimated from the stars (refraction_model.h) and the centroids' pixel-phase bias
// (pixel_phase.h). They hold for frames measured like the calibration's own (same site and
// night, same detector and centroider): `starcal attitude` and the hold-out apply them to such
// frames before fitting attitudes with the camera held fixed.
#include <string>

#include <nlohmann/json.hpp>

#include "starcal/calibrate/calibration_frame.h"
#include "starcal/calibrate/pixel_phase.h"
#include "starcal/calibrate/refraction_model.h"

namespace starcal::calibrate {

struct GroundModels {
  RefractionEstimate refraction;     // estimated = false: no refraction applied
  PixelPhaseCorrection pixel_phase;  // estimated = false: centroids unchanged
};

// The "refraction" and "pixel_phase" blocks of a calibration.json (as CalibrationJson writes
// them); an absent block is not estimated. Throws InputError naming `source` and the key.
GroundModels GroundModelsFromJson(const nlohmann::json& calibration, const std::string& source);

// Every star of `frame`: catalogue direction (ICRS axes) refracted by models.refraction,
// measured centroid (px) corrected by models.pixel_phase.
void ApplyGroundModels(const GroundModels& models, CalibrationFrame* frame);

}  // namespace starcal::calibrate
