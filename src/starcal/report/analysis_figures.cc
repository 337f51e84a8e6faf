#include "starcal/report/analysis_figures.h"

#include <cmath>
#include <cstdlib>

namespace starcal::report {

using nlohmann::json;

const std::vector<AnalysisFigureSpec>& AnalysisFigureSpecs() {
  static const std::vector<AnalysisFigureSpec> specs = {
      {"accuracy_frames.csv",
       "Attitude error per frame against the series track (fig. 11)",
       "Each frame's attitude minus the fitted track of its series (platform rotation or sidereal drift), camera "
       "axes; filled markers with the distortion correction, open markers without. The boresight roll Z is on the right axis.",
       "", "frame index", false, "frame_id", "markers",
       {{"error_x_arcsec", "X", "", false, false},
        {"error_y_arcsec", "Y", "", false, false},
        {"error_z_arcsec", "Z (boresight)", "", true, false},
        {"error_uncorrected_x_arcsec", "X uncorrected", "", false, true},
        {"error_uncorrected_y_arcsec", "Y uncorrected", "", false, true},
        {"error_uncorrected_z_arcsec", "Z uncorrected", "", true, true}},
       "X, Y error (arcsec)", "Z error (arcsec)"},
      {"accuracy_exposures.csv",
       "Attitude scatter per exposure: measured and predicted (fig. 11)",
       "RMS over the frames of each exposure of the attitude error about the series track, with the "
       "distortion correction, beside the 1-sigma predicted by the attitude covariance (calibration fixed).",
       "exposure_ms", "exposure (ms)", true, "frames", "markers",
       {{"scatter_x_arcsec", "X measured", "", false, false},
        {"scatter_y_arcsec", "Y measured", "", false, false},
        {"predicted_x_arcsec", "X predicted", "", false, true},
        {"predicted_y_arcsec", "Y predicted", "", false, true},
        {"scatter_z_arcsec", "Z measured", "", true, false},
        {"predicted_z_arcsec", "Z predicted", "", true, true}},
       "X, Y scatter (arcsec)", "Z scatter (arcsec)"},
      {"classes.csv",
       "Distortion of each spectral class against the mean: radial difference at the sensor edge (fig. 17)",
       "Each class's own distortion fit minus the all-star fit, radial component at the half diagonal, with its "
       "1-sigma; hover for the star count.",
       "class", "spectral class", true, "stars", "markers",
       {{"edge_radial_vs_mean_um", "radial difference at the edge", "edge_radial_vs_mean_sigma_um", false, false},
        {"max_vs_mean_um", "largest difference over the sensor", "", false, true}},
       "difference (um)", ""},
      {"repeatability.csv",
       "Series repeatability: x0, y0, f of each series against the first",
       "Differences of each series' principal point and focal length from the first series, with the 1-sigma of "
       "each series' fit.",
       "series", "series", true, "temperature_c", "markers",
       {{"dx0_um", "x0", "x0_sigma_um", false, false},
        {"dy0_um", "y0", "y0_sigma_um", false, false},
        {"df_um", "f", "f_sigma_um", false, false}},
       "difference from the first series (um)", ""},
      {"temperature_distortion_summary.csv",
       "Distortion differences between temperatures: f per temperature and f fixed (fig. 15-16)",
       "RMS and largest difference over the sensor of each series' distortion from the reference series', with "
       "f fitted per series (filled markers) and with f held at the reference value (open markers).",
       "delta_temperature_c", "temperature difference from the reference series (C)", false, "series",
       "markers",
       {{"rms_f_per_series_um", "RMS, f per series", "", false, false},
        {"max_f_per_series_um", "max, f per series", "", false, false},
        {"rms_f_fixed_um", "RMS, f fixed", "", false, true},
        {"max_f_fixed_um", "max, f fixed", "", false, true}},
       "distortion difference (um)", ""},
  };
  return specs;
}

namespace {

// A number of the table as JSON, null when empty, "nan" or not a number.
json Value(const CsvTable& t, size_t row, size_t column) {
  const std::string& f = t.Field(row, column);
  if (f.empty()) return nullptr;
  char* end = nullptr;
  const double v = std::strtod(f.c_str(), &end);
  if (!end || *end != '\0' || !std::isfinite(v)) return nullptr;
  return Rounded(v, 6);
}

}  // namespace

std::optional<Figure> AnalysisFigure(const AnalysisFile& file) {
  if (!file.table) return std::nullopt;
  const CsvTable& t = *file.table;
  const AnalysisFigureSpec* spec = nullptr;
  for (const auto& s : AnalysisFigureSpecs())
    if (s.file == file.name) spec = &s;
  // One row (one exposure, one series pair) is a number, not a figure: its table shows it.
  if (!spec || t.num_rows() < 2) return std::nullopt;
  if (!spec->x_column.empty() && !t.HasColumn(spec->x_column)) return std::nullopt;
  if (!spec->label_column.empty() && !t.HasColumn(spec->label_column)) return std::nullopt;
  json x = json::array(), labels = json::array();
  for (size_t r = 0; r < t.num_rows(); ++r) {
    if (spec->x_column.empty()) x.push_back(r);
    else if (spec->x_is_category) x.push_back(t.Field(r, t.Column(spec->x_column)));
    else x.push_back(Value(t, r, t.Column(spec->x_column)));
    labels.push_back(spec->label_column.empty() ? "" : spec->label_column + " " + t.Field(r, t.Column(spec->label_column)));
  }
  Figure fig;
  fig.id = "fig-analysis-" + file.name.substr(0, file.name.rfind('.'));
  fig.title = spec->title;
  fig.caption = spec->caption + " (analysis/" + file.name + ")";
  bool right = false;
  for (const AnalysisTrace& tr : spec->traces) {
    if (!t.HasColumn(tr.column)) continue;
    json y = json::array(), err = json::array();
    for (size_t r = 0; r < t.num_rows(); ++r) {
      y.push_back(Value(t, r, t.Column(tr.column)));
      if (!tr.error_column.empty() && t.HasColumn(tr.error_column)) err.push_back(Value(t, r, t.Column(tr.error_column)));
    }
    json trace = {{"type", spec->kind == "bar" ? "bar" : "scatter"}, {"x", x}, {"y", y}, {"name", tr.name}};
    if (spec->kind != "bar") trace["mode"] = spec->kind;
    if (!spec->label_column.empty()) trace["text"] = labels;
    if (!err.empty()) trace["error_y"] = {{"type", "data"}, {"array", err}, {"visible", true}};
    if (tr.dashed) {
      if (spec->kind == "bar") trace["marker"] = {{"pattern", {{"shape", "/"}}}};
      else trace["marker"] = {{"symbol", "circle-open"}};
    }
    if (tr.right_axis) {
      trace["yaxis"] = "y2";
      right = true;
    }
    fig.data.push_back(trace);
  }
  if (fig.data.empty()) return std::nullopt;
  json xaxis = Axis(spec->x_title, spec->x_is_category ? json{{"type", "category"}} : json::object());
  fig.layout = {{"xaxis", xaxis}, {"yaxis", Axis(spec->y_title)}, {"height", 380},
                {"legend", {{"orientation", "h"}, {"y", -0.25}}}};
  if (spec->kind == "bar") fig.layout["barmode"] = "group";
  if (right) fig.layout["yaxis2"] = Axis(spec->y2_title, {{"overlaying", "y"}, {"side", "right"}});
  return fig;
}

}  // namespace starcal::report
