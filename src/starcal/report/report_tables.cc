// The parameter table (with 1-sigma and validity range), accuracy against a truth, the
// generic drawing of analysis/ files, the shared helpers and the block order of the page.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

#include <fmt/format.h>

#include "starcal/camera/polynomial_distortion.h"
#include "starcal/report/accuracy_table.h"
#include "starcal/report/analysis_figures.h"
#include "starcal/report/report_figures.h"

namespace starcal::report {

using nlohmann::json;

json Rounded(double value, int digits) {
  if (!std::isfinite(value)) return nullptr;
  if (value == 0) return 0.0;
  return std::stod(fmt::format("{:.{}g}", value, digits));
}

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

ReportBlock NoteBlock(const std::string& section, const std::string& text) {
  return {section, std::nullopt, "<p class=\"note\">" + HtmlEscape(text) + "</p>"};
}

ReportBlock FigureBlock(const std::string& section, Figure figure) {
  return {section, std::move(figure), ""};
}

json Axis(const std::string& title, json extra) {
  json a = {{"title", {{"text", title}}}};
  a.update(extra);
  return a;
}

namespace {

const char* kParameters = "Parameters";
const char* kAnalysis = "Analyses";

double Num(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_number() ? j[key].get<double>() : NAN;
}

std::string Fmt(double v, const char* spec = "{:.6g}") {
  return std::isfinite(v) ? fmt::format(fmt::runtime(spec), v) : "-";
}

}  // namespace

std::string Row(const std::vector<std::string>& cells, bool header) {
  std::string r = "<tr>";
  for (const auto& c : cells) r += (header ? "<th>" : "<td>") + HtmlEscape(c) + (header ? "</th>" : "</td>");
  return r + "</tr>";
}

std::string Table(const std::string& caption, const std::vector<std::string>& header,
                  const std::vector<std::vector<std::string>>& rows) {
  std::string t = "<table><caption>" + HtmlEscape(caption) + "</caption>" + Row(header, true);
  for (const auto& r : rows) t += Row(r);
  return t + "</table>";
}

namespace {

// Map files (columns x_px, y_px and pairs like dx_*_um / dy_*_um): one arrow map per pair (at
// most 3), grouped by the class or series column. False when the file is not a map.
bool AddAnalysisMaps(const ReportInputs& in, const AnalysisFile& a, int n, std::vector<ReportBlock>* out) {
  const CsvTable& t = *a.table;
  if (!t.HasColumn("x_px") || !t.HasColumn("y_px") || t.num_rows() == 0) return false;
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t c = 0; c < t.header().size() && pairs.size() < 3; ++c) {
    std::string partner = t.header()[c];
    const size_t p = partner.find("dx");
    if (p == std::string::npos) continue;
    partner.replace(p, 2, "dy");
    if (t.HasColumn(partner)) pairs.emplace_back(c, t.Column(partner));
  }
  if (pairs.empty()) return false;
  const std::string group_column = t.HasColumn("class") ? "class" : t.HasColumn("series") ? "series" : "";
  const size_t cx = t.Column("x_px"), cy = t.Column("y_px");
  auto number = [&](size_t r, size_t c) {
    const std::string& f = t.Field(r, c);
    char* end = nullptr;
    const double v = f.empty() ? NAN : std::strtod(f.c_str(), &end);
    return end && *end == '\0' ? v : NAN;
  };
  std::vector<double> xs;
  for (size_t r = 0; r < t.num_rows(); ++r) xs.push_back(number(r, cx));
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  const double spacing_px = xs.size() > 1 ? (xs.back() - xs.front()) / (xs.size() - 1) : in.camera.sensor.width_px / 10.0;
  for (const auto& [cdx, cdy] : pairs) {
    std::map<std::string, ArrowGroup> groups;
    for (size_t r = 0; r < t.num_rows(); ++r) {
      const Eigen::Vector2d base(number(r, cx), number(r, cy)), v(number(r, cdx), number(r, cdy));
      if (!base.allFinite() || !v.allFinite()) continue;
      const std::string g = group_column.empty() ? "" : t.Field(r, t.Column(group_column));
      auto& group = groups[g];
      group.name = group_column.empty() ? t.header()[cdx] : group_column + " " + g;
      group.arrows.push_back({base, v, fmt::format("{}<br>({:.0f}, {:.0f}) px: ({:.4f}, {:.4f}) um", group.name,
                                                   base.x(), base.y(), v.x(), v.y())});
    }
    std::vector<ArrowGroup> list;
    for (auto& [k, g] : groups) list.push_back(std::move(g));
    std::string scale;
    Figure fig = ArrowMap(fmt::format("fig-analysis-{}-{}", n, cdx), list, in.camera.sensor.width_px,
                          in.camera.sensor.height_px, spacing_px, &scale);
    fig.title = "analysis/" + a.name + ": " + t.header()[cdx] + ", " + t.header()[cdy];
    fig.caption = "Arrows from each grid point" + (group_column.empty() ? "" : ", one colour per " + group_column) +
                  "; " + scale + " (scale arrow at the top left).";
    out->push_back(FigureBlock(kAnalysis, std::move(fig)));
  }
  return true;
}

}  // namespace

void AddParameterBlocks(const ReportInputs& in, std::vector<ReportBlock>* out) {
  const json& c = in.calibration;
  const json unc = c.value("uncertainty", json::object());
  const json fit = c.value("fit", json::object());
  const auto& cam = in.camera;
  const Eigen::Vector2d pp_px = cam.principal_point_px();
  std::vector<std::vector<std::string>> rows = {
      {"focal length f", Fmt(cam.focal_length_mm, "{:.6f}") + " mm", Fmt(Num(unc, "focal_length_um"), "{:.4f}") + " um"},
      {"principal point x0", Fmt(pp_px.x(), "{:.3f}") + " px (" + Fmt(cam.principal_point_mm.x() * 1e3, "{:+.3f}") + " um)",
       Fmt(Num(unc, "principal_point_x_px"), "{:.4f}") + " px (" + Fmt(Num(unc, "principal_point_x_um"), "{:.4f}") + " um)"},
      {"principal point y0", Fmt(pp_px.y(), "{:.3f}") + " px (" + Fmt(cam.principal_point_mm.y() * 1e3, "{:+.3f}") + " um)",
       Fmt(Num(unc, "principal_point_y_px"), "{:.4f}") + " px (" + Fmt(Num(unc, "principal_point_y_um"), "{:.4f}") + " um)"},
      {"sensor", fmt::format("{} x {} px, pitch {:g} um", cam.sensor.width_px, cam.sensor.height_px, cam.sensor.pixel_pitch_um), ""},
      {"distortion", std::string(camera::DistortionKindName(cam.distortion_kind)) +
                         (cam.distortion_kind == camera::DistortionKind::kPolynomial ? fmt::format(", degree {}", cam.polynomial_degree) : ""), ""},
      {"method", fit.value("method", std::string("?")), ""},
      {"frames used / total", Fmt(Num(fit, "frames_used"), "{:.0f}") + " / " + Fmt(Num(fit, "frames_total"), "{:.0f}"), ""},
      {"stars used / rejected", Fmt(Num(fit, "observations"), "{:.0f}") + " / " + Fmt(Num(fit, "rejected"), "{:.0f}"), ""},
      {"residual RMS (corrected)", Fmt(Num(fit, "residual_rms_um"), "{:.4f}") + " um (" + Fmt(Num(fit, "residual_rms_px"), "{:.4f}") + " px)",
       "expected " + Fmt(Num(fit, "expected_rms_um"), "{:.4f}") + " um"},
      {"residual RMS (no distortion correction)", Fmt(Num(fit, "residual_rms_uncorrected_um"), "{:.4f}") + " um", ""}};
  out->push_back({kParameters, std::nullopt, Table("Calibrated parameters (1-sigma)", {"parameter", "value", "1-sigma"}, rows)});

  if (fit.contains("series") && fit["series"].is_array()) {
    std::vector<std::vector<std::string>> srows;
    for (const auto& s : fit["series"]) {
      const json pp = s.value("principal_point_offset_mm", json::array({NAN, NAN}));
      const json spp = s.value("sigma_principal_point_um", json::array({NAN, NAN}));
      auto at = [](const json& a, int i) { return a.is_array() && a.size() > size_t(i) && a[i].is_number() ? a[i].get<double>() : NAN; };
      srows.push_back({s.value("series", ""), Fmt(Num(s, "frames"), "{:.0f}"), Fmt(Num(s, "focal_length_mm"), "{:.6f}"),
                       Fmt(Num(s, "sigma_focal_length_um"), "{:.4f}"), Fmt(at(pp, 0) * 1e3, "{:+.3f}"),
                       Fmt(at(spp, 0), "{:.4f}"), Fmt(at(pp, 1) * 1e3, "{:+.3f}"), Fmt(at(spp, 1), "{:.4f}")});
    }
    out->push_back({kParameters, std::nullopt,
                    Table("Per series", {"series", "frames", "f (mm)", "1-sigma f (um)", "x0 offset (um)", "1-sigma (um)",
                                         "y0 offset (um)", "1-sigma (um)"}, srows)});
  }

  const json valid = c.value("valid_for", json::object());
  std::vector<std::vector<std::string>> vrows;
  if (valid.contains("field_px")) {
    const json& f = valid["field_px"];
    vrows.push_back({"field covered by used stars",
                     fmt::format("x {} .. {} px, y {} .. {} px", Fmt(Num(f, "x_min_px"), "{:.1f}"), Fmt(Num(f, "x_max_px"), "{:.1f}"),
                                 Fmt(Num(f, "y_min_px"), "{:.1f}"), Fmt(Num(f, "y_max_px"), "{:.1f}"))});
  }
  const json temperatures = valid.value("temperatures_c", json::object());
  for (const auto& [name, range] : temperatures.items())
    vrows.push_back({"temperature " + name, Fmt(Num(range, "min_c"), "{:.2f}") + " .. " + Fmt(Num(range, "max_c"), "{:.2f}") + " C"});
  if (c.contains("temperature_model")) vrows.push_back({"temperature model", c["temperature_model"].value("type", std::string("?"))});
  out->push_back({kParameters, std::nullopt, Table("Validity range of the calibration", {"quantity", "range"}, vrows)});

  if (cam.distortion_kind == camera::DistortionKind::kPolynomial && c.contains("distortion")) {
    std::map<std::string, double> sigma;
    for (const auto& t : unc.value("distortion_coefficients", json::array()))
      sigma[t.value("axis", "") + ":" + t.value("term", "")] = Num(t, "sigma_um");
    std::vector<std::vector<std::string>> drows;
    for (const auto& t : c["distortion"].value("terms", json::array())) {
      const auto it = sigma.find(t.value("axis", "") + ":" + t.value("term", ""));
      drows.push_back({t.value("axis", ""), t.value("term", ""), Fmt(Num(t, "coefficient_um"), "{:.5f}"),
                       it == sigma.end() ? "-" : Fmt(it->second, "{:.5f}")});
    }
    out->push_back({kParameters, std::nullopt,
                    "<details><summary>Distortion coefficients (" + std::to_string(drows.size()) + ")</summary>" +
                        Table("Polynomial terms in s = u/R, t = v/R; " + c["distortion"].value("gauge", std::string()),
                              {"axis", "term", "coefficient (um)", "1-sigma (um)"}, drows) + "</details>"});
  }
  if (!in.accuracy.is_null()) {
    out->push_back({kParameters, std::nullopt, AccuracyTablesHtml(in.accuracy)});
  } else {
    out->push_back(NoteBlock(kParameters, "No accuracy.json (no --truth given): no comparison with a truth."));
  }
}

void AddAnalysisBlocks(const ReportInputs& in, std::vector<ReportBlock>* out) {
  // The analyses of SPEC section 7 that come from analysis/ files (issue 5), by name keyword.
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"temperature", "f, x0, y0 against temperature sensors and temperature difference maps"},
      {"classes", "per-spectral-class distortion differences with star counts"},
      {"exposure", "attitude scatter and residuals per exposure"},
      {"design", "differences from a theoretical (design) distortion grid"},
      {"fill", "field fill and frame selection"},
      {"repeatab", "series repeatability of x0, y0, f"}};
  for (const auto& [key_binding, what] : expected) {
    const std::string& key = key_binding;  // lambdas cannot capture structured bindings in C++17
    const bool found = std::any_of(in.analysis.begin(), in.analysis.end(),
                                   [&](const AnalysisFile& a) { return a.name.find(key) != std::string::npos; });
    if (!found) out->push_back(NoteBlock(kAnalysis, "Not drawn: " + what + " (no analysis/*" + key + "* file in this folder)."));
  }
  int n = 0;
  for (const auto& a : in.analysis) {
    ++n;
    if (a.table) {
      const CsvTable& t = *a.table;
      // Difference files as arrow maps; the others the figure the registry gives them (what the
      // paper plots, analysis_figures.h), or none: their table below.
      if (!AddAnalysisMaps(in, a, n, out))
        if (std::optional<Figure> fig = AnalysisFigure(a)) out->push_back(FigureBlock(kAnalysis, std::move(*fig)));
      std::vector<std::vector<std::string>> rows;
      for (size_t r = 0; r < t.num_rows() && r < 40; ++r) {
        std::vector<std::string> row;
        for (size_t c = 0; c < t.header().size(); ++c) row.push_back(t.Field(r, c));
        rows.push_back(row);
      }
      out->push_back({kAnalysis, std::nullopt,
                      "<details><summary>analysis/" + HtmlEscape(a.name) + fmt::format(" ({} rows)", t.num_rows()) +
                          "</summary>" + Table(t.num_rows() > 40 ? "first 40 rows" : "", t.header(), rows) + "</details>"});
    } else {
      std::string text = a.json.dump(2);
      if (text.size() > 6000) text = text.substr(0, 6000) + "\n...";
      out->push_back({kAnalysis, std::nullopt,
                      "<details><summary>analysis/" + HtmlEscape(a.name) + "</summary><pre>" + HtmlEscape(text) + "</pre></details>"});
    }
  }
}

std::vector<ReportBlock> BuildReportBlocks(const ReportInputs& in, const ReportOptions& o) {
  std::vector<ReportBlock> blocks;
  AddParameterBlocks(in, &blocks);
  AddFillBlocks(in, o, &blocks);
  AddIntrinsicsBlocks(in, &blocks);
  AddResidualBlocks(in, &blocks);
  AddAttitudeBlocks(in, &blocks);
  AddVectorFieldBlocks(in, o, &blocks);
  AddDistortionBlocks(in, o, &blocks);
  AddAnalysisBlocks(in, &blocks);
  for (const auto& note : in.notes) blocks.push_back(NoteBlock("Inputs", note));
  return blocks;
}

}  // namespace starcal::report
