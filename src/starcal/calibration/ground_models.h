#pragma once
// The ground models of a joint calibration that are not part of the camera: the refraction
// estimated from the stars (refraction.h) and the centroids' pixel-phase bias (pixel_phase.h),
// read from calibration.json. They hold for frames measured like the calibration's own (same
// site and night, same detector and centroider): `starcal attitude` and the hold-out apply them to such
// frames (calibrate/ground_models.h) before fitting attitudes with the camera held fixed.
#include <string>

#include <nlohmann/json.hpp>

#include "starcal/calibration/pixel_phase.h"
#include "starcal/calibration/refraction.h"

namespace starcal {

struct GroundModels {
  RefractionEstimate refraction;     // estimated = false: no refraction applied
  PixelPhaseCorrection pixel_phase;  // estimated = false: centroids unchanged
};

// The "refraction" and "pixel_phase" blocks of a calibration.json (as CalibrationJson writes
// them); an absent block is not estimated. Throws InputError naming `source` and the key.
GroundModels GroundModelsFromJson(const nlohmann::json& calibration, const std::string& source);

}  // namespace starcal
