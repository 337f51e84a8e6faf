#include "starcal/calibrate/stepwise_calibration.h"

#include <Eigen/Cholesky>
#include <chrono>
#include <algorithm>
#include <cmath>
#include <map>

#include <fmt/format.h>

#include "starcal/calibrate/frame_fit.h"
#include "starcal/calibrate/robust_stats.h"
#include "starcal/camera/canonicalize.h"
#include "starcal/camera/gauge.h"
#include "starcal/camera/polynomial_distortion.h"
#include "starcal/core/error.h"

namespace starcal::calibrate {

bool StepwiseOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (distortion_degree < 1 || distortion_degree > camera::PolynomialDistortion::kMaxDegree)
    return fail("stepwise distortion degree must be in [1, 8]");
  if (iterations < 0 || iterations > 50) return fail("iterations must be in [0, 50]");
  if (!(outlier_threshold > 1)) return fail("outlier threshold must be > 1 sigma");
  if (!(default_sigma_um > 0)) return fail("default sigma must be positive");
  if (min_stars_per_frame < 4) return fail("min stars per frame must be >= 4");
  return true;
}

namespace {

using nlohmann::json;

struct SeriesOutcome {
  camera::CameraModel model;              // canonical model of the series
  std::vector<int> frames;                // indices into the input
  std::vector<Eigen::Quaterniond> attitudes;  // canonical-frame attitudes
  std::vector<std::vector<bool>> used;    // per frame, per star
  json table;                             // per-frame step-1/2 results
  SeriesIntrinsics intrinsics;
  double rms_uncorrected_um = 0;
  std::vector<std::vector<Eigen::Vector2d>> uncorrected_um;  // step-3 pinhole residuals per star
  Eigen::VectorXd distortion_sigma_um;
};

FrameFitInput MakeInput(const CalibrationFrame& fr, const camera::SensorGeometry& sensor,
                        double default_sigma_um, const std::vector<bool>* used) {
  FrameFitInput in;
  for (size_t j = 0; j < fr.stars.size(); ++j) {
    if (used && !(*used)[j]) continue;
    const auto& o = fr.stars[j];
    in.measured_mm.push_back(sensor.SensorMmFromPixel(o.measured_px));
    in.directions_icrs.push_back(o.direction_icrs);
    in.sigma_mm.push_back(StarSigmaMm(o.sigma_px, sensor.pixel_pitch_um, 0.0, default_sigma_um));
  }
  return in;
}

SeriesOutcome CalibrateSeries(const std::vector<CalibrationFrame>& all, const std::vector<int>& idx,
                              const camera::SensorGeometry& sensor, double f0,
                              const StepwiseOptions& opt) {
  SeriesOutcome out;
  out.frames = idx;
  const size_t nf = idx.size();
  std::vector<FrameFitInput> inputs(nf);
  out.used.resize(nf);
  for (size_t k = 0; k < nf; ++k) {
    inputs[k] = MakeInput(all[idx[k]], sensor, opt.default_sigma_um, nullptr);
    out.used[k].assign(all[idx[k]].stars.size(), true);
  }
  // Step 1: 6 parameters per frame.
  std::vector<double> u0s, v0s, fs1;
  json table = json::array();
  std::vector<FrameFitResult> step1(nf), step2(nf);
  for (size_t k = 0; k < nf; ++k) {
    step1[k] = FitFrame(inputs[k], all[idx[k]].cam_from_icrs, 0, 0, f0, true, true);
    if (step1[k].ok) {
      u0s.push_back(step1[k].u0_mm);
      v0s.push_back(step1[k].v0_mm);
      fs1.push_back(step1[k].f_mm);
    }
  }
  if (u0s.empty()) throw SolveError("stepwise: no frame could be fitted in step 1");
  double u0, v0, su, sv;
  MeanAndStd(u0s, &u0, &su);
  MeanAndStd(v0s, &v0, &sv);
  // Step 2: 4 parameters with the series mean principal point.
  std::vector<double> fs;
  for (size_t k = 0; k < nf; ++k) {
    step2[k] = FitFrame(inputs[k], step1[k].ok ? step1[k].cam_from_icrs : all[idx[k]].cam_from_icrs,
                        u0, v0, f0, false, true);
    if (step2[k].ok) fs.push_back(step2[k].f_mm);
  }
  double f, sf;
  MeanAndStd(fs, &f, &sf);
  for (size_t k = 0; k < nf; ++k) {
    const auto& a = step1[k];
    const auto& b = step2[k];
    table.push_back({{"frame_id", all[idx[k]].frame_id},
                     {"stars", inputs[k].measured_mm.size()},
                     {"step1_x0_offset_um", a.u0_mm * 1e3},
                     {"step1_y0_offset_um", a.v0_mm * 1e3},
                     {"step1_f_mm", a.f_mm},
                     {"step1_sigma_x0_um", std::sqrt(a.covariance(3, 3)) * 1e3},
                     {"step1_sigma_y0_um", std::sqrt(a.covariance(4, 4)) * 1e3},
                     {"step1_sigma_f_um", std::sqrt(a.covariance(5, 5)) * 1e3},
                     {"step1_rms_um", a.rms_um},
                     {"step2_f_mm", b.f_mm},
                     {"step2_sigma_f_um", std::sqrt(b.covariance(5, 5)) * 1e3},
                     {"step2_rms_um", b.rms_um}});
  }
  out.table = {{"frames", table},
               {"mean_x0_offset_um", u0 * 1e3}, {"std_x0_um", su * 1e3},
               {"mean_y0_offset_um", v0 * 1e3}, {"std_y0_um", sv * 1e3},
               {"mean_f_mm", f}, {"std_f_um", sf * 1e3}};
  // Steps 3-4 with iterations.
  const int degree = opt.distortion_degree;
  const int nt = camera::PolynomialDistortion::NumTerms(degree);
  const double radius = sensor.NormalisationRadiusMm();
  Eigen::VectorXd coeffs = Eigen::VectorXd::Zero(2 * nt);  // full [du; dv] in um
  std::vector<Eigen::Quaterniond> att(nf);
  for (size_t k = 0; k < nf; ++k) att[k] = step2[k].ok ? step2[k].cam_from_icrs : all[idx[k]].cam_from_icrs;
  std::vector<double> mono(nt);
  out.uncorrected_um.assign(nf, {});
  camera::CameraModel current = camera::CameraModel::Pinhole(sensor, f, {u0, v0});
  double ss_unc = 0;
  int n_unc = 0;
  for (int it = 0; it <= opt.iterations + 1; ++it) {
    // Step 3: attitude only, with the current distortion, all currently used stars.
    std::vector<FrameFitInput> used_in(nf);
    for (size_t k = 0; k < nf; ++k) {
      used_in[k] = MakeInput(all[idx[k]], sensor, opt.default_sigma_um, &out.used[k]);
      for (const auto& m : used_in[k].measured_mm) used_in[k].distortion_mm.push_back(current.DistortionMm(m));
      if (used_in[k].measured_mm.size() < static_cast<size_t>(opt.min_stars_per_frame)) continue;
      const auto r3 = FitFrame(used_in[k], att[k], u0, v0, f, false, false);
      if (r3.ok) att[k] = r3.cam_from_icrs;
      if (it == 0) {  // every star is still used in the first pass
        out.uncorrected_um[k].clear();
        for (const auto& r : r3.residual_mm) {
          ss_unc += r.squaredNorm();
          ++n_unc;
          out.uncorrected_um[k].push_back(r * 1e3);
        }
      }
    }
    // Step 4: full polynomial fit of the needed correction f X/Z - (u - u0), weighted.
    Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(nt, nt);
    Eigen::MatrixXd atb = Eigen::MatrixXd::Zero(nt, 2);
    std::vector<std::pair<double, size_t>> norms;
    for (size_t k = 0; k < nf; ++k) {
      const auto& fr = all[idx[k]];
      const Eigen::Matrix3d r = att[k].toRotationMatrix();
      for (size_t j = 0; j < fr.stars.size(); ++j) {
        if (!out.used[k][j]) continue;
        const Eigen::Vector2d m = sensor.SensorMmFromPixel(fr.stars[j].measured_px);
        const Eigen::Vector3d v = r * fr.stars[j].direction_icrs;
        const Eigen::Vector2d need_um = (f * v.head<2>() / v.z() - (m - Eigen::Vector2d(u0, v0))) * 1e3;
        const double sig = StarSigmaMm(fr.stars[j].sigma_px, sensor.pixel_pitch_um, 0.0, opt.default_sigma_um) * 1e3;
        camera::PolynomialDistortion::BasisValues(degree, m.x() / radius, m.y() / radius, mono.data());
        const Eigen::Map<const Eigen::VectorXd> b(mono.data(), nt);
        const double w = 1.0 / (sig * sig);
        ata += w * b * b.transpose();
        atb.col(0) += w * b * need_um.x();
        atb.col(1) += w * b * need_um.y();
      }
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(ata);
    const Eigen::MatrixXd sol = ldlt.solve(atb);
    if (!sol.allFinite()) throw SolveError("stepwise: distortion fit is singular (too few stars)");
    coeffs.head(nt) = sol.col(0);
    coeffs.tail(nt) = sol.col(1);
    out.distortion_sigma_um = ldlt.solve(Eigen::MatrixXd::Identity(nt, nt)).diagonal().cwiseSqrt();
    current = camera::CameraModel::Polynomial(sensor, f, {u0, v0}, degree, coeffs);
    // Outlier rejection on the corrected residuals.
    if (it < opt.iterations + 1) {
      std::vector<double> nr;
      std::vector<std::vector<double>> per(nf);
      for (size_t k = 0; k < nf; ++k) {
        const auto& fr = all[idx[k]];
        const Eigen::Matrix3d r = att[k].toRotationMatrix();
        per[k].resize(fr.stars.size());
        for (size_t j = 0; j < fr.stars.size(); ++j) {
          const Eigen::Vector2d m = sensor.SensorMmFromPixel(fr.stars[j].measured_px);
          const Eigen::Vector3d v = r * fr.stars[j].direction_icrs;
          const Eigen::Vector2d res = m - Eigen::Vector2d(u0, v0) + current.DistortionMm(m) - f * v.head<2>() / v.z();
          const double sig = StarSigmaMm(fr.stars[j].sigma_px, sensor.pixel_pitch_um, 0.0, opt.default_sigma_um);
          per[k][j] = res.norm() / sig;
          if (out.used[k][j]) nr.push_back(per[k][j]);
        }
      }
      const double sigma = RobustSigmaFromNorms(std::move(nr));
      for (size_t k = 0; k < nf; ++k)
        for (size_t j = 0; j < per[k].size(); ++j) out.used[k][j] = per[k][j] <= opt.outlier_threshold * sigma;
    }
  }
  out.rms_uncorrected_um = n_unc ? std::sqrt(ss_unc / (2.0 * n_unc)) * 1e3 : NAN;
  // Into the documented gauge.
  camera::CanonicalizeOptions copt;
  copt.degree = degree;
  const auto canon = camera::CanonicalizeModel(current, copt);
  out.model = canon.model;
  out.attitudes.resize(nf);
  for (size_t k = 0; k < nf; ++k) out.attitudes[k] = (canon.canonical_from_input * att[k]).normalized();
  out.intrinsics.series = all[idx[0]].series;
  out.intrinsics.principal_point_u_mm = canon.model.principal_point_mm.x();
  out.intrinsics.principal_point_v_mm = canon.model.principal_point_mm.y();
  out.intrinsics.focal_length_mm = canon.model.focal_length_mm;
  const double nfr = static_cast<double>(u0s.size());
  out.intrinsics.sigma_u_mm = su / std::sqrt(nfr);
  out.intrinsics.sigma_v_mm = sv / std::sqrt(nfr);
  out.intrinsics.sigma_f_mm = sf / std::sqrt(static_cast<double>(fs.size()));
  // One fitted frame: no scatter, so the frame's own least-squares 1-sigma (steps 1 and 2).
  const auto first_ok = [](const std::vector<FrameFitResult>& fits) {
    return std::find_if(fits.begin(), fits.end(), [](const FrameFitResult& r) { return r.ok; });
  };
  if (u0s.size() == 1) {
    const auto it = first_ok(step1);
    out.intrinsics.sigma_u_mm = std::sqrt(std::max(0.0, it->covariance(3, 3)));
    out.intrinsics.sigma_v_mm = std::sqrt(std::max(0.0, it->covariance(4, 4)));
  }
  if (fs.size() == 1) out.intrinsics.sigma_f_mm = std::sqrt(std::max(0.0, first_ok(step2)->covariance(5, 5)));
  out.intrinsics.frames = static_cast<int>(nf);
  out.table["canonicalize_fit_rms_um"] = canon.fit_rms_um;
  return out;
}

}  // namespace

CalibrationResult CalibrateStepwise(const std::vector<CalibrationFrame>& frames,
                                    const camera::SensorGeometry& sensor,
                                    double nominal_focal_length_mm, const StepwiseOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("stepwise calibration: " + why);
  const auto t0 = std::chrono::steady_clock::now();
  std::map<std::string, std::vector<int>> by_series;
  std::vector<std::string> order;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].stars.size() < static_cast<size_t>(options.min_stars_per_frame)) continue;
    if (!by_series.count(frames[i].series)) order.push_back(frames[i].series);
    by_series[frames[i].series].push_back(static_cast<int>(i));
  }
  if (order.empty()) throw SolveError("no frame has enough identified stars to calibrate");
  CalibrationResult result;
  result.method = "stepwise";
  result.frames.assign(frames.size(), FrameSolution());
  for (size_t i = 0; i < frames.size(); ++i)
    result.frames[i].reason = fmt::format("fewer than {} identified stars", options.min_stars_per_frame);
  result.details = json::object();
  result.details["series"] = json::array();
  std::vector<std::vector<bool>> used(frames.size());
  std::vector<const camera::CameraModel*> model_of(frames.size(), nullptr);
  std::vector<const std::vector<Eigen::Vector2d>*> uncorrected_of(frames.size(), nullptr);
  std::vector<SeriesOutcome> outcomes;
  outcomes.reserve(order.size());
  double ss_unc = 0;
  int n_unc = 0;
  for (const auto& name : order) {
    outcomes.push_back(CalibrateSeries(frames, by_series[name], sensor, nominal_focal_length_mm, options));
    const SeriesOutcome& so = outcomes.back();
    result.series.push_back(so.intrinsics);
    json t = so.table;
    t["series"] = name;
    result.details["series"].push_back(t);
    for (size_t k = 0; k < so.frames.size(); ++k) {
      const int i = so.frames[k];
      result.frames[i].used = true;
      result.frames[i].reason.clear();
      result.frames[i].cam_from_icrs = so.attitudes[k];
      used[i] = so.used[k];
      model_of[i] = &so.model;
      uncorrected_of[i] = &so.uncorrected_um[k];
    }
    ss_unc += so.rms_uncorrected_um * so.rms_uncorrected_um * so.frames.size();
    n_unc += static_cast<int>(so.frames.size());
  }
  result.camera = outcomes.front().model;
  if (outcomes.size() > 1) result.camera_definition = "first series (stepwise fits each series alone; all in fit.series)";
  result.parameter_names = {"principal_point_u_mm", "principal_point_v_mm", "focal_length_mm"};
  const auto& s0 = outcomes.front().intrinsics;
  result.parameters = Eigen::Vector3d(s0.principal_point_u_mm, s0.principal_point_v_mm, s0.focal_length_mm);
  result.covariance = Eigen::Vector3d(s0.sigma_u_mm * s0.sigma_u_mm, s0.sigma_v_mm * s0.sigma_v_mm,
                                      s0.sigma_f_mm * s0.sigma_f_mm).asDiagonal();
  {
    const Eigen::VectorXd& s = outcomes.front().distortion_sigma_um;
    result.distortion_sigma_um.resize(2 * s.size());
    result.distortion_sigma_um << s, s;
  }
  // Final residuals and attitude uncertainty with each series' canonical model.
  double ss = 0, sig_ss = 0;
  int nobs = 0, rejected = 0, used_frames = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    FrameSolution& fs = result.frames[i];
    if (!fs.used) {
      for (size_t j = 0; j < frames[i].stars.size(); ++j) result.stars.push_back({static_cast<int>(i), static_cast<int>(j)});
      continue;
    }
    ++used_frames;
    const camera::CameraModel& cam = *model_of[i];
    FrameFitInput in = MakeInput(frames[i], sensor, options.default_sigma_um, &used[i]);
    for (const auto& m : in.measured_mm) in.distortion_mm.push_back(cam.DistortionMm(m));
    const auto fit = FitFrame(in, fs.cam_from_icrs, cam.principal_point_mm.x(), cam.principal_point_mm.y(),
                              cam.focal_length_mm, false, false);
    if (fit.ok) fs.cam_from_icrs = fit.cam_from_icrs;
    fs.attitude_sigma_rad = fit.covariance.diagonal().head<3>().cwiseMax(0).cwiseSqrt();
    const Eigen::Matrix3d r = fs.cam_from_icrs.toRotationMatrix();
    double fss = 0;
    int fn = 0;
    for (size_t j = 0; j < frames[i].stars.size(); ++j) {
      const auto& o = frames[i].stars[j];
      StarSolution st;
      st.frame = static_cast<int>(i);
      st.star = static_cast<int>(j);
      st.used = used[i][j];
      const Eigen::Vector3d v = r * o.direction_icrs;
      st.residual_um = (cam.TangentPlaneMm(o.measured_px) - cam.focal_length_mm * v.head<2>() / v.z()) * 1e3;
      if (auto px = cam.PixelFromDirection(v)) st.predicted_px = *px;
      if (uncorrected_of[i] && j < uncorrected_of[i]->size()) st.residual_uncorrected_um = (*uncorrected_of[i])[j];
      if (st.used) {
        fss += st.residual_um.squaredNorm();
        ++fn;
        const double sig = StarSigmaMm(o.sigma_px, sensor.pixel_pitch_um, 0.0, options.default_sigma_um) * 1e3;
        sig_ss += sig * sig;
      } else {
        ++rejected;
      }
      result.stars.push_back(st);
    }
    fs.stars_used = fn;
    fs.residual_rms_um = fn ? std::sqrt(fss / (2.0 * fn)) : NAN;
    ss += fss;
    nobs += fn;
  }
  FitStatistics& fit = result.fit;
  // Free distortion coordinates: the polynomial space less the gauge fields in it (6; 4 at degree 1).
  const int nc = camera::GaugeFixedPolynomial(options.distortion_degree, sensor).num_free();
  fit.observations = nobs;
  fit.rejected = rejected;
  fit.residuals = 2 * nobs;
  fit.parameters = 3 * used_frames + 3 * static_cast<int>(order.size()) + nc;
  fit.residual_rms_um = nobs ? std::sqrt(ss / (2.0 * nobs)) : NAN;
  fit.residual_rms_uncorrected_um = n_unc ? std::sqrt(ss_unc / n_unc) : NAN;
  fit.expected_rms_um = nobs ? std::sqrt(sig_ss / nobs) * std::sqrt(1.0 - double(fit.parameters) / fit.residuals) : NAN;
  fit.unit_weight_sigma = NAN;
  fit.iterations = options.iterations + 2;
  fit.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace starcal::calibrate
