#include "starcal/calibrate/frame_fit.h"

#include <cmath>

#include "starcal/identify/attitude_solver.h"

namespace starcal::calibrate {

FrameFitResult FitFrame(const FrameFitInput& in, const Eigen::Quaterniond& start, double u0,
                        double v0, double f, bool fit_pp, bool fit_f) {
  const size_t n = in.measured_mm.size();
  identify::AttitudeStars stars;
  stars.position.resize(n);
  for (size_t i = 0; i < n; ++i)
    stars.position[i] = in.distortion_mm.empty() ? in.measured_mm[i] : Eigen::Vector2d(in.measured_mm[i] + in.distortion_mm[i]);
  stars.directions_icrs = in.directions_icrs;
  stars.sigma = in.sigma_mm;
  identify::AttitudeSolverOptions options;  // 20 iterations, 1e-13 rad, 1e-10 mm
  options.fit_principal_point = fit_pp;
  options.fit_focal_length = fit_f;
  identify::AttitudeSolution s = identify::SolveAttitude(stars, start, Eigen::Vector2d(u0, v0), f, options);
  FrameFitResult out;
  if (!s.ok) return out;  // callers read nothing of a failed fit
  out.ok = true;
  out.cam_from_icrs = s.cam_from_icrs;
  out.u0_mm = s.principal_point.x();
  out.v0_mm = s.principal_point.y();
  out.f_mm = s.focal_length;
  out.covariance = s.covariance;
  out.rms_um = std::sqrt(s.sum_sq / (2.0 * n)) * 1e3;
  out.residual_mm = std::move(s.residual);
  return out;
}

}  // namespace starcal::calibrate
