#pragma once
// plan.json of `starcal plan` (docs/planning.md lists every key).
#include <nlohmann/json.hpp>

#include "starcal/plan/design.h"
#include "starcal/plan/plan.h"

namespace starcal::plan {

// The plan as JSON: `predicted` (all frames), `frames` (per frame), `field_fill`,
// `frames_needed`, `accuracy_by_frames` (the table) and the options it was made with.
nlohmann::json PlanToJson(const Plan& plan, const PlanOptions& options);

// One row of the accuracy table / the `predicted` block.
nlohmann::json AccuracyToJson(const PredictedAccuracy& accuracy);

// The design of `plan --design` as JSON: the field chosen and those tried, every candidate
// series with its prediction, the best of each mode and the recommendation with its reason.
nlohmann::json DesignToJson(const Design& design, const DesignOptions& options);

}  // namespace starcal::plan
