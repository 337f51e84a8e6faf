// Attitudes of frames with the camera held fixed: per frame a 3-angle fit with iterated robust
// rejection (fixed_camera_attitudes.h).
#include "starcal/calibrate/fixed_camera_attitudes.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "starcal/calibrate/frame_fit.h"
#include "starcal/calibrate/robust_stats.h"
#include "starcal/core/error.h"

namespace starcal::calibrate {

namespace {

constexpr int kMaxRejectionRounds = 5;
constexpr double kUnknownSigmaUm = 0.3;  // per-axis sigma when the detector gave none

struct FrameOutcome {
  FrameSolution solution;
  std::vector<StarSolution> stars;
  double sum_sq_um2 = 0.0;  // over kept stars, both axes
  int kept = 0, rejected = 0;
};

// Attitude of one frame with the camera fixed; iterated robust rejection when outlier_sigma > 0.
FrameOutcome SolveOneFrame(const CalibrationFrame& frame, int frame_index,
                           const camera::CameraModel& cam, double outlier_sigma, double sigma_floor_px) {
  const size_t n = frame.stars.size();
  std::vector<Eigen::Vector2d> measured_mm(n), distortion_mm(n);
  std::vector<double> sigma_mm(n);
  for (size_t j = 0; j < n; ++j) {
    const auto& o = frame.stars[j];
    measured_mm[j] = cam.sensor.SensorMmFromPixel(o.measured_px);
    distortion_mm[j] = cam.DistortionMm(measured_mm[j]);
    sigma_mm[j] = StarSigmaMm(o.sigma_px, cam.sensor.pixel_pitch_um, sigma_floor_px, kUnknownSigmaUm);
  }
  std::vector<bool> keep(n, true);
  FrameFitResult fit;
  Eigen::Quaterniond start = frame.cam_from_icrs;
  FrameOutcome out;
  for (int round = 0;; ++round) {
    FrameFitInput in;
    for (size_t j = 0; j < n; ++j) {
      if (!keep[j]) continue;
      in.measured_mm.push_back(measured_mm[j]);
      in.directions_icrs.push_back(frame.stars[j].direction_icrs);
      in.sigma_mm.push_back(sigma_mm[j]);
      in.distortion_mm.push_back(distortion_mm[j]);
    }
    if (in.measured_mm.size() < 3) {
      out.solution.used = false;
      out.solution.reason = fmt::format("{} stars left, an attitude needs 3", in.measured_mm.size());
      break;
    }
    fit = FitFrame(in, start, cam.principal_point_mm.x(), cam.principal_point_mm.y(),
                              cam.focal_length_mm, false, false);
    if (!fit.ok) {
      out.solution.used = false;
      out.solution.reason = "attitude fit did not converge";
      break;
    }
    out.solution.used = true;
    start = fit.cam_from_icrs;
    if (outlier_sigma <= 0 || round == kMaxRejectionRounds) break;
    // Residuals of every star (kept or not) under the current attitude.
    std::vector<double> norms;
    std::vector<Eigen::Vector2d> residual_mm(n);
    for (size_t j = 0; j < n; ++j) {
      const Eigen::Vector3d v = fit.cam_from_icrs * frame.stars[j].direction_icrs;
      const Eigen::Vector2d ideal = cam.focal_length_mm * v.head<2>() / v.z();
      residual_mm[j] = (measured_mm[j] - cam.principal_point_mm + distortion_mm[j]) - ideal;
      if (keep[j]) norms.push_back(residual_mm[j].norm());
    }
    const double sigma = RobustSigmaFromNorms(std::move(norms));
    bool changed = false;
    for (size_t j = 0; j < n; ++j) {
      const bool k = residual_mm[j].cwiseAbs().maxCoeff() <= outlier_sigma * sigma;
      if (k != keep[j]) changed = true;
      keep[j] = k;
    }
    if (!changed) break;
  }
  if (!out.solution.used) return out;
  out.solution.cam_from_icrs = fit.cam_from_icrs;
  out.solution.attitude_sigma_rad = fit.covariance.diagonal().head<3>().cwiseMax(0).cwiseSqrt();
  size_t fit_row = 0;
  for (size_t j = 0; j < n; ++j) {
    StarSolution st;
    st.frame = frame_index;
    st.star = static_cast<int>(j);
    st.used = keep[j];
    const Eigen::Vector3d v = fit.cam_from_icrs * frame.stars[j].direction_icrs;
    if (keep[j]) {
      st.residual_um = fit.residual_mm[fit_row++] * 1e3;
      out.sum_sq_um2 += st.residual_um.squaredNorm();
      ++out.kept;
    } else {
      const Eigen::Vector2d ideal = cam.focal_length_mm * v.head<2>() / v.z();
      st.residual_um = ((measured_mm[j] - cam.principal_point_mm + distortion_mm[j]) - ideal) * 1e3;
      ++out.rejected;
    }
    if (auto px = cam.PixelFromDirection(v)) st.predicted_px = *px;
    out.stars.push_back(st);
  }
  out.solution.stars_used = out.kept;
  out.solution.residual_rms_um = out.kept ? std::sqrt(out.sum_sq_um2 / (2.0 * out.kept)) : NAN;
  return out;
}


}  // namespace

CalibrationResult SolveAttitudesWithFixedCamera(
    const std::vector<CalibrationFrame>& frames, const camera::CameraModel& camera,
    double outlier_sigma, double sigma_floor_px) {
  if (outlier_sigma < 0) throw OptionsError("attitude: outlier_sigma must be >= 0");
  if (sigma_floor_px < 0) throw OptionsError("attitude: sigma_floor_px must be >= 0");
  CalibrationResult result;
  result.method = "fixed-calibration";
  result.camera = camera;
  result.frames.resize(frames.size());
  double ss = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    FrameOutcome o = SolveOneFrame(frames[k], static_cast<int>(k), camera, outlier_sigma, sigma_floor_px);
    result.frames[k] = o.solution;
    if (!o.solution.used) {
      // Stars of a failed frame are kept in the table, unused.
      for (size_t j = 0; j < frames[k].stars.size(); ++j) {
        StarSolution st;
        st.frame = static_cast<int>(k);
        st.star = static_cast<int>(j);
        result.stars.push_back(st);
      }
      continue;
    }
    result.stars.insert(result.stars.end(), o.stars.begin(), o.stars.end());
    ss += o.sum_sq_um2;
    result.fit.observations += o.kept;
    result.fit.rejected += o.rejected;
  }
  result.fit.residuals = 2 * result.fit.observations;
  result.fit.residual_rms_um =
      result.fit.observations ? std::sqrt(ss / (2.0 * result.fit.observations)) : NAN;
  return result;
}


}  // namespace starcal::calibrate
