#include "starcal/analysis/analyses.h"

#include <cmath>
#include <map>
#include <functional>
#include <set>

#include <fmt/format.h>

#include "starcal/analysis/analyses_internal.h"
#include "starcal/calibration/temperature_law.h"
#include "starcal/camera/mapping_error.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/error.h"

namespace starcal::analysis {

using nlohmann::json;

bool AnalysisOptions::IsValid(std::string* error) const {
  if (!fill_grid.IsValid(error) || !selection.IsValid(error) || !temperature.IsValid(error) ||
      !classes.IsValid(error) || !series_fit.IsValid(error))
    return false;
  if (map_cols < 2 || map_rows < 2) {
    if (error) *error = "difference-map grid must be at least 2 x 2";
    return false;
  }
  return true;
}

namespace internal {

void Output::Write(const std::string& name, const std::string& text) const {
  WriteFileAtomic(dir + "/" + name, text);
  files->push_back("analysis/" + name);
}

json Skipped(const std::string& reason) { return {{"status", "skipped"}, {"reason", reason}}; }

json FieldFillAnalysis(const AnalysisInput& in, const AnalysisOptions& o, const Output& out) {
  const auto& frames = *in.frames;
  const auto& sensor = in.result->camera.sensor;
  const FillGrid& g = o.fill_grid;
  std::vector<std::string> order;
  std::map<std::string, std::vector<int>> by_series;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!by_series.count(frames[i].series)) order.push_back(frames[i].series);
    by_series[frames[i].series].push_back(static_cast<int>(i));
  }
  if (frames.empty()) return Skipped("no identified frames");
  CsvWriter wf({"frame_id", "series", "stars_identified", "cells_filled", "kf_frame", "kf_series_cumulative"});
  CsvWriter wc({"series", "cell_col", "cell_row", "x_min_px", "x_max_px", "y_min_px", "y_max_px", "stars"});
  CsvWriter ws({"series", "frames", "kf_series", "points_series", "target_kf", "min_points", "reached",
                "selected_frames", "greedy_frames", "proven_minimal", "search_nodes", "kf_selected",
                "points_selected", "selected_frame_ids", "reason"});
  json series_json = json::array();
  std::vector<double> kf_frames;
  for (const auto& name : order) {
    const auto& idx = by_series[name];
    std::vector<int> count(g.cols * g.rows, 0);
    std::vector<std::vector<int>> cells;
    std::vector<int> points;
    std::set<int> cumulative;
    for (int i : idx) {
      std::vector<Eigen::Vector2d> pts;
      for (const auto& s : frames[i].stars) {
        pts.push_back(s.measured_px);
        const int c = CellOfPixel(sensor, g, s.measured_px);
        if (c >= 0) ++count[c];
      }
      cells.push_back(CellsOfPoints(sensor, g, pts));
      points.push_back(static_cast<int>(pts.size()));
      cumulative.insert(cells.back().begin(), cells.back().end());
      const double kf = FieldFill(cells.back(), g);
      kf_frames.push_back(kf);
      wf.Add(frames[i].frame_id).Add(name).Add(points.back()).Add(cells.back().size()).Add(kf)
          .Add(static_cast<double>(cumulative.size()) / (g.cols * g.rows));
      wf.EndRow();
    }
    const double cw = double(sensor.width_px) / g.cols, ch = double(sensor.height_px) / g.rows;
    for (int r = 0; r < g.rows; ++r)
      for (int c = 0; c < g.cols; ++c) {
        wc.Add(name).Add(c).Add(r).Add(c * cw - 0.5).Add((c + 1) * cw - 0.5).Add(r * ch - 0.5).Add((r + 1) * ch - 0.5)
            .Add(count[r * g.cols + c]);
        wc.EndRow();
      }
    const Selection sel = SelectFrames(cells, points, g, o.selection);
    std::string ids;
    for (int k : sel.frames) ids += (ids.empty() ? "" : ";") + frames[idx[k]].frame_id;
    int total_points = 0;
    for (int p : points) total_points += p;
    const double kf_series = static_cast<double>(cumulative.size()) / (g.cols * g.rows);
    ws.Add(name).Add(idx.size()).Add(kf_series).Add(total_points).Add(o.selection.target_fill)
        .Add(o.selection.min_points).Add(sel.reached ? 1 : 0).Add(sel.frames.size()).Add(sel.greedy_frames)
        .Add(sel.proven_minimal ? 1 : 0).Add(sel.search_nodes).Add(sel.fill).Add(sel.points).Add(ids)
        .Add(sel.reason);
    ws.EndRow();
    series_json.push_back({{"series", name}, {"kf_series", kf_series}, {"reached", sel.reached},
                           {"selected_frames", sel.frames.size()}, {"greedy_frames", sel.greedy_frames},
                           {"proven_minimal", sel.proven_minimal}, {"kf_selected", sel.fill}});
  }
  out.Write("fill_frames.csv", wf.text());
  out.Write("fill_cells.csv", wc.text());
  out.Write("fill_selection.csv", ws.text());
  double mean = 0, mn = 1, mx = 0;
  for (double k : kf_frames) mean += k / kf_frames.size(), mn = std::min(mn, k), mx = std::max(mx, k);
  return {{"status", "ok"}, {"grid", {g.cols, g.rows}}, {"kf_frame_mean", mean}, {"kf_frame_min", mn},
          {"kf_frame_max", mx}, {"series", series_json}};
}

json TemperatureSection(const AnalysisInput& in, const AnalysisOptions& o, const Output& out, AnalysisOutcome* outcome) {
  const auto& frames = *in.frames;
  const auto& result = *in.result;
  const auto intr = FitFrameIntrinsics(frames, result);
  // Per-frame table (always, it is the data of fig. 6-10).
  std::set<std::string> sensors;
  for (const auto& f : frames)
    for (const auto& [k, v] : f.temperatures_c) sensors.insert(k);
  std::vector<std::string> header = {"frame_id", "series"};
  for (const auto& s : sensors) header.push_back("temperature_" + s + "_c");
  for (const char* h : {"f_mm", "f_sigma_um", "x0_px", "y0_px", "x0_sigma_um", "y0_sigma_um"}) header.push_back(h);
  CsvWriter wt(header);
  const auto& sensor = result.camera.sensor;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (i >= intr.size() || !intr[i].ok) continue;
    wt.Add(frames[i].frame_id).Add(frames[i].series);
    for (const auto& s : sensors) {
      auto it = frames[i].temperatures_c.find(s);
      if (it == frames[i].temperatures_c.end()) wt.Add(std::string());
      else wt.Add(it->second);
    }
    const Eigen::Vector2d pp = sensor.PixelFromSensorMm({intr[i].u0_mm, intr[i].v0_mm});
    wt.Add(intr[i].f_mm).Add(intr[i].sigma_f_mm * 1e3).Add(pp.x()).Add(pp.y()).Add(intr[i].sigma_u0_mm * 1e3)
        .Add(intr[i].sigma_v0_mm * 1e3);
    wt.EndRow();
  }
  out.Write("temperature_frames.csv", wt.text());
  const TemperatureAnalysis ta = AnalyseTemperature(frames, result, intr, o.temperature);
  json j = ta.ok ? json{{"status", "ok"}} : Skipped(ta.reason);
  j["skipped_sensors"] = ta.skipped_sensors;
  if (ta.regressions.empty()) return j;
  CsvWriter wr({"level", "parameter", "sensor", "slope_um_per_c", "slope_sigma_um_per_c", "value_at_reference_um",
                "value_at_reference_sigma_um", "reference_temperature_c", "correlation", "residual_rms_um",
                "reduced_chi2", "points", "best_sensor"});
  json regs = json::array();
  for (const auto& r : ta.regressions) {
    if (!r.fit.ok) continue;
    const double slope = r.fit.coefficients[1], ss = std::sqrt(r.fit.covariance(1, 1));
    wr.Add(r.level).Add(r.parameter).Add(r.sensor).Add(slope).Add(ss).Add(r.fit.coefficients[0])
        .Add(std::sqrt(r.fit.covariance(0, 0))).Add(r.fit.x_reference).Add(r.fit.correlation).Add(r.fit.residual_rms)
        .Add(r.fit.reduced_chi2).Add(r.fit.points).Add(r.sensor == ta.best_sensor ? 1 : 0);
    wr.EndRow();
    if (r.parameter == "f")
      regs.push_back({{"level", r.level}, {"sensor", r.sensor}, {"slope_um_per_c", slope},
                      {"slope_sigma_um_per_c", ss}, {"correlation", r.fit.correlation}});
  }
  out.Write("temperature_regression.csv", wr.text());
  j["focal_regressions"] = regs;
  if (!ta.ok) return j;
  j["best_sensor"] = ta.best_sensor;
  const json model = TemperatureModelJson(ta.model);
  out.Write("temperature_model.json", model.dump(2) + "\n");
  j["model"] = {{"sensor", ta.model.sensor},
                {"focal_degree", ta.model.focal_mm.coefficients.size() - 1},
                {"focal_slope_um_per_c", ta.model.focal_mm.coefficients[1] * 1e3},
                {"focal_slope_sigma_um_per_c", std::sqrt(ta.model.focal_mm.covariance(1, 1)) * 1e3},
                {"range_c", {ta.model.min_c, ta.model.max_c}}};
  outcome->temperature_model = ta.model;
  return j;
}

json RepeatabilitySection(const AnalysisInput& in, const std::string& sensor_name, const Output& out) {
  const auto& result = *in.result;
  const auto& frames = *in.frames;
  if (result.series.size() < 2) return Skipped(fmt::format("{} series: repeatability needs at least 2", result.series.size()));
  CsvWriter w({"series", "frames", "temperature_c", "x0_px", "y0_px", "f_mm", "x0_sigma_um", "y0_sigma_um",
               "f_sigma_um", "dx0_um", "dy0_um", "df_um"});
  const auto& s0 = result.camera.sensor;
  double ss[3] = {0, 0, 0};
  for (size_t k = 0; k < result.series.size(); ++k) {
    const auto& s = result.series[k];
    double t = 0;
    int nt = 0;
    for (size_t i = 0; i < frames.size(); ++i) {
      if (frames[i].series != s.series || (i < result.frames.size() && !result.frames[i].used)) continue;
      auto it = frames[i].temperatures_c.find(sensor_name);
      if (it != frames[i].temperatures_c.end()) t += it->second, ++nt;
    }
    const Eigen::Vector2d pp = s0.PixelFromSensorMm({s.principal_point_u_mm, s.principal_point_v_mm});
    w.Add(s.series).Add(s.frames).Add(nt ? t / nt : NAN).Add(pp.x()).Add(pp.y()).Add(s.focal_length_mm)
        .Add(s.sigma_u_mm * 1e3).Add(s.sigma_v_mm * 1e3).Add(s.sigma_f_mm * 1e3);
    if (k == 0) {
      w.Add(NAN).Add(NAN).Add(NAN);
    } else {
      const auto& p = result.series[k - 1];
      const double d[3] = {(s.principal_point_u_mm - p.principal_point_u_mm) * 1e3,
                           (s.principal_point_v_mm - p.principal_point_v_mm) * 1e3,
                           (s.focal_length_mm - p.focal_length_mm) * 1e3};
      for (int c = 0; c < 3; ++c) w.Add(d[c]), ss[c] += d[c] * d[c];
    }
    w.EndRow();
  }
  out.Write("repeatability.csv", w.text());
  const double m = result.series.size() - 1.0;
  return {{"status", "ok"}, {"series", result.series.size()},
          {"consecutive_difference_rms_um", {{"x0", std::sqrt(ss[0] / m)}, {"y0", std::sqrt(ss[1] / m)}, {"f", std::sqrt(ss[2] / m)}}}};
}

}  // namespace internal

AnalysisOutcome RunAnalyses(const AnalysisInput& in, const AnalysisOptions& o, const std::string& out_dir) {
  std::string why;
  if (!o.IsValid(&why)) throw OptionsError("analyse: " + why);
  if (!in.frames || !in.result) throw OptionsError("analyse: frames and result are required");
  AnalysisOutcome outcome;
  internal::Output out{out_dir + "/analysis", &outcome.files};
  MakeDirectories(out.dir);
  json& s = outcome.summary;
  auto guarded = [&](const char* name, const std::function<json()>& f) {
    try {
      s["analyses"][name] = f();
    } catch (const Error& e) {
      s["analyses"][name] = internal::Skipped(e.what());
    }
  };
  guarded("field_fill", [&] { return internal::FieldFillAnalysis(in, o, out); });
  std::string sensor = "T4";
  guarded("temperature", [&] {
    json j = internal::TemperatureSection(in, o, out, &outcome);
    if (j.contains("best_sensor")) sensor = j["best_sensor"];
    return j;
  });
  guarded("repeatability", [&] { return internal::RepeatabilitySection(in, sensor, out); });
  guarded("temperature_distortion", [&] {
    if (!o.series_distortion_maps) return internal::Skipped("disabled by option");
    return internal::TemperatureMapsSection(in, o, sensor, out);
  });
  guarded("spectral_classes", [&] { return internal::SpectralClassSection(in, o, out, &outcome); });
  guarded("attitude_accuracy", [&] { return internal::AccuracySection(in, outcome.temperature_model, out); });
  guarded("design_distortion", [&] {
    if (o.design_grid_path.empty()) return internal::Skipped("no design grid given (--design-grid)");
    return internal::DesignSection(in, o, out);
  });
  s["files"] = outcome.files;
  outcome.files.push_back("analysis/summary.json");
  s["files"].push_back("analysis/summary.json");
  WriteFileAtomic(out.dir + "/summary.json", s.dump(2) + "\n");
  return outcome;
}

std::vector<TemperatureCheck> CheckTemperatureModel(const camera::CameraModel& calibrated, const json& block,
                                                    const camera::CameraModel& truth_at_reference,
                                                    double slope_um_per_c, double truth_reference_c,
                                                    const std::vector<double>& temperatures_c) {
  std::vector<TemperatureCheck> out;
  const TemperatureLaw law = TemperatureLaw::FromJson(block, "temperature_model");
  for (double t : temperatures_c) {
    const camera::CameraModel model = law.in_model ? law.CameraAt(calibrated, t) : calibrated;
    camera::CameraModel truth = truth_at_reference;
    truth.focal_length_mm += slope_um_per_c * 1e-3 * (t - truth_reference_c);
    const auto me = camera::MappingError(truth, model);
    out.push_back({t, me.rms_um, me.max_um});
  }
  return out;
}

}  // namespace starcal::analysis
