#pragma once
// plan.html of `starcal plan` (docs/planning.md): the predicted accuracy against the number of
// frames, attitude sigmas, K_f per frame and cumulative, points per cell; report.html's style.
#include <string>

#include <nlohmann/json.hpp>

namespace starcal::report {

// The page of a plan.json document (plan::PlanToJson), with plotly.min.js inlined (found as
// for the report: explicit path, $STARCAL_PLOTLY_JS, built-in). Throws Error when Plotly is
// missing, InputError when the document lacks a key.
std::string PlanReportHtml(const nlohmann::json& plan, const std::string& plotly_js_path);

}  // namespace starcal::report
