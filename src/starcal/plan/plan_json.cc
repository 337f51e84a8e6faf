#include "starcal/plan/plan_json.h"

#include <cmath>

namespace starcal::plan {

using nlohmann::json;

namespace {

// A number, or null when not finite (JSON has no NaN).
json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json Vec(const Eigen::VectorXd& v) {
  json a = json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(Num(v[i]));
  return a;
}

}  // namespace

json AccuracyToJson(const PredictedAccuracy& a) {
  return {{"frames", a.frames},
          {"stars", a.stars},
          {"determined", a.determined},
          {"principal_point_sigma_um", Vec(a.principal_point_sigma_um)},
          {"focal_length_sigma_um", Num(a.focal_length_sigma_um)},
          {"mapping_error_rms_um", Num(a.mapping_error_rms_um)},
          {"mapping_error_max_um", Num(a.mapping_error_max_um)},
          {"attitude_sigma_arcsec", Vec(a.attitude_sigma_arcsec)},
          {"attitude_sigma_marginal_arcsec", Vec(a.attitude_sigma_marginal_arcsec)},
          {"residual_rms_um", Num(a.residual_rms_um)},
          {"field_fill_kf", a.field_fill}};
}

json PlanToJson(const Plan& plan, const PlanOptions& o) {
  json j;
  j["options"] = {{"stars_per_frame", o.stars_per_frame},
                  {"centroid_sigma_um", o.centroid_sigma_um},
                  {"distortion_degree", o.distortion_degree},
                  {"fill_grid", {o.grid.cols, o.grid.rows}},
                  {"target_field_fill_kf", o.target_fill},
                  {"min_points", o.min_points}};
  j["predicted"] = AccuracyToJson(plan.predicted);
  json frames = json::array(), kf = json::array(), cumulative = json::array();
  for (const auto& f : plan.frames) {
    frames.push_back({{"id", f.id},
                      {"series", f.series},
                      {"stars", f.stars},
                      {"field_fill_kf", f.field_fill},
                      {"cumulative_field_fill_kf", f.cumulative_field_fill},
                      {"attitude_sigma_arcsec", Vec(f.attitude_sigma_arcsec)},
                      {"attitude_sigma_marginal_arcsec", Vec(f.attitude_sigma_marginal_arcsec)}});
    kf.push_back(f.field_fill);
    cumulative.push_back(f.cumulative_field_fill);
  }
  j["frames"] = frames;
  json cells = json::array();
  for (int r = 0; r < o.grid.rows; ++r) {
    json row = json::array();
    for (int c = 0; c < o.grid.cols; ++c) row.push_back(plan.points_per_cell[r * o.grid.cols + c]);
    cells.push_back(row);
  }
  j["field_fill"] = {{"kf", kf},
                     {"cumulative_kf", cumulative},
                     {"kf_all_frames", plan.frames.empty() ? 0.0 : plan.frames.back().cumulative_field_fill},
                     {"points_per_cell", cells}};
  const analysis::Selection& sel = plan.frames_needed.selection;
  j["frames_needed"] = {{"target_field_fill_kf", o.target_fill},
                        {"min_points", o.min_points},
                        {"in_order", plan.frames_needed.in_order < 0 ? json(nullptr) : json(plan.frames_needed.in_order)},
                        {"selected", sel.reached ? json(sel.frames.size()) : json(nullptr)},
                        {"selected_frames", sel.frames},
                        {"selected_proven_minimal", sel.proven_minimal},
                        {"selected_field_fill_kf", sel.fill},
                        {"selected_points", sel.points},
                        {"reason", sel.reason}};
  json table = json::array();
  for (const auto& a : plan.by_frames) table.push_back(AccuracyToJson(a));
  j["accuracy_by_frames"] = table;
  return j;
}

json DesignToJson(const Design& d, const DesignOptions& o) {
  json j;
  j["options"] = {{"start_utc", o.start_utc},
                  {"window_hours", o.window_hours},
                  {"rotation_interval_s", o.rotation_interval_s},
                  {"rotation_steps_deg", o.rotation_steps_deg},
                  {"static_intervals_s", o.static_intervals_s},
                  {"max_frames", o.max_frames},
                  {"stars_per_frame", o.plan.stars_per_frame},
                  {"centroid_sigma_um", o.plan.centroid_sigma_um},
                  {"distortion_degree", o.plan.distortion_degree},
                  {"target_field_fill_kf", o.plan.target_fill},
                  {"min_points", o.plan.min_points}};
  auto field = [](const FieldCandidate& f, bool ground) {
    json fj = {{"ra_deg", f.ra_deg}, {"dec_deg", f.dec_deg}, {"stars", f.stars}};
    if (ground) fj["azimuth_deg"] = f.azimuth_deg, fj["elevation_deg"] = f.elevation_deg;
    return fj;
  };
  const bool ground = d.manifest.site.has_value();
  j["field"] = field(d.field, ground);
  json fields = json::array();
  for (const auto& f : d.fields) fields.push_back(field(f, ground));
  j["fields_tried"] = fields;
  json candidates = json::array();
  for (const auto& c : d.candidates) {
    json cj = {{"mode", ShootingModeName(c.mode)},
               {"frame_interval_s", c.frame_interval_s},
               {"frames", c.frames},
               {"frames_needed", c.frames_needed < 0 ? json(nullptr) : json(c.frames_needed)},
               {"duration_s", c.duration_s},
               {"field_fill_kf", c.field_fill},
               {"predicted", AccuracyToJson(c.predicted)}};
    if (c.mode == ShootingModeChoice::kRotation) cj["rotation_step_deg"] = c.rotation_step_deg;
    candidates.push_back(cj);
  }
  j["candidates"] = candidates;
  auto index = [](int i) { return i < 0 ? json(nullptr) : json(i); };
  j["best"] = {{"rotation", index(d.best_rotation)}, {"static", index(d.best_static)}};
  j["recommended"] = {{"mode", ShootingModeName(d.recommended_mode)},
                      {"frames", d.manifest.frames.size()},
                      {"reason", d.reason},
                      {"manifest", "planned_manifest.json"}};
  return j;
}

}  // namespace starcal::plan
