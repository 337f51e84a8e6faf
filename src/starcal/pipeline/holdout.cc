#include "starcal/pipeline/holdout.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "starcal/calibrate/frame_fit.h"
#include "starcal/calibrate/ground_models.h"
#include "starcal/calibrate/robust_stats.h"
#include "starcal/core/csv.h"
#include "starcal/core/error.h"
#include "starcal/core/units.h"

namespace starcal::pipeline {

namespace {

double Spread(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}

}  // namespace

bool HoldoutOptions::IsValid(std::string* error) const {
  if (!(outlier_sigma >= 0)) {
    if (error) *error = "holdout outlier_sigma must be >= 0";
    return false;
  }
  if (!(sigma_floor_px >= 0)) {
    if (error) *error = "holdout sigma_floor_px must be >= 0";
    return false;
  }
  if (min_training_frames < 1) {
    if (error) *error = "holdout min_training_frames must be >= 1";
    return false;
  }
  return true;
}

HoldoutSummary RunHoldout(const std::vector<calibrate::CalibrationFrame>& frames,
                          const Calibrator& calibrator, const HoldoutOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError(why);
  HoldoutSummary s;
  std::vector<double> fs_px, x0s, y0s;
  double ss_px2 = 0;
  int n_stars = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    HoldoutFold fold;
    fold.fold = static_cast<int>(k);
    fold.frame_id = frames[k].frame_id;
    std::vector<calibrate::CalibrationFrame> training;
    for (size_t i = 0; i < frames.size(); ++i)
      if (i != k) training.push_back(frames[i]);
    if (static_cast<int>(training.size()) < options.min_training_frames) {
      fold.reason = fmt::format("{} training frames, at least {} needed", training.size(),
                                options.min_training_frames);
      s.folds.push_back(fold);
      continue;
    }
    calibrate::CalibrationResult cal;
    try {
      cal = calibrator(training);
    } catch (const SolveError& e) {
      fold.reason = std::string("calibration failed: ") + e.what();
      s.folds.push_back(fold);
      continue;
    }
    const double pitch_mm = cal.camera.sensor.pixel_pitch_um * 1e-3;
    fold.f_mm = cal.camera.focal_length_mm;
    fold.x0_px = cal.camera.principal_point_px().x();
    fold.y0_px = cal.camera.principal_point_px().y();
    fold.training_rms_px = cal.fit.residual_rms_um * 1e-3 / pitch_mm;
    // The fold's refraction estimate (same site and epoch) and centroid pixel-phase correction
    // (same detector and centroider) apply to the held-out frame too.
    calibrate::CalibrationFrame heldout = frames[k];
    fold.refraction = cal.refraction;
    calibrate::ApplyGroundModels({cal.refraction, cal.pixel_phase}, &heldout);
    const calibrate::CalibrationResult test =
        SolveAttitudesWithFixedCamera({heldout}, cal.camera, options.outlier_sigma, options.sigma_floor_px);
    const auto& sol = test.frames.front();
    if (!sol.used) {
      fold.reason = "held-out attitude: " + sol.reason;
      s.folds.push_back(fold);
      continue;
    }
    fold.ok = true;
    fold.cam_from_icrs = sol.cam_from_icrs;
    fold.heldout_rms_px = sol.residual_rms_um * 1e-3 / pitch_mm;
    fold.stars = test.fit.observations;
    fold.stars_rejected = test.fit.rejected;
    fold.heldout_stars = test.stars;
    for (auto& st : fold.heldout_stars) st.frame = fold.fold;
    ss_px2 += fold.heldout_rms_px * fold.heldout_rms_px * 2.0 * fold.stars;
    n_stars += fold.stars;
    fs_px.push_back(fold.f_mm / pitch_mm);
    x0s.push_back(fold.x0_px);
    y0s.push_back(fold.y0_px);
    s.f_mean_mm += fold.f_mm;
    ++s.folds_ok;
    s.folds.push_back(std::move(fold));
  }
  s.heldout_rms_px = n_stars ? std::sqrt(ss_px2 / (2.0 * n_stars)) : NAN;
  s.f_mean_mm = s.folds_ok ? s.f_mean_mm / s.folds_ok : NAN;
  s.f_spread_px = Spread(fs_px);
  s.x0_spread_px = Spread(x0s);
  s.y0_spread_px = Spread(y0s);
  return s;
}

std::string HoldoutCsv(const HoldoutSummary& s) {
  CsvWriter w({"fold", "frame_id", "f_mm", "x0_px", "y0_px", "heldout_rms_px", "stars",
               "training_rms_px", "stars_rejected", "status", "reason", "refraction_a_arcsec",
               "zenith_ra_deg", "zenith_dec_deg"});
  for (const auto& f : s.folds) {
    w.Add(f.fold).Add(f.frame_id);
    if (f.ok)
      w.Add(f.f_mm).Add(f.x0_px).Add(f.y0_px).Add(f.heldout_rms_px);
    else
      w.Add(NAN).Add(NAN).Add(NAN).Add(NAN);
    w.Add(f.stars).Add(f.ok ? f.training_rms_px : NAN).Add(f.stars_rejected);
    w.Add(f.ok ? "ok" : "failed").Add(f.reason);
    if (f.ok && f.refraction.estimated) {
      w.Add(f.refraction.a_rad * kRadToArcsec).Add(f.refraction.ZenithRaDeg()).Add(f.refraction.ZenithDecDeg());
    } else {
      w.Add(NAN).Add(NAN).Add(NAN);
    }
    w.EndRow();
  }
  return w.text();
}

nlohmann::json HoldoutJson(const HoldoutSummary& s) {
  nlohmann::json folds = nlohmann::json::array();
  for (const auto& f : s.folds) {
    nlohmann::json j = {{"fold", f.fold}, {"frame_id", f.frame_id}, {"ok", f.ok}};
    if (!f.ok) {
      j["reason"] = f.reason;
    } else {
      j["f_mm"] = f.f_mm;
      j["x0_px"] = f.x0_px;
      j["y0_px"] = f.y0_px;
      j["training_rms_px"] = f.training_rms_px;
      j["heldout_rms_px"] = f.heldout_rms_px;
      j["stars"] = f.stars;
      j["stars_rejected"] = f.stars_rejected;
      if (f.refraction.estimated) {
        j["refraction"] = {{"zenith_ra_deg", f.refraction.ZenithRaDeg()},
                           {"zenith_dec_deg", f.refraction.ZenithDecDeg()},
                           {"a_arcsec", f.refraction.a_rad * kRadToArcsec},
                           {"b_arcsec", f.refraction.b_rad * kRadToArcsec}};
      }
    }
    folds.push_back(j);
  }
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"folds", folds},
          {"folds_ok", s.folds_ok},
          {"heldout_rms_px", num(s.heldout_rms_px)},
          {"f_mean_mm", num(s.f_mean_mm)},
          {"f_spread_px", num(s.f_spread_px)},
          {"x0_spread_px", num(s.x0_spread_px)},
          {"y0_spread_px", num(s.y0_spread_px)}};
}

std::string HoldoutStarsCsv(const HoldoutSummary& s,
                            const std::vector<calibrate::CalibrationFrame>& frames,
                            double pixel_pitch_um) {
  CsvWriter w({"fold", "frame_id", "catalog_id", "x_px", "y_px", "x_pred_px", "y_pred_px", "dx_px",
               "dy_px", "used", "ra_apparent_deg", "dec_apparent_deg"});
  for (const auto& f : s.folds) {
    if (!f.ok) continue;
    const auto& frame = frames.at(f.fold);
    for (const auto& st : f.heldout_stars) {
      const auto& o = frame.stars.at(st.star);
      w.Add(f.fold).Add(f.frame_id).Add(static_cast<long long>(o.catalog_id));
      w.Add(o.measured_px.x()).Add(o.measured_px.y()).Add(st.predicted_px.x()).Add(st.predicted_px.y());
      w.Add(st.residual_um.x() / pixel_pitch_um).Add(st.residual_um.y() / pixel_pitch_um);
      w.Add(st.used ? 1 : 0);
      const Eigen::Vector3d& d = o.direction_icrs;
      double ra_deg = std::atan2(d.y(), d.x()) * kRadToDeg;
      if (ra_deg < 0) ra_deg += 360.0;
      w.Add(ra_deg).Add(std::asin(std::clamp(d.z(), -1.0, 1.0)) * kRadToDeg);
      w.EndRow();
    }
  }
  return w.text();
}

}  // namespace starcal::pipeline
