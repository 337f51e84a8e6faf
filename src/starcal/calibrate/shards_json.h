#pragma once
// The files of the joint fit over shards (shards.h) for array jobs without Python: a shard
// camera (what the driver sends each shard) and a shard's reduction (what comes back), one
// schema for writer and reader (docs/calibration.md "Shards"). Unknown keys are errors.
//   camera:    {"shard_camera": 1, "distortion_degree": d, "parameters": [u0_mm, v0_mm, f_mm, c1_um, ..],
//               "parameter_names": [...]} (+ "sigma", "step", "converged" written by the step)
//   reduction: {"shard_reduction": 1, "distortion_degree": d, "information": [[P x P]], "gradient": [P],
//               "cost", "chi2", "frames", "frames_used", "observations", "rejected", "sigma_known"}
#include <nlohmann/json.hpp>
#include <string>

#include "starcal/calibrate/shards.h"

namespace starcal::calibrate {

// A shard camera's JSON; `extra` keys (sigma, step, converged) are merged in when not null.
nlohmann::json ShardCameraJson(const ShardCamera& camera, const nlohmann::json& extra = nullptr);
// Reads a shard camera; throws InputError naming `source` for a malformed one.
ShardCamera ShardCameraFromJson(const nlohmann::json& j, const std::string& source);

// A shard reduction's JSON (numbers round-trip exactly).
nlohmann::json ShardReductionJson(const ShardReduction& reduction);
// Reads a shard reduction; throws InputError naming `source` for a malformed one.
ShardReduction ShardReductionFromJson(const nlohmann::json& j, const std::string& source);

}  // namespace starcal::calibrate
