// Figures over frames: field fill, x0/y0/f per frame and per series, f against temperature,
// residual RMS per frame and per exposure, attitude 1-sigma.
#include "starcal/report/report_figures.h"

#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>

#include "starcal/report/report_data.h"

namespace starcal::report {

using nlohmann::json;

namespace {

const char* kFill = "Field fill";
const char* kIntrinsics = "Principal point and focal length";
const char* kResiduals = "Residuals";
const char* kAttitude = "Attitude";

// Frame index axis with the frame ids as hover text.
json FrameIds(const ReportInputs& in) {
  json ids = json::array();
  for (const auto& f : in.frames) ids.push_back(f.frame_id);
  return ids;
}

std::string ExposureLabel(double exposure_ms) {
  return std::isfinite(exposure_ms) ? fmt::format("{:g} ms", exposure_ms) : "exposure ?";
}

}  // namespace

void AddFillBlocks(const ReportInputs& in, const ReportOptions& o, std::vector<ReportBlock>* out) {
  CellGrid grid{in.camera.sensor.width_px, in.camera.sensor.height_px, o.fill_cells_x, o.fill_cells_y};
  std::vector<Eigen::Vector2d> all_px;
  for (const auto& s : in.stars) all_px.push_back(s.measured_px);
  if (all_px.empty()) {
    out->push_back(NoteBlock(kFill, "No identified stars in stars.csv: no fill map."));
    return;
  }
  const FillMap map = ComputeFillMap(all_px, grid);
  Figure fig;
  fig.id = "fig-fill-map";
  fig.title = fmt::format("Fill map: identified stars per cell ({} x {}), K_f = {:.3f}",
                          grid.cells_x, grid.cells_y, map.fill_coefficient);
  fig.caption = fmt::format("{} stars of {} frames; {} of {} cells hold at least one star (paper "
                            "eq. 2). Hover a star for its catalogue id, frame and magnitude.",
                            in.stars.size(), in.frames.size(), map.occupied_cells, grid.num_cells());
  json xs = json::array(), ys = json::array(), z = json::array();
  for (int c = 0; c < grid.cells_x; ++c) xs.push_back(Rounded(grid.CellCentrePx(c, 0).x(), 6));
  for (int r = 0; r < grid.cells_y; ++r) {
    ys.push_back(Rounded(grid.CellCentrePx(0, r).y(), 6));
    json row = json::array();
    for (int c = 0; c < grid.cells_x; ++c) row.push_back(map.counts[r * grid.cells_x + c]);
    z.push_back(row);
  }
  fig.data.push_back({{"type", "heatmap"}, {"x", xs}, {"y", ys}, {"z", z}, {"colorscale", "Blues"},
                      {"colorbar", {{"title", {{"text", "stars"}}}}},
                      {"hovertemplate", "cell centre (%{x}, %{y}) px<br>%{z} stars<extra></extra>"}});
  const size_t stride = std::max<size_t>(1, (in.stars.size() + o.max_star_points - 1) / o.max_star_points);
  json sx = json::array(), sy = json::array(), text = json::array();
  for (size_t i = 0; i < in.stars.size(); i += stride) {
    const auto& s = in.stars[i];
    sx.push_back(Rounded(s.measured_px.x(), 6));
    sy.push_back(Rounded(s.measured_px.y(), 6));
    text.push_back(fmt::format("star {} ({}, mag {:.2f})<br>frame {}", s.catalog_id,
                               std::string(1, s.spectral_class), s.mag, s.frame_id));
  }
  fig.data.push_back({{"type", "scatter"}, {"mode", "markers"}, {"x", sx}, {"y", sy}, {"text", text},
                      {"name", stride > 1 ? fmt::format("stars (every {}th)", stride) : "stars"},
                      {"marker", {{"size", 3}, {"color", "rgba(200,60,20,0.6)"}}},
                      {"hovertemplate", "%{text}<br>(%{x:.1f}, %{y:.1f}) px<extra></extra>"}});
  fig.layout = {{"xaxis", Axis("x (px)", {{"range", {0, grid.width_px}}, {"constrain", "domain"}})},
                {"yaxis", Axis("y (px)", {{"range", {grid.height_px, 0}}, {"scaleanchor", "x"}})},
                {"showlegend", false}, {"height", 560}};
  out->push_back(FigureBlock(kFill, std::move(fig)));

  // K_f per frame and cumulatively per series (frame order of frames.csv).
  std::vector<std::vector<Eigen::Vector2d>> per_frame(in.frames.size());
  for (const auto& s : in.stars)
    if (s.frame_index >= 0) per_frame[s.frame_index].push_back(s.measured_px);
  std::map<std::string, std::vector<Eigen::Vector2d>> cumulative;
  json idx = json::array(), kf = json::array(), kcum = json::array();
  for (size_t i = 0; i < in.frames.size(); ++i) {
    auto& acc = cumulative[in.frames[i].series];
    acc.insert(acc.end(), per_frame[i].begin(), per_frame[i].end());
    idx.push_back(i);
    kf.push_back(Rounded(ComputeFillMap(per_frame[i], grid).fill_coefficient, 4));
    kcum.push_back(Rounded(ComputeFillMap(acc, grid).fill_coefficient, 4));
  }
  Figure k;
  k.id = "fig-fill-per-frame";
  k.title = "K_f per frame and accumulated over each series";
  k.caption = "One frame alone and all frames of its series up to it (the paper's frame selection).";
  const json ids = FrameIds(in);
  k.data.push_back({{"type", "scatter"}, {"mode", "lines+markers"}, {"x", idx}, {"y", kf}, {"text", ids},
                    {"name", "single frame"}, {"hovertemplate", "%{text}: K_f %{y}<extra>frame</extra>"}});
  k.data.push_back({{"type", "scatter"}, {"mode", "lines"}, {"x", idx}, {"y", kcum}, {"text", ids},
                    {"name", "series so far"}, {"hovertemplate", "%{text}: K_f %{y}<extra>series</extra>"}});
  k.layout = {{"xaxis", Axis("frame index")}, {"yaxis", Axis("K_f", {{"range", {0, 1.02}}})}, {"height", 360}};
  out->push_back(FigureBlock(kFill, std::move(k)));
}

// Per-frame x0, y0, f of the series analyses (analysis/temperature_frames.csv: attitude + x0, y0,
// f and attitude + f fits of each frame with the calibrated distortion applied) in the layout of
// the stepwise fit.details: x0, y0 as "step1" (6-parameter fit), f as "step2" (x0, y0 fixed).
// Null when the file is absent.
json DetailsFromAnalysis(const ReportInputs& in) {
  const AnalysisFile* file = nullptr;
  for (const auto& a : in.analysis)
    if (a.name == "temperature_frames.csv" && a.table) file = &a;
  if (!file) return json();
  const CsvTable& t = *file->table;
  for (const char* c : {"frame_id", "series", "f_mm", "f_sigma_um", "x0_px", "y0_px", "x0_sigma_um", "y0_sigma_um"})
    if (!t.HasColumn(c)) return json();
  std::map<std::string, json> frames_of_series;
  std::vector<std::string> order;
  for (size_t r = 0; r < t.num_rows(); ++r) {
    const std::string series = t.Field(r, t.Column("series"));
    if (!frames_of_series.count(series)) order.push_back(series), frames_of_series[series] = json::array();
    const Eigen::Vector2d pp_um =
        in.camera.sensor.SensorMmFromPixel({t.Number(r, t.Column("x0_px")), t.Number(r, t.Column("y0_px"))}) * 1e3;
    frames_of_series[series].push_back({{"frame_id", t.Field(r, t.Column("frame_id"))},
                                        {"step1_x0_offset_um", pp_um.x()},
                                        {"step1_sigma_x0_um", t.Number(r, t.Column("x0_sigma_um"))},
                                        {"step1_y0_offset_um", pp_um.y()},
                                        {"step1_sigma_y0_um", t.Number(r, t.Column("y0_sigma_um"))},
                                        {"step2_f_mm", t.Number(r, t.Column("f_mm"))}});
  }
  json details = json::array();
  for (const auto& s : order) details.push_back({{"series", s}, {"frames", frames_of_series[s]}});
  return details;
}

void AddIntrinsicsBlocks(const ReportInputs& in, std::vector<ReportBlock>* out) {
  // Per frame: the stepwise method's per-frame fits (calibration.json fit.details), or else the
  // per-frame fits of the series analyses.
  const json* details = nullptr;
  const auto& fit = in.calibration.contains("fit") ? in.calibration["fit"] : json();
  if (fit.is_object() && fit.contains("details") && fit["details"].contains("series"))
    details = &fit["details"]["series"];
  const json analysis_details = DetailsFromAnalysis(in);
  const bool from_analysis = !(details && details->is_array() && !details->empty()) && !analysis_details.empty();
  if (from_analysis) details = &analysis_details;
  std::map<std::string, double> exposure_of;
  for (const auto& f : in.frames) exposure_of[f.frame_id] = f.exposure_ms;
  if (details && details->is_array() && !details->empty()) {
    Figure fig;
    fig.id = "fig-intrinsics-per-frame";
    if (from_analysis) {
      fig.title = "x0, y0 and f per frame (analysis/temperature_frames.csv), by series and exposure";
      fig.caption = "Each frame alone with the calibrated distortion applied: x0, y0 from the fit of attitude, "
                    "x0, y0, f; f from the fit of attitude and f with the series' x0, y0. Error bars: 1-sigma. "
                    "x0, y0 are offsets from the sensor centre.";
    } else {
      fig.title = "x0, y0 and f per frame (stepwise steps 1-2), by series and exposure";
      fig.caption = "Step 1 fits x0, y0, f per frame without distortion; step 2 fits f with x0, y0 "
                    "fixed. Error bars: 1-sigma. x0, y0 are offsets from the sensor centre.";
    }
    std::map<std::string, std::array<json, 9>> groups;  // "series, exposure" -> columns
    int index = 0;
    for (const auto& series : *details) {
      const std::string sname = series.value("series", "");
      for (const auto& f : series.value("frames", json::array())) {
        const std::string id = f.value("frame_id", "");
        const auto e = exposure_of.find(id);
        const std::string key = sname + ", " + ExposureLabel(e == exposure_of.end() ? NAN : e->second);
        auto& g = groups[key];
        for (auto& col : g)
          if (col.is_null()) col = json::array();
        auto num = [&](const char* k) { return f.contains(k) && f[k].is_number() ? f[k].get<double>() : NAN; };
        g[0].push_back(index++);
        g[1].push_back(id);
        g[2].push_back(Rounded(num("step1_x0_offset_um")));
        g[3].push_back(Rounded(num("step1_sigma_x0_um"), 3));
        g[4].push_back(Rounded(num("step1_y0_offset_um")));
        g[5].push_back(Rounded(num("step1_sigma_y0_um"), 3));
        g[6].push_back(Rounded(num("step1_f_mm"), 10));
        g[7].push_back(Rounded(num("step1_sigma_f_um") * 1e-3, 3));
        g[8].push_back(Rounded(num("step2_f_mm"), 10));
      }
    }
    for (const auto& group : groups) {
      const std::string& key = group.first;  // a named reference: lambdas cannot capture bindings in C++17
      const auto& g = group.second;
      auto trace = [&](const json& y, const json& err, const char* axis, const std::string& name, bool legend) {
        json t = {{"type", "scatter"}, {"mode", "markers"}, {"x", g[0]}, {"y", y}, {"text", g[1]},
                  {"yaxis", axis}, {"name", name}, {"legendgroup", name}, {"showlegend", legend},
                  {"hovertemplate", "%{text}: %{y}<extra>" + name + "</extra>"}};
        if (!err.is_null()) t["error_y"] = {{"type", "data"}, {"array", err}, {"visible", true}};
        return t;
      };
      fig.data.push_back(trace(g[2], g[3], "y", key, true));
      fig.data.push_back(trace(g[4], g[5], "y2", key, false));
      if (!from_analysis) fig.data.push_back(trace(g[6], g[7], "y3", key + " step 1", false));
      json step2 = trace(g[8], json(), "y3", key + (from_analysis ? " f" : " step 2"), true);
      step2["marker"] = {{"symbol", "x"}, {"size", 5}};
      fig.data.push_back(step2);
    }
    fig.layout = {{"grid", {{"rows", 3}, {"columns", 1}, {"pattern", "coupled"}}},
                  {"xaxis", Axis("frame index")}, {"yaxis", Axis("x0 offset (um)")},
                  {"yaxis2", Axis("y0 offset (um)")}, {"yaxis3", Axis("f (mm)", {{"tickformat", ".5f"}})},
                  {"height", 720}};
    out->push_back(FigureBlock(kIntrinsics, std::move(fig)));
    AddTemperatureFigure(in, *details, out);
  } else {
    out->push_back(NoteBlock(kIntrinsics, "x0, y0, f per frame: not available (the " +
                                              fit.value("method", std::string("?")) +
                                              " method fits them per series; run with --method stepwise)."));
    out->push_back(NoteBlock(kIntrinsics, "f against temperature: needs per-frame f (--method stepwise)."));
  }
  // Per series: fit.series.
  if (fit.is_object() && fit.contains("series") && fit["series"].is_array() && !fit["series"].empty()) {
    Figure fig;
    fig.id = "fig-intrinsics-per-series";
    fig.title = "x0, y0 and f per series (1-sigma)";
    fig.caption = "The calibration's per-series intrinsics; x0, y0 are offsets from the sensor centre.";
    json names = json::array(), x0 = json::array(), sx0 = json::array(), y0 = json::array(),
         sy0 = json::array(), f = json::array(), sf = json::array();
    for (const auto& s : fit["series"]) {
      names.push_back(s.value("series", ""));
      const auto pp = s.value("principal_point_offset_mm", json::array({NAN, NAN}));
      const auto spp = s.value("sigma_principal_point_um", json::array({NAN, NAN}));
      x0.push_back(Rounded(pp[0].get<double>() * 1e3));
      y0.push_back(Rounded(pp[1].get<double>() * 1e3));
      sx0.push_back(Rounded(spp[0].is_number() ? spp[0].get<double>() : NAN, 3));
      sy0.push_back(Rounded(spp[1].is_number() ? spp[1].get<double>() : NAN, 3));
      f.push_back(Rounded(s.value("focal_length_mm", NAN), 10));
      sf.push_back(Rounded(s.value("sigma_focal_length_um", NAN) * 1e-3, 3));
    }
    auto trace = [&](const json& y, const json& err, const char* xaxis, const char* yaxis, const char* name) {
      return json{{"type", "scatter"}, {"mode", "markers"}, {"x", names}, {"y", y}, {"xaxis", xaxis},
                  {"yaxis", yaxis}, {"name", name}, {"marker", {{"size", 9}}},
                  {"error_y", {{"type", "data"}, {"array", err}, {"visible", true}}}};
    };
    fig.data = json::array({trace(x0, sx0, "x", "y", "x0 offset (um)"), trace(y0, sy0, "x2", "y2", "y0 offset (um)"),
                            trace(f, sf, "x3", "y3", "f (mm)")});
    fig.layout = {{"grid", {{"rows", 1}, {"columns", 3}, {"pattern", "independent"}}},
                  {"yaxis", Axis("x0 offset (um)")}, {"yaxis2", Axis("y0 offset (um)")},
                  {"yaxis3", Axis("f (mm)", {{"tickformat", ".5f"}})}, {"showlegend", false}, {"height", 360}};
    out->push_back(FigureBlock(kIntrinsics, std::move(fig)));
  }
}

void AddResidualBlocks(const ReportInputs& in, std::vector<ReportBlock>* out) {
  std::vector<std::vector<Eigen::Vector2d>> corrected(in.frames.size()), uncorrected(in.frames.size());
  std::vector<double> star_exposure;
  std::vector<Eigen::Vector2d> all_corrected, all_uncorrected;
  for (const auto& s : in.stars) {
    if (!s.used || s.frame_index < 0) continue;
    corrected[s.frame_index].push_back(s.residual_um);
    uncorrected[s.frame_index].push_back(s.residual_uncorrected_um);
    star_exposure.push_back(in.frames[s.frame_index].exposure_ms);
    all_corrected.push_back(s.residual_um);
    all_uncorrected.push_back(s.residual_uncorrected_um);
  }
  if (all_corrected.empty()) {
    out->push_back(NoteBlock(kResiduals, "No stars used by the calibration: no residual statistics."));
    return;
  }
  Figure fig;
  fig.id = "fig-residual-rms-per-frame";
  fig.title = "Residual RMS per frame, with and without distortion correction";
  fig.caption = fmt::format("RMS per axis of the used stars; all frames: {:.4f} um corrected, {:.4f} um "
                            "uncorrected.", ResidualRmsPerAxisUm(all_corrected), ResidualRmsPerAxisUm(all_uncorrected));
  json idx = json::array(), rc = json::array(), ru = json::array();
  for (size_t i = 0; i < in.frames.size(); ++i) {
    idx.push_back(i);
    rc.push_back(Rounded(ResidualRmsPerAxisUm(corrected[i]), 5));
    ru.push_back(Rounded(ResidualRmsPerAxisUm(uncorrected[i]), 5));
  }
  const json ids = FrameIds(in);
  fig.data.push_back({{"type", "scatter"}, {"mode", "lines+markers"}, {"x", idx}, {"y", ru}, {"text", ids},
                      {"name", "without distortion correction"},
                      {"hovertemplate", "%{text}: %{y} um<extra>uncorrected</extra>"}});
  fig.data.push_back({{"type", "scatter"}, {"mode", "lines+markers"}, {"x", idx}, {"y", rc}, {"text", ids},
                      {"name", "with distortion correction"},
                      {"hovertemplate", "%{text}: %{y} um<extra>corrected</extra>"}});
  fig.layout = {{"xaxis", Axis("frame index")}, {"yaxis", Axis("residual RMS per axis (um)", {{"rangemode", "tozero"}})},
                {"height", 380}};
  out->push_back(FigureBlock(kResiduals, std::move(fig)));

  const auto by_exp_c = RmsPerAxisByKey(star_exposure, all_corrected);
  const auto by_exp_u = RmsPerAxisByKey(star_exposure, all_uncorrected);
  Figure e;
  e.id = "fig-residual-rms-per-exposure";
  e.title = "Residual RMS per exposure, with and without distortion correction";
  e.caption = "All used stars of the frames of each exposure time.";
  json labels = json::array(), vc = json::array(), vu = json::array();
  for (const auto& [k, v] : by_exp_c) {
    labels.push_back(ExposureLabel(k));
    vc.push_back(Rounded(v, 4));
    vu.push_back(Rounded(by_exp_u.at(k), 4));
  }
  e.data.push_back({{"type", "bar"}, {"x", labels}, {"y", vu}, {"name", "without correction"}});
  e.data.push_back({{"type", "bar"}, {"x", labels}, {"y", vc}, {"name", "with correction"}});
  e.layout = {{"barmode", "group"}, {"xaxis", Axis("exposure", {{"type", "category"}})},
              {"yaxis", Axis("residual RMS per axis (um)")}, {"height", 340}};
  out->push_back(FigureBlock(kResiduals, std::move(e)));
}

void AddAttitudeBlocks(const ReportInputs& in, std::vector<ReportBlock>* out) {
  json idx = json::array(), sig[3] = {json::array(), json::array(), json::array()};
  std::map<double, std::array<std::vector<double>, 3>> per_exposure;
  int finite = 0;
  for (size_t i = 0; i < in.frames.size(); ++i) {
    idx.push_back(i);
    const auto& s = in.frames[i].attitude_sigma_arcsec;
    for (int a = 0; a < 3; ++a) {
      sig[a].push_back(Rounded(s[a], 4));
      if (std::isfinite(s[a])) per_exposure[in.frames[i].exposure_ms][a].push_back(s[a]);
    }
    finite += std::isfinite(s[0]) ? 1 : 0;
  }
  if (finite == 0) {
    out->push_back(NoteBlock(kAttitude, "frames.csv has no attitude 1-sigma (no calibrated frames)."));
    return;
  }
  const char* names[3] = {"about X (cross-boresight)", "about Y (cross-boresight)", "about Z (boresight)"};
  Figure fig;
  fig.id = "fig-attitude-sigma-per-frame";
  fig.title = "Attitude 1-sigma per frame";
  fig.caption = "From each frame's attitude covariance (camera axes). Boresight roll is on the right axis.";
  const json ids = FrameIds(in);
  for (int a = 0; a < 3; ++a)
    fig.data.push_back({{"type", "scatter"}, {"mode", "lines+markers"}, {"x", idx}, {"y", sig[a]}, {"text", ids},
                        {"name", names[a]}, {"yaxis", a == 2 ? "y2" : "y"},
                        {"hovertemplate", std::string("%{text}: %{y} arcsec<extra>") + names[a] + "</extra>"}});
  fig.layout = {{"xaxis", Axis("frame index")}, {"yaxis", Axis("X, Y 1-sigma (arcsec)", {{"rangemode", "tozero"}})},
                {"yaxis2", Axis("Z 1-sigma (arcsec)", {{"overlaying", "y"}, {"side", "right"}, {"rangemode", "tozero"}})},
                {"legend", {{"orientation", "h"}, {"y", -0.2}}}, {"height", 400}};
  out->push_back(FigureBlock(kAttitude, std::move(fig)));

  Figure e;
  e.id = "fig-attitude-sigma-per-exposure";
  e.title = "Attitude 1-sigma per exposure (RMS over frames)";
  e.caption = "The predicted attitude accuracy per axis for each exposure time.";
  json labels = json::array();
  json vals[3] = {json::array(), json::array(), json::array()};
  for (const auto& [k, v] : per_exposure) {
    labels.push_back(ExposureLabel(k));
    for (int a = 0; a < 3; ++a) {
      double ss = 0;
      for (double x : v[a]) ss += x * x;
      vals[a].push_back(Rounded(v[a].empty() ? NAN : std::sqrt(ss / v[a].size()), 4));
    }
  }
  for (int a = 0; a < 3; ++a) e.data.push_back({{"type", "bar"}, {"x", labels}, {"y", vals[a]}, {"name", names[a]}});
  e.layout = {{"barmode", "group"}, {"xaxis", Axis("exposure", {{"type", "category"}})},
              {"yaxis", Axis("1-sigma (arcsec)")}, {"height", 340}};
  out->push_back(FigureBlock(kAttitude, std::move(e)));
}

void AddTemperatureFigure(const ReportInputs& in, const json& details, std::vector<ReportBlock>* out) {
  std::map<std::string, const FrameRow*> frame_of;
  for (const auto& f : in.frames) frame_of[f.frame_id] = &f;
  std::set<std::string> sensors;
  for (const auto& f : in.frames)
    for (const auto& [k, v] : f.temperatures_c) sensors.insert(k);
  if (sensors.empty()) {
    out->push_back(NoteBlock(kIntrinsics, "f against temperature: frames.csv has no temperature columns."));
    return;
  }
  Figure fig;
  fig.id = "fig-f-vs-temperature";
  fig.title = "f per frame (stepwise step 2, or the per-frame fit of the analyses) against each temperature sensor, with the fitted line";
  fig.caption = "Least-squares line per sensor; the legend gives slope +- 1-sigma and correlation r.";
  int axis = 0;
  for (const auto& sensor : sensors) {
    std::vector<double> t, f;
    json ids = json::array();
    for (const auto& series : details)
      for (const auto& fr : series.value("frames", json::array())) {
        const auto it = frame_of.find(fr.value("frame_id", ""));
        if (it == frame_of.end() || !fr.contains("step2_f_mm")) continue;
        const auto tc = it->second->temperatures_c.find(sensor);
        if (tc == it->second->temperatures_c.end()) continue;
        t.push_back(tc->second);
        f.push_back(fr["step2_f_mm"].get<double>());
        ids.push_back(it->first);
      }
    const LineFit line = FitLine(t, f);
    const std::string ax = axis == 0 ? "" : std::to_string(axis + 1);
    json jt = json::array(), jf = json::array();
    for (size_t i = 0; i < t.size(); ++i) jt.push_back(Rounded(t[i], 5)), jf.push_back(Rounded(f[i], 10));
    const std::string name = fmt::format("{}: {:.3f} +- {:.3f} um/C, r = {:.2f}", sensor, line.slope * 1e3,
                                         line.sigma_slope * 1e3, line.correlation);
    fig.data.push_back({{"type", "scatter"}, {"mode", "markers"}, {"x", jt}, {"y", jf}, {"text", ids},
                        {"xaxis", "x" + ax}, {"yaxis", "y" + ax}, {"name", name},
                        {"hovertemplate", "%{text}: %{x} C, f %{y} mm<extra></extra>"}});
    if (std::isfinite(line.slope) && !t.empty()) {
      const auto [lo, hi] = std::minmax_element(t.begin(), t.end());
      fig.data.push_back({{"type", "scatter"}, {"mode", "lines"}, {"x", {*lo, *hi}},
                          {"y", {line.intercept + line.slope * *lo, line.intercept + line.slope * *hi}},
                          {"xaxis", "x" + ax}, {"yaxis", "y" + ax}, {"showlegend", false},
                          {"line", {{"color", "black"}}}, {"hoverinfo", "skip"}});
    }
    fig.layout["xaxis" + ax] = Axis(sensor + " (C)");
    fig.layout["yaxis" + ax] = Axis(axis == 0 ? "f (mm)" : "", {{"tickformat", ".5f"}});
    ++axis;
  }
  fig.layout["grid"] = {{"rows", 1}, {"columns", axis}, {"pattern", "independent"}};
  fig.layout["legend"] = {{"orientation", "h"}, {"y", -0.25}};
  fig.layout["height"] = 380;
  out->push_back(FigureBlock(kIntrinsics, std::move(fig)));
}

}  // namespace starcal::report
