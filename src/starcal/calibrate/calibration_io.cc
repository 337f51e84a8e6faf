#include "starcal/calibrate/calibration_io.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "starcal/calibration/calibration_schema.h"
#include "starcal/camera/camera_json.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/atomic_file.h"
#include "starcal/core/csv.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"

namespace starcal::calibrate {

namespace {
constexpr size_t kStreamChunkBytes = 1 << 20;  // stars.csv written in pieces of about this size
}  // namespace

using nlohmann::json;

const std::vector<identify::StarObservation>& IdentifiedStars(const std::vector<FrameReport>& reports, size_t report,
                                                              const std::vector<CalibrationFrame>* calibration_frames,
                                                              const std::vector<int>& frame_of_report) {
  const int k = calibration_frames && report < frame_of_report.size() ? frame_of_report[report] : -1;
  if (k >= 0 && k < static_cast<int>(calibration_frames->size())) return (*calibration_frames)[k].stars;
  return reports[report].identification.stars;
}

std::string FramesCsv(const std::vector<FrameReport>& frames, const std::vector<CalibrationFrame>* calibration_frames,
                      const std::vector<int>& frame_of_report) {
  std::set<std::string> sensors;
  for (const auto& f : frames)
    for (const auto& [k, v] : f.temperatures_c) sensors.insert(k);
  std::vector<std::string> header = {"frame_id", "series", "time_utc", "exposure_ms",
                                     "stars_detected", "stars_identified", "stars_used",
                                     "qw", "qx", "qy", "qz", "ra_deg", "dec_deg", "roll_deg",
                                     "residual_rms_um", "sigma_x_arcsec", "sigma_y_arcsec",
                                     "sigma_z_arcsec"};
  for (const auto& s : sensors) header.push_back("temperature_" + s + "_c");
  header.push_back("status");
  header.push_back("reason");
  // Identification details (issue 16), after the columns of earlier versions.
  for (const char* h : {"identified_by", "identified_focal_length_mm", "parity", "false_match_probability",
                        "identification_ms", "hint_note"})
    header.push_back(h);
  CsvWriter w(header);
  for (size_t i = 0; i < frames.size(); ++i) {
    const FrameReport& f = frames[i];
    w.Add(f.frame_id).Add(f.series).Add(f.time_utc).Add(f.exposure_ms).Add(f.stars_detected);
    w.Add(static_cast<long long>(IdentifiedStars(frames, i, calibration_frames, frame_of_report).size()));
    const bool have_q = f.solution ? true : f.identification.ok;
    const Eigen::Quaterniond q = f.solution ? f.solution->cam_from_icrs : f.identification.cam_from_icrs;
    w.Add(static_cast<long long>(f.solution ? f.solution->stars_used : 0));
    if (have_q) {
      const Pointing p = PointingFromCamFromIcrs(q);
      w.Add(q.w()).Add(q.x()).Add(q.y()).Add(q.z());
      w.Add(p.ra_rad * kRadToDeg).Add(p.dec_rad * kRadToDeg).Add(p.roll_rad * kRadToDeg);
    } else {
      for (int i = 0; i < 7; ++i) w.Add(std::string());
    }
    if (f.solution && f.solution->used) {
      w.Add(f.solution->residual_rms_um);
      for (int a = 0; a < 3; ++a) w.Add(f.solution->attitude_sigma_rad[a] * kRadToArcsec);
    } else if (f.identification.ok) {
      w.Add(f.identification_rms_um);
      for (int a = 0; a < 3; ++a) w.Add(std::string());
    } else {
      for (int a = 0; a < 4; ++a) w.Add(std::string());
    }
    for (const auto& s : sensors) {
      auto it = f.temperatures_c.find(s);
      if (it == f.temperatures_c.end()) w.Add(std::string());
      else w.Add(it->second);
    }
    w.Add(FrameStatusName(f.status)).Add(f.reason);
    const bool identified = f.identification.ok;
    w.Add(f.identified_by);
    if (identified) w.Add(f.identification.focal_length_mm).Add(std::string(ParityName(f.parity)));
    else w.Add(std::string()).Add(std::string());
    if (std::isfinite(f.false_match_probability)) w.Add(f.false_match_probability);
    else w.Add(std::string());
    if (std::isfinite(f.identification_ms)) w.Add(f.identification_ms);
    else w.Add(std::string());
    w.Add(f.hint_note);
    w.EndRow();
  }
  return w.text();
}

void WriteStarsCsv(const std::string& path, const std::vector<FrameReport>& frames, const CalibrationResult* result,
                   const std::vector<int>& result_frame_of_report,
                   const std::vector<CalibrationFrame>* calibration_frames) {
  AtomicFileWriter out(path);
  CsvWriter w({"frame_id", "catalog_id", "x_px", "y_px", "x_pred_px", "y_pred_px",
               "residual_x_um", "residual_y_um", "residual_uncorrected_x_um",
               "residual_uncorrected_y_um", "mag", "bv", "spectral_class", "flux", "used"});
  // Index the result's stars by (frame, star).
  std::vector<std::vector<const StarSolution*>> by_frame;
  if (result) {
    by_frame.resize(result->frames.size());
    for (const auto& s : result->stars) {
      if (s.frame >= static_cast<int>(by_frame.size())) continue;
      auto& v = by_frame[s.frame];
      if (static_cast<int>(v.size()) <= s.star) v.resize(s.star + 1, nullptr);
      v[s.star] = &s;
    }
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    const int rf = i < result_frame_of_report.size() ? result_frame_of_report[i] : -1;
    const auto& stars = IdentifiedStars(frames, i, calibration_frames, result_frame_of_report);
    for (size_t j = 0; j < stars.size(); ++j) {
      const auto& o = stars[j];
      const StarSolution* s = nullptr;
      if (rf >= 0 && rf < static_cast<int>(by_frame.size()) && j < by_frame[rf].size()) s = by_frame[rf][j];
      w.Add(f.frame_id).Add(static_cast<long long>(o.catalog_id)).Add(o.measured_px.x()).Add(o.measured_px.y());
      if (s) {
        w.Add(s->predicted_px.x()).Add(s->predicted_px.y()).Add(s->residual_um.x()).Add(s->residual_um.y());
        w.Add(s->residual_uncorrected_um.x()).Add(s->residual_uncorrected_um.y());
      } else {
        // No calibration: the identification's prediction (its attitude and camera).
        for (int k = 0; k < 2; ++k)
          if (std::isfinite(o.predicted_px[k])) w.Add(o.predicted_px[k]);
          else w.Add(std::string());
        for (int k = 0; k < 4; ++k) w.Add(std::string());
      }
      w.Add(static_cast<double>(o.v_mag)).Add(static_cast<double>(o.b_v));
      w.Add(std::string(1, o.spectral_class)).Add(o.flux);
      w.Add(static_cast<long long>(s && s->used ? 1 : 0));
      w.EndRow();
      if (w.text().size() >= kStreamChunkBytes) w.FlushTo(out);
    }
  }
  w.FlushTo(out);
  out.Commit();
}

json CalibrationJson(const CalibrationResult& r, const std::vector<CalibrationFrame>& frames,
                     const json& provenance) {
  json j = camera::ToJson(r.camera);
  const double pitch_um = r.camera.sensor.pixel_pitch_um;
  // Uncertainty (1-sigma) of every parameter.
  namespace U = schema::uncertainty;
  namespace R = schema::refraction;
  namespace P = schema::pixel_phase;
  namespace T = schema::temperature_model;
  json unc;
  auto sd = [&](int k) { return k < r.covariance.rows() ? std::sqrt(std::max(0.0, r.covariance(k, k))) : NAN; };
  unc[U::kPrincipalPointXUm] = sd(0) * 1e3;
  unc[U::kPrincipalPointYUm] = sd(1) * 1e3;
  unc[U::kPrincipalPointXPx] = sd(0) * 1e3 / pitch_um;
  unc[U::kPrincipalPointYPx] = sd(1) * 1e3 / pitch_um;
  unc[U::kFocalLengthUm] = sd(2) * 1e3;
  if (r.distortion_sigma_um.size() && r.camera.distortion_kind == camera::DistortionKind::kPolynomial) {
    json terms = json::array();
    const int nt = static_cast<int>(r.distortion_sigma_um.size() / 2);
    for (int k = 0; k < 2 * nt; ++k) {
      int pi, pj;
      camera::PolynomialDistortion::TermPowers(k % nt, &pi, &pj);
      terms.push_back({{"axis", k < nt ? "dx" : "dy"},
                       {"term", camera::PolynomialDistortion::TermName(pi, pj)},
                       {"sigma_um", r.distortion_sigma_um[k]}});
    }
    unc[U::kDistortionCoefficients] = terms;
  }
  j[U::kBlock] = unc;
  json cov;
  cov["parameters"] = r.parameter_names;
  cov["units"] = "mm^2 for principal point and focal length; um^2 for the free distortion "
                 "coordinates (gauge-fixed basis, see distortion.gauge); mixed terms mm*um";
  json rows = json::array();
  for (int a = 0; a < r.covariance.rows(); ++a) {
    json row = json::array();
    for (int b = 0; b < r.covariance.cols(); ++b) row.push_back(r.covariance(a, b));
    rows.push_back(row);
  }
  cov["matrix"] = rows;
  j["covariance"] = cov;
  if (r.refraction.estimated) {
    // Estimated from the stars (refraction_model.h): a property of the data set's site and
    // atmosphere, not of the camera; the camera above is what remains once it is modelled.
    j[R::kBlock] = {{R::kModel, "dzeta = A tan(zeta) + B tan^3(zeta), zenith shared by all frames"},
                       {R::kZenithRaDeg, r.refraction.ZenithRaDeg()},
                       {R::kZenithDecDeg, r.refraction.ZenithDecDeg()},
                       {R::kZenithSigmaDeg, r.refraction.sigma_zenith_rad * kRadToDeg},
                       {R::kAArcsec, r.refraction.a_rad * kRadToArcsec},
                       {R::kASigmaArcsec, r.refraction.sigma_a_rad * kRadToArcsec},
                       {R::kBArcsec, r.refraction.b_rad * kRadToArcsec},
                       {R::kBSigmaArcsec, r.refraction.sigma_b_rad * kRadToArcsec}};
  }
  if (r.pixel_phase.estimated) {
    // Centroid bias of the measuring chain (pixel_phase.h), not part of the camera model.
    j[P::kBlock] = {{P::kModel, "x_true = x + sum_k a_k sin(2 pi k (x - round(x))), y likewise"},
                        {P::kXSinPx, r.pixel_phase.x_sin_px}, {P::kXSigmaPx, r.pixel_phase.x_sigma_px},
                        {P::kYSinPx, r.pixel_phase.y_sin_px}, {P::kYSigmaPx, r.pixel_phase.y_sigma_px}};
  }
  json fit;
  fit["method"] = r.method;
  fit["camera_definition"] = r.camera_definition;
  fit["observations"] = r.fit.observations;
  fit["rejected"] = r.fit.rejected;
  fit["residuals"] = r.fit.residuals;
  fit["parameters"] = r.fit.parameters;
  fit["residual_rms_um"] = r.fit.residual_rms_um;
  fit["residual_rms_px"] = r.fit.residual_rms_um / pitch_um;
  fit["residual_rms_uncorrected_um"] = r.fit.residual_rms_uncorrected_um;
  fit["expected_rms_um"] = r.fit.expected_rms_um;
  fit["unit_weight_sigma"] = r.fit.unit_weight_sigma;
  fit["iterations"] = r.fit.iterations;
  fit["seconds"] = r.fit.seconds;
  int used = 0;
  for (const auto& f : r.frames) used += f.used ? 1 : 0;
  fit["frames_used"] = used;
  fit["frames_total"] = r.frames.size();
  json series = json::array();
  for (const auto& s : r.series)
    series.push_back({{"series", s.series},
                      {"frames", s.frames},
                      {"focal_length_mm", s.focal_length_mm},
                      {"sigma_focal_length_um", s.sigma_f_mm * 1e3},
                      {"principal_point_offset_mm", {s.principal_point_u_mm, s.principal_point_v_mm}},
                      {"sigma_principal_point_um", {s.sigma_u_mm * 1e3, s.sigma_v_mm * 1e3}}});
  fit["series"] = series;
  if (!r.details.is_null()) fit["details"] = r.details;
  j["fit"] = fit;
  j[T::kBlock] = {{T::kType, T::kTypeNone},
                {T::kNote, "temperature dependence is not fitted by this command; "
                           "x0, y0, f hold over the valid_for temperature range"}};
  // Validity: temperatures and field covered by used stars.
  json valid;
  std::map<std::string, std::pair<double, double>> trange;
  double xmin = 1e300, xmax = -1e300, ymin = 1e300, ymax = -1e300;
  for (size_t i = 0; i < frames.size() && i < r.frames.size(); ++i) {
    if (!r.frames[i].used) continue;
    for (const auto& [k, v] : frames[i].temperatures_c) {
      auto it = trange.find(k);
      if (it == trange.end()) trange[k] = {v, v};
      else it->second = {std::min(it->second.first, v), std::max(it->second.second, v)};
    }
    for (const auto& s : frames[i].stars) {
      xmin = std::min(xmin, s.measured_px.x());
      xmax = std::max(xmax, s.measured_px.x());
      ymin = std::min(ymin, s.measured_px.y());
      ymax = std::max(ymax, s.measured_px.y());
    }
  }
  json temps = json::object();
  for (const auto& [k, v] : trange) temps[k] = {{"min_c", v.first}, {"max_c", v.second}};
  valid["temperatures_c"] = temps;
  if (xmin <= xmax) valid["field_px"] = {{"x_min_px", xmin}, {"x_max_px", xmax}, {"y_min_px", ymin}, {"y_max_px", ymax}};
  j["valid_for"] = valid;
  j["provenance"] = provenance;
  return j;
}

}  // namespace starcal::calibrate
