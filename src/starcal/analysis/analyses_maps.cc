// RunAnalyses sections that compare distortion fields and attitudes (see analyses_internal.h).
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "starcal/analysis/analyses_internal.h"
#include "starcal/core/error.h"

namespace starcal::analysis::internal {

using nlohmann::json;

json TemperatureMapsSection(const AnalysisInput& in, const AnalysisOptions& o, const std::string& sensor_name,
                            const Output& out) {
  std::map<std::string, int> n_series;
  for (const auto& f : *in.frames) ++n_series[f.series];
  if (n_series.size() < 2) return Skipped(fmt::format("{} series: temperature difference maps need at least 2", n_series.size()));
  const auto& sensor = in.result->camera.sensor;
  const auto sd = FitSeriesDistortions(*in.frames, sensor, in.focal_start_mm, o.series_fit, sensor_name);
  CsvWriter wsr({"series", "temperature_c", "f_mm", "x0_px", "y0_px", "fitted", "reason"});
  int ref = -1;
  for (size_t k = 0; k < sd.size(); ++k) {
    const auto& s = sd[k];
    const Eigen::Vector2d pp = s.ok ? s.camera.principal_point_px() : Eigen::Vector2d::Constant(NAN);
    wsr.Add(s.series).Add(s.temperature_c).Add(s.ok ? s.camera.focal_length_mm : NAN).Add(pp.x()).Add(pp.y())
        .Add(s.ok ? 1 : 0).Add(s.reason);
    wsr.EndRow();
    // Reference: the coldest fitted series.
    if (s.ok && std::isfinite(s.temperature_c) && (ref < 0 || s.temperature_c < sd[ref].temperature_c)) ref = static_cast<int>(k);
  }
  out.Write("temperature_distortion_series.csv", wsr.text());
  if (ref < 0) return Skipped("no series could be calibrated alone with temperatures on " + sensor_name);
  const auto grid = camera::PixelGridPx(sensor, o.map_cols, o.map_rows);
  const auto& r = sd[ref].camera;
  CsvWriter wm({"series", "reference_series", "delta_temperature_c", "x_px", "y_px", "ddx_f_per_series_um",
                "ddy_f_per_series_um", "ddx_f_fixed_um", "ddy_f_fixed_um"});
  CsvWriter wsum({"series", "reference_series", "delta_temperature_c", "df_um", "rms_f_per_series_um",
                  "max_f_per_series_um", "rms_f_fixed_um", "max_f_fixed_um"});
  double worst_per = 0, worst_fixed = 0;
  for (size_t k = 0; k < sd.size(); ++k) {
    if (!sd[k].ok || static_cast<int>(k) == ref) continue;
    const auto& c = sd[k].camera;
    double ss_p = 0, ss_f = 0, mx_p = 0, mx_f = 0;
    for (const auto& px : grid) {
      const Eigen::Vector2d dp = DistortionUm(c, px) - DistortionUm(r, px);
      // f held at the reference series' value in both.
      const Eigen::Vector2d df = DistortionFocalFixedUm(c, r.focal_length_mm, px) - DistortionUm(r, px);
      wm.Add(sd[k].series).Add(sd[ref].series).Add(sd[k].temperature_c - sd[ref].temperature_c).Add(px.x()).Add(px.y())
          .Add(dp.x()).Add(dp.y()).Add(df.x()).Add(df.y());
      wm.EndRow();
      ss_p += dp.squaredNorm();
      ss_f += df.squaredNorm();
      mx_p = std::max(mx_p, dp.norm());
      mx_f = std::max(mx_f, df.norm());
    }
    const double rp = std::sqrt(ss_p / grid.size()), rf = std::sqrt(ss_f / grid.size());
    wsum.Add(sd[k].series).Add(sd[ref].series).Add(sd[k].temperature_c - sd[ref].temperature_c)
        .Add((c.focal_length_mm - r.focal_length_mm) * 1e3).Add(rp).Add(mx_p).Add(rf).Add(mx_f);
    wsum.EndRow();
    worst_per = std::max(worst_per, mx_p);
    worst_fixed = std::max(worst_fixed, mx_f);
  }
  out.Write("temperature_distortion_maps.csv", wm.text());
  out.Write("temperature_distortion_summary.csv", wsum.text());
  return {{"status", "ok"}, {"sensor", sensor_name}, {"reference_series", sd[ref].series},
          {"max_difference_f_per_series_um", worst_per}, {"max_difference_f_fixed_um", worst_fixed}};
}

json SpectralClassSection(const AnalysisInput& in, const AnalysisOptions& o, const Output& out,
                          AnalysisOutcome* outcome) {
  const SpectralClassAnalysis sa = AnalyseSpectralClasses(*in.frames, *in.result, o.classes);
  const auto& sensor = in.result->camera.sensor;
  json j = sa.ok ? json{{"status", "ok"}} : Skipped(sa.reason);
  const ClassField* ref = nullptr;
  for (const auto& c : sa.classes)
    if (c.ok && c.spectral_class == o.classes.reference_class) ref = &c;
  CsvWriter wc({"class", "stars", "fitted", "reason", "field_rms_um", "edge_radial_vs_mean_um",
                "edge_radial_vs_mean_sigma_um", "max_vs_mean_um", "noise_vs_mean_um", "edge_radial_vs_ref_um",
                "edge_radial_vs_ref_sigma_um", "max_vs_ref_um", "noise_vs_ref_um"});
  CsvWriter wm({"class", "x_px", "y_px", "dx_vs_mean_um", "dy_vs_mean_um", "sigma_vs_mean_um", "dx_vs_ref_um",
                "dy_vs_ref_um", "sigma_vs_ref_um"});
  const auto grid = camera::PixelGridPx(sensor, o.map_cols, o.map_rows);
  json classes = json::array();
  for (const auto& c : sa.classes) {
    const std::string name(1, c.spectral_class);
    wc.Add(name).Add(c.stars).Add(c.ok ? 1 : 0).Add(c.reason);
    if (!c.ok || !sa.mean.ok) {
      for (int k = 0; k < 9; ++k) wc.Add(NAN);
      wc.EndRow();
      classes.push_back({{"class", name}, {"stars", c.stars}, {"status", "skipped"}, {"reason", c.reason}});
      continue;
    }
    const EdgeDifference em = CornerRadialDifference(c.field, sa.mean, sensor, true);
    const EdgeDifference er = ref ? CornerRadialDifference(c.field, ref->field, sensor, ref == &c)
                                  : EdgeDifference{NAN, NAN};
    double mx_m = 0, mx_r = 0, nm = 0, nr = 0;
    for (const auto& px : grid) {
      const Eigen::Vector2d mm = sensor.SensorMmFromPixel(px);
      const Eigen::RowVectorXd b = c.field.Basis(mm);
      const double vc = b.dot(b * c.field.covariance), vm = b.dot(b * sa.mean.covariance);
      const Eigen::Vector2d dm = c.field.ValueUm(mm) - sa.mean.ValueUm(mm);
      const double sm = std::sqrt(std::max(0.0, vc - vm));  // per axis
      Eigen::Vector2d dr = Eigen::Vector2d::Constant(NAN);
      double sr = NAN;
      if (ref) {
        dr = c.field.ValueUm(mm) - ref->field.ValueUm(mm);
        sr = (ref == &c) ? 0.0 : std::sqrt(vc + b.dot(b * ref->field.covariance));
        mx_r = std::max(mx_r, dr.norm());
        nr += sr * sr * 2 / grid.size();
      }
      mx_m = std::max(mx_m, dm.norm());
      nm += sm * sm * 2 / grid.size();
      wm.Add(name).Add(px.x()).Add(px.y()).Add(dm.x()).Add(dm.y()).Add(sm).Add(dr.x()).Add(dr.y()).Add(sr);
      wm.EndRow();
    }
    // noise_*: RMS over the grid of the predicted 1-sigma of the difference length.
    wc.Add(c.field.rms_um).Add(em.radial_um).Add(em.sigma_um).Add(mx_m).Add(std::sqrt(nm)).Add(er.radial_um)
        .Add(er.sigma_um).Add(ref ? mx_r : NAN).Add(ref ? std::sqrt(nr) : NAN);
    wc.EndRow();
    classes.push_back({{"class", name}, {"stars", c.stars}, {"status", "ok"}, {"edge_radial_vs_mean_um", em.radial_um},
                       {"edge_radial_vs_mean_sigma_um", em.sigma_um}, {"max_vs_mean_um", mx_m},
                       {"noise_vs_mean_um", std::sqrt(nm)}});
  }
  out.Write("classes.csv", wc.text());
  if (!sa.ok) {
    j["classes"] = classes;
    return j;
  }
  out.Write("classes_maps.csv", wm.text());
  CsvWriter wp({"class_a", "class_b", "stars_a", "stars_b", "edge_radial_b_minus_a_um", "edge_radial_sigma_um",
                "significance_sigma"});
  for (size_t a = 0; a < sa.classes.size(); ++a)
    for (size_t b = a + 1; b < sa.classes.size(); ++b) {
      const auto &ca = sa.classes[a], &cb = sa.classes[b];
      if (!ca.ok || !cb.ok) continue;
      const EdgeDifference e = CornerRadialDifference(cb.field, ca.field, sensor, false);
      wp.Add(std::string(1, ca.spectral_class)).Add(std::string(1, cb.spectral_class)).Add(ca.stars).Add(cb.stars)
          .Add(e.radial_um).Add(e.sigma_um).Add(e.sigma_um > 0 ? std::abs(e.radial_um) / e.sigma_um : NAN);
      wp.EndRow();
    }
  out.Write("classes_pairs.csv", wp.text());
  j["degree"] = o.classes.degree;
  j["reference_class"] = std::string(1, o.classes.reference_class);
  j["classes"] = classes;
  // The colour term: significance test; per-class corrections in the model when significant.
  const ColourModel cm = BuildColourModel(sa, sensor, o.classes.colour_max_p_value);
  const json block = ColourModelJson(cm);
  out.Write("colour_model.json", block.dump(2) + "\n");
  outcome->colour_model = block;
  j["colour_term_in_model"] = cm.in_model;
  j["colour_test"] = block["test"];
  if (!cm.in_model) j["colour_term_reason"] = cm.reason;
  return j;
}

json AccuracySection(const AnalysisInput& in, const std::optional<TemperatureModel>& model, const Output& out) {
  if (in.contexts.size() != in.frames->size()) return Skipped("frame contexts (times, platform angles) missing");
  // With a temperature model, each frame's f is the model's at its temperature.
  std::vector<double> focal;
  if (model)
    for (const auto& f : *in.frames) {
      auto it = f.temperatures_c.find(model->sensor);
      focal.push_back(it == f.temperatures_c.end() ? NAN : model->focal_mm.Value(it->second));
    }
  const AccuracyAnalysis aa = AnalyseAttitudeAccuracy(*in.frames, *in.result, in.contexts, focal);
  if (!aa.ok) return Skipped(aa.reason);
  CsvWriter we({"exposure_ms", "frames", "mode", "scatter_x_arcsec", "scatter_y_arcsec", "scatter_z_arcsec",
                "scatter_uncorrected_x_arcsec", "scatter_uncorrected_y_arcsec", "scatter_uncorrected_z_arcsec",
                "predicted_x_arcsec", "predicted_y_arcsec", "predicted_z_arcsec", "predicted_marginal_x_arcsec",
                "predicted_marginal_y_arcsec", "predicted_marginal_z_arcsec", "residual_rms_um",
                "residual_rms_uncorrected_um"});
  json ex = json::array();
  for (const auto& e : aa.exposures) {
    we.Add(e.exposure_ms).Add(e.frames).Add(aa.mode);
    for (const auto* v : {&e.scatter_arcsec, &e.scatter_uncorrected_arcsec, &e.predicted_arcsec, &e.predicted_marginal_arcsec})
      we.Add(v->x()).Add(v->y()).Add(v->z());
    we.Add(e.residual_rms_um).Add(e.residual_rms_uncorrected_um);
    we.EndRow();
    ex.push_back({{"exposure_ms", e.exposure_ms}, {"frames", e.frames},
                  {"scatter_arcsec", {e.scatter_arcsec.x(), e.scatter_arcsec.y(), e.scatter_arcsec.z()}},
                  {"scatter_uncorrected_arcsec", {e.scatter_uncorrected_arcsec.x(), e.scatter_uncorrected_arcsec.y(), e.scatter_uncorrected_arcsec.z()}},
                  {"predicted_arcsec", {e.predicted_arcsec.x(), e.predicted_arcsec.y(), e.predicted_arcsec.z()}},
                  {"residual_rms_um", e.residual_rms_um}, {"residual_rms_uncorrected_um", e.residual_rms_uncorrected_um}});
  }
  out.Write("accuracy_exposures.csv", we.text());
  CsvWriter wf({"frame_id", "series", "exposure_ms", "error_x_arcsec", "error_y_arcsec", "error_z_arcsec",
                "error_uncorrected_x_arcsec", "error_uncorrected_y_arcsec", "error_uncorrected_z_arcsec",
                "sigma_x_arcsec", "sigma_y_arcsec", "sigma_z_arcsec", "residual_rms_um", "residual_rms_uncorrected_um"});
  const auto& frames = *in.frames;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!std::isfinite(aa.frame_error_arcsec[i].x())) continue;
    const Eigen::Vector3d s = in.result->frames[i].attitude_sigma_rad * 206264.80624709636;
    wf.Add(frames[i].frame_id).Add(frames[i].series).Add(frames[i].exposure_ms);
    for (const auto* v : {&aa.frame_error_arcsec[i], &aa.frame_error_uncorrected_arcsec[i], &s}) wf.Add(v->x()).Add(v->y()).Add(v->z());
    wf.Add(in.result->frames[i].residual_rms_um).Add(aa.frame_rms_uncorrected_um[i]);
    wf.EndRow();
  }
  out.Write("accuracy_frames.csv", wf.text());
  return {{"status", "ok"}, {"mode", aa.mode}, {"platform_sign", aa.platform_sign},
          {"focal_from_temperature_model", aa.focal_per_frame}, {"exposures", ex}};
}

json DesignSection(const AnalysisInput& in, const AnalysisOptions& o, const Output& out) {
  DesignComparison dc;
  try {
    dc = CompareWithDesign(in.result->camera, o.design_grid_path);
  } catch (const Error& e) {
    return Skipped(std::string("design grid not usable: ") + e.what());
  }
  CsvWriter w({"x_px", "y_px", "design_dx_um", "design_dy_um", "calibrated_dx_um", "calibrated_dy_um",
               "difference_dx_um", "difference_dy_um"});
  for (const auto& p : dc.points) {
    w.Add(p.px.x()).Add(p.px.y()).Add(p.design_um.x()).Add(p.design_um.y()).Add(p.calibrated_um.x())
        .Add(p.calibrated_um.y()).Add(p.difference_um.x()).Add(p.difference_um.y());
    w.EndRow();
  }
  out.Write("design_points.csv", w.text());
  std::vector<double> g(dc.gauge_removed_um.data(), dc.gauge_removed_um.data() + 6);
  return {{"status", "ok"}, {"points", dc.points.size()}, {"difference_mean_um", dc.mean_um},
          {"difference_rms_um", dc.rms_um}, {"difference_max_um", dc.max_um},
          {"mean_difference_um", {dc.mean_difference_um.x(), dc.mean_difference_um.y()}},
          {"gauge_fields_removed_um", g}};
}

}  // namespace starcal::analysis::internal
