#include "starcal/analysis/temperature.h"

#include <cmath>
#include <map>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "starcal/calibrate/frame_fit.h"
#include "starcal/calibration/calibration_schema.h"
#include "starcal/core/error.h"

namespace starcal::analysis {

using nlohmann::json;

bool TemperatureOptions::IsValid(std::string* error) const {
  if (focal_model != "auto" && focal_model != "linear" && focal_model != "quadratic") {
    if (error) *error = "focal model must be auto, linear or quadratic";
    return false;
  }
  if (min_series < 2) {
    if (error) *error = "min_series must be >= 2";
    return false;
  }
  return true;
}

namespace {

const calibrate::SeriesIntrinsics* SeriesOf(const calibrate::CalibrationResult& r, const std::string& name) {
  for (const auto& s : r.series)
    if (s.series == name) return &s;
  return r.series.empty() ? nullptr : &r.series.front();
}

}  // namespace

std::vector<FrameIntrinsics> FitFrameIntrinsics(const std::vector<calibrate::CalibrationFrame>& frames,
                                                const calibrate::CalibrationResult& result) {
  std::vector<FrameIntrinsics> out(frames.size());
  std::vector<std::vector<int>> used_stars(frames.size());
  for (const auto& st : result.stars)
    if (st.used && st.frame >= 0 && st.frame < static_cast<int>(frames.size())) used_stars[st.frame].push_back(st.star);
  const auto& cam = result.camera;
  for (size_t i = 0; i < frames.size() && i < result.frames.size(); ++i) {
    if (!result.frames[i].used || used_stars[i].size() < 6) continue;
    const auto* si = SeriesOf(result, frames[i].series);
    if (!si) continue;
    calibrate::FrameFitInput in;
    for (int j : used_stars[i]) {
      const auto& o = frames[i].stars[j];
      const Eigen::Vector2d mm = cam.sensor.SensorMmFromPixel(o.measured_px);
      in.measured_mm.push_back(mm);
      in.directions_icrs.push_back(o.direction_icrs);
      in.sigma_mm.push_back(o.sigma_px > 0 ? o.sigma_px * cam.sensor.pixel_pitch_mm() : 0.3e-3);
      in.distortion_mm.push_back(cam.DistortionMm(mm));
    }
    const auto& q = result.frames[i].cam_from_icrs;
    const auto f4 = calibrate::FitFrame(in, q, si->principal_point_u_mm, si->principal_point_v_mm,
                                        si->focal_length_mm, false, true);
    const auto f6 = calibrate::FitFrame(in, q, si->principal_point_u_mm, si->principal_point_v_mm,
                                        si->focal_length_mm, true, true);
    if (!f4.ok || !f6.ok) continue;
    // Scale the stated-sigma covariance by the frame's reduced chi^2 when above 1.
    const int n = 2 * static_cast<int>(in.measured_mm.size());
    double chi2 = 0;
    for (size_t k = 0; k < f4.residual_mm.size(); ++k) chi2 += f4.residual_mm[k].squaredNorm() / std::pow(in.sigma_mm[k], 2);
    const double scale = std::max(1.0, chi2 / std::max(1, n - 4));
    auto& fi = out[i];
    fi.ok = true;
    fi.f_mm = f4.f_mm;
    fi.sigma_f_mm = std::sqrt(std::max(0.0, f4.covariance(5, 5) * scale));
    fi.u0_mm = f6.u0_mm;
    fi.v0_mm = f6.v0_mm;
    fi.sigma_u0_mm = std::sqrt(std::max(0.0, f6.covariance(3, 3) * scale));
    fi.sigma_v0_mm = std::sqrt(std::max(0.0, f6.covariance(4, 4) * scale));
  }
  return out;
}

TemperatureAnalysis AnalyseTemperature(const std::vector<calibrate::CalibrationFrame>& frames,
                                       const calibrate::CalibrationResult& result,
                                       const std::vector<FrameIntrinsics>& intrinsics,
                                       const TemperatureOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("temperature analysis: " + why);
  TemperatureAnalysis ta;
  std::vector<int> used;
  for (size_t i = 0; i < frames.size() && i < result.frames.size(); ++i)
    if (result.frames[i].used && i < intrinsics.size() && intrinsics[i].ok) used.push_back(static_cast<int>(i));
  std::set<std::string> series_names;
  for (int i : used) series_names.insert(frames[i].series);
  if (static_cast<int>(series_names.size()) < options.min_series) {
    ta.reason = fmt::format("{} series with usable frames; the temperature analysis needs at least {}",
                            series_names.size(), options.min_series);
    return ta;
  }
  // Sensors present on every used frame.
  std::map<std::string, int> count;
  for (int i : used)
    for (const auto& [k, v] : frames[i].temperatures_c)
      if (std::isfinite(v)) ++count[k];
  std::vector<std::string> sensors;
  for (const auto& [k, c] : count) {
    if (c == static_cast<int>(used.size())) sensors.push_back(k);
    else ta.skipped_sensors.push_back(fmt::format("{}: missing on {} of {} frames", k, used.size() - c, used.size()));
  }
  if (sensors.empty()) {
    ta.reason = count.empty() ? "no frame carries temperatures"
                              : "no temperature sensor is given on every frame (" +
                                    fmt::format("{}", fmt::join(ta.skipped_sensors, "; ")) + ")";
    return ta;
  }
  // Per-series means.
  struct SeriesData { std::map<std::string, double> t_sum; int n = 0; };
  std::map<std::string, SeriesData> sd;
  for (int i : used) {
    auto& s = sd[frames[i].series];
    for (const auto& k : sensors) s.t_sum[k] += frames[i].temperatures_c.at(k);
    ++s.n;
  }
  double best_r = -1;
  std::map<std::string, double> sensor_mean;
  for (const auto& k : sensors) {
    std::vector<double> t, f, sf, u, su, v, sv;
    double tm = 0;
    for (int i : used) {
      const auto& fi = intrinsics[i];
      t.push_back(frames[i].temperatures_c.at(k));
      tm += t.back();
      f.push_back(fi.f_mm * 1e3);
      sf.push_back(fi.sigma_f_mm * 1e3);
      u.push_back(fi.u0_mm * 1e3);
      su.push_back(fi.sigma_u0_mm * 1e3);
      v.push_back(fi.v0_mm * 1e3);
      sv.push_back(fi.sigma_v0_mm * 1e3);
    }
    tm /= used.size();
    sensor_mean[k] = tm;
    SensorRegression rf{k, "f", "frame", FitPolynomial(t, f, sf, 1, tm)};
    ta.regressions.push_back(rf);
    ta.regressions.push_back({k, "x0", "frame", FitPolynomial(t, u, su, 1, tm)});
    ta.regressions.push_back({k, "y0", "frame", FitPolynomial(t, v, sv, 1, tm)});
    std::vector<double> ts, fs, sfs, us, sus, vs, svs;
    for (const auto& s : result.series) {
      auto it = sd.find(s.series);
      if (it == sd.end()) continue;
      ts.push_back(it->second.t_sum.at(k) / it->second.n);
      fs.push_back(s.focal_length_mm * 1e3);
      sfs.push_back(s.sigma_f_mm * 1e3);
      us.push_back(s.principal_point_u_mm * 1e3);
      sus.push_back(s.sigma_u_mm * 1e3);
      vs.push_back(s.principal_point_v_mm * 1e3);
      svs.push_back(s.sigma_v_mm * 1e3);
    }
    ta.regressions.push_back({k, "f", "series", FitPolynomial(ts, fs, sfs, 1, tm)});
    ta.regressions.push_back({k, "x0", "series", FitPolynomial(ts, us, sus, 1, tm)});
    ta.regressions.push_back({k, "y0", "series", FitPolynomial(ts, vs, svs, 1, tm)});
    if (rf.fit.ok && std::abs(rf.fit.correlation) > best_r) {
      best_r = std::abs(rf.fit.correlation);
      ta.best_sensor = k;
    }
  }
  if (ta.best_sensor.empty()) {
    ta.reason = "no sensor gives a usable regression of f (all temperatures equal?)";
    return ta;
  }
  // The model on the best sensor: f per frame (all series), x0, y0 per series.
  TemperatureModel& m = ta.model;
  m.sensor = ta.best_sensor;
  m.reference_c = sensor_mean[m.sensor];
  std::vector<double> t, f, sf, ts, us, sus, vs, svs;
  m.min_c = 1e300;
  m.max_c = -1e300;
  for (int i : used) {
    t.push_back(frames[i].temperatures_c.at(m.sensor));
    m.min_c = std::min(m.min_c, t.back());
    m.max_c = std::max(m.max_c, t.back());
    f.push_back(intrinsics[i].f_mm);
    sf.push_back(intrinsics[i].sigma_f_mm);
  }
  m.focal_mm = FitPolynomial(t, f, sf, 1, m.reference_c);
  if (options.focal_model != "linear") {
    const PolynomialFit q = FitPolynomial(t, f, sf, 2, m.reference_c);
    const bool significant = q.ok && std::abs(q.coefficients[2]) > 3.0 * std::sqrt(q.covariance(2, 2));
    if (options.focal_model == "quadratic" || significant) m.focal_mm = q;
  }
  for (const auto& s : result.series) {
    auto it = sd.find(s.series);
    if (it == sd.end()) continue;
    ts.push_back(it->second.t_sum.at(m.sensor) / it->second.n);
    us.push_back(s.principal_point_u_mm);
    sus.push_back(s.sigma_u_mm);
    vs.push_back(s.principal_point_v_mm);
    svs.push_back(s.sigma_v_mm);
  }
  m.u0_mm = FitPolynomial(ts, us, sus, 1, m.reference_c);
  m.v0_mm = FitPolynomial(ts, vs, svs, 1, m.reference_c);
  if (!m.focal_mm.ok || !m.u0_mm.ok || !m.v0_mm.ok) {
    ta.reason = "the temperature model fit failed (too few distinct temperatures)";
    return ta;
  }
  ta.ok = true;
  return ta;
}

namespace {

json FitJson(const PolynomialFit& f, const char* unit) {
  json c = json::array(), cov = json::array();
  for (int k = 0; k < f.coefficients.size(); ++k) c.push_back(f.coefficients[k]);
  for (int r = 0; r < f.covariance.rows(); ++r) {
    json row = json::array();
    for (int k = 0; k < f.covariance.cols(); ++k) row.push_back(f.covariance(r, k));
    cov.push_back(row);
  }
  return {{"unit", unit},
          {"form", "c0 + c1 (T - T_ref) + c2 (T - T_ref)^2 ..."},
          {schema::temperature_model::kCoefficients, c},
          {"covariance", cov},
          {"reduced_chi2", f.reduced_chi2},
          {"residual_rms", f.residual_rms},
          {"points", f.points}};
}

}  // namespace

json TemperatureModelJson(const TemperatureModel& m) {
  namespace T = schema::temperature_model;
  return {{T::kType, T::kTypePolynomial},
          {T::kSensor, m.sensor},
          {T::kReferenceTemperatureC, m.reference_c},
          {T::kValidRangeC, {m.min_c, m.max_c}},
          {T::kFocalLengthMm, FitJson(m.focal_mm, "mm, mm/C, mm/C^2")},
          {T::kPrincipalPointUMm, FitJson(m.u0_mm, "mm from the sensor centre, mm/C")},
          {T::kPrincipalPointVMm, FitJson(m.v0_mm, "mm from the sensor centre, mm/C")},
          {"distortion", "held at the calibrated (temperature-independent) polynomial"},
          {T::kNote, "f fitted to per-frame f (distortion fixed) over all series; x0, y0 to the per-series "
                   "joint values; covariance per block (the three fits are independent)"}};
}

}  // namespace starcal::analysis
