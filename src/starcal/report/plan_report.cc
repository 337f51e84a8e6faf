#include "starcal/report/plan_report.h"

#include <fmt/format.h>

#include "starcal/core/error.h"
#include "starcal/report/report_figures.h"

namespace starcal::report {

using nlohmann::json;

namespace {

const char* kPlanAccuracy = "Predicted accuracy";
const char* kPlanFill = "Field fill";

// A trace of table column `key` (index `axis` of a vector when >= 0) against frames.
json TableTrace(const json& table, const std::string& key, int axis, const std::string& name) {
  json x = json::array(), y = json::array();
  for (const auto& row : table) {
    if (!row.value("determined", false)) continue;
    const json& v = axis >= 0 ? row.at(key).at(axis) : row.at(key);
    if (v.is_null()) continue;
    x.push_back(row.at("frames"));
    y.push_back(Rounded(v.get<double>(), 5));
  }
  return {{"type", "scatter"}, {"mode", "lines+markers"}, {"name", name}, {"x", x}, {"y", y}};
}

std::string Cell(const json& v, int digits) {
  if (v.is_null()) return "-";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return fmt::format("{:.{}g}", v.get<double>(), digits);
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  return HtmlEscape(v.dump());
}

ReportBlock TableBlock(const json& table) {
  std::string h = "<table><caption>Accuracy against the number of frames (first N of the plan)</caption><tr><th>frames</th>"
                  "<th>stars</th><th>K_f</th><th>x0 sigma (um)</th><th>y0 sigma (um)</th><th>f sigma (um)</th>"
                  "<th>mapping RMS (um)</th><th>mapping max (um)</th><th>attitude X/Y/Z (arcsec)</th><th>residual RMS (um)</th></tr>";
  for (const auto& r : table) {
    const json& pp = r.at("principal_point_sigma_um");
    const json& at = r.at("attitude_sigma_arcsec");
    if (!r.value("determined", false)) {
      h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td colspan=\"7\">not determined by these frames</td></tr>",
                       Cell(r.at("frames"), 4), Cell(r.at("stars"), 6), Cell(r.at("field_fill_kf"), 3));
      continue;
    }
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
                     "<td>{} / {} / {}</td><td>{}</td></tr>",
                     Cell(r.at("frames"), 4), Cell(r.at("stars"), 6), Cell(r.at("field_fill_kf"), 3), Cell(pp.at(0), 3),
                     Cell(pp.at(1), 3), Cell(r.at("focal_length_sigma_um"), 3), Cell(r.at("mapping_error_rms_um"), 3),
                     Cell(r.at("mapping_error_max_um"), 3), Cell(at.at(0), 3), Cell(at.at(1), 3), Cell(at.at(2), 3),
                     Cell(r.at("residual_rms_um"), 3));
  }
  ReportBlock b;
  b.section = kPlanAccuracy;
  b.html = h + "</table>";
  return b;
}

// `plan --design`: the recommendation and every candidate series with its prediction.
void DesignBlocks(const json& design, std::vector<ReportBlock>* out) {
  const json& rec = design.at("recommended");
  out->push_back(NoteBlock(kPlanAccuracy, fmt::format("Design: {} series recommended ({} frames, planned below): {}.",
                                                      rec.at("mode").get<std::string>(), Cell(rec.at("frames"), 6),
                                                      rec.at("reason").get<std::string>())));
  std::string h = "<table><caption>Candidate series of the design (frames needed to reach the targets, accuracy "
                  "with them)</caption><tr><th>mode</th><th>step (deg)</th><th>interval (s)</th><th>frames</th>"
                  "<th>frames needed</th><th>time (s)</th><th>K_f</th><th>x0 / y0 sigma (um)</th><th>f sigma (um)</th>"
                  "<th>mapping RMS (um)</th></tr>";
  for (const auto& c : design.at("candidates")) {
    const json& p = c.at("predicted");
    const json& pp = p.at("principal_point_sigma_um");
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} / {}</td>"
                     "<td>{}</td><td>{}</td></tr>",
                     c.at("mode").get<std::string>(), c.contains("rotation_step_deg") ? Cell(c.at("rotation_step_deg"), 3) : "-",
                     Cell(c.at("frame_interval_s"), 4), Cell(c.at("frames"), 5),
                     c.at("frames_needed").is_null() ? std::string("never") : Cell(c.at("frames_needed"), 5),
                     Cell(c.at("duration_s"), 5), Cell(c.at("field_fill_kf"), 3), Cell(pp.at(0), 3), Cell(pp.at(1), 3),
                     Cell(p.at("focal_length_sigma_um"), 3), Cell(p.at("mapping_error_rms_um"), 3));
  }
  ReportBlock b;
  b.section = kPlanAccuracy;
  b.html = h + "</table>";
  out->push_back(b);
}

std::vector<ReportBlock> PlanBlocks(const json& plan) {
  std::vector<ReportBlock> out;
  if (plan.contains("design")) DesignBlocks(plan.at("design"), &out);
  const json& table = plan.at("accuracy_by_frames");
  const json& needed = plan.at("frames_needed");
  out.push_back(NoteBlock(kPlanAccuracy, fmt::format(
      "Frames needed for K_f {} and {} points: {} (first frames of the plan in order), {} (fewest frames selected{}).",
      Cell(needed.at("target_field_fill_kf"), 3), Cell(needed.at("min_points"), 6), Cell(needed.at("in_order"), 6),
      Cell(needed.at("selected"), 6), needed.value("selected_proven_minimal", false) ? ", proven minimal" : "")));
  Figure intr;
  intr.id = "plan-intrinsics";
  intr.title = "Predicted 1-sigma of x0, y0, f and the mapping error against the number of frames";
  intr.caption = "From the joint fit's covariance on the predicted stars (noise-free centroids, planned sigma); "
                 "mapping error: expected RMS over the sensor of calibrated minus true map, gauge-free.";
  intr.data = {TableTrace(table, "principal_point_sigma_um", 0, "x0 sigma"),
               TableTrace(table, "principal_point_sigma_um", 1, "y0 sigma"),
               TableTrace(table, "focal_length_sigma_um", -1, "f sigma"),
               TableTrace(table, "mapping_error_rms_um", -1, "mapping error RMS"),
               TableTrace(table, "mapping_error_max_um", -1, "mapping error max")};
  intr.layout = {{"xaxis", Axis("frames", {{"type", "log"}})}, {"yaxis", Axis("um", {{"type", "log"}})}};
  out.push_back(FigureBlock(kPlanAccuracy, intr));
  Figure att;
  att.id = "plan-attitude";
  att.title = "Predicted attitude 1-sigma after calibration against the number of frames";
  att.caption = "RMS over the frames of the per-frame 1-sigma about camera X, Y (cross-boresight) and Z (about it) "
                "with the calibration applied (dashed: marginal, the calibration's own uncertainty, mostly a common "
                "alignment rotation, included).";
  att.data = {TableTrace(table, "attitude_sigma_arcsec", 0, "X"), TableTrace(table, "attitude_sigma_arcsec", 1, "Y"),
              TableTrace(table, "attitude_sigma_arcsec", 2, "Z")};
  for (int a = 0; a < 3; ++a) {
    json t = TableTrace(table, "attitude_sigma_marginal_arcsec", a, std::string("marginal ") + "XYZ"[a]);
    t["line"] = {{"dash", "dash"}};
    att.data.push_back(t);
  }
  att.layout = {{"xaxis", Axis("frames", {{"type", "log"}})}, {"yaxis", Axis("arcsec", {{"type", "log"}})}};
  out.push_back(FigureBlock(kPlanAccuracy, att));
  out.push_back(TableBlock(table));
  const json& fill = plan.at("field_fill");
  Figure kf;
  kf.id = "plan-kf";
  kf.title = "Field fill K_f per frame and cumulative";
  kf.caption = "Cells of the grid holding at least one predicted star (paper: one frame 0.46, 30 frames of a rotation "
               "series 0.99).";
  json idx = json::array();
  for (size_t i = 0; i < fill.at("kf").size(); ++i) idx.push_back(i + 1);
  kf.data = {{{"type", "scatter"}, {"mode", "lines"}, {"name", "per frame"}, {"x", idx}, {"y", fill.at("kf")}},
             {{"type", "scatter"}, {"mode", "lines"}, {"name", "cumulative"}, {"x", idx}, {"y", fill.at("cumulative_kf")}}};
  kf.layout = {{"xaxis", Axis("frame")}, {"yaxis", Axis("K_f", {{"range", {0, 1.02}}})}};
  out.push_back(FigureBlock(kPlanFill, kf));
  Figure cells;
  cells.id = "plan-cells";
  cells.title = "Predicted points per cell over the whole plan";
  cells.caption = "Grid cells of the sensor, row 0 at the top.";
  cells.data = {{{"type", "heatmap"}, {"z", fill.at("points_per_cell")}, {"colorscale", "Blues"},
                 {"colorbar", {{"title", {{"text", "points"}}}}}}};
  cells.layout = {{"xaxis", Axis("cell column")}, {"yaxis", Axis("cell row", {{"autorange", "reversed"}})}};
  out.push_back(FigureBlock(kPlanFill, cells));
  return out;
}

}  // namespace

std::string PlanReportHtml(const json& plan, const std::string& plotly_js_path) {
  std::vector<ReportBlock> blocks;
  try {
    blocks = PlanBlocks(plan);
  } catch (const json::exception& e) {
    throw InputError("plan.json", std::string("malformed plan: ") + e.what());
  }
  const std::string plotly_js = ReadPlotlyJs(plotly_js_path);
  const json& p = plan.at("predicted");
  const std::string summary = fmt::format(
      "starcal {}; {} planned frames, {} predicted stars, K_f {}.", STARCAL_VERSION, Cell(p.at("frames"), 6),
      Cell(p.at("stars"), 8), Cell(p.at("field_fill_kf"), 3));
  int figures = 0;
  return HtmlPage("starcal campaign plan", summary, blocks, plotly_js, &figures);
}

}  // namespace starcal::report
