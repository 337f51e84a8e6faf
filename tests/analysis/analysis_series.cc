#include "analysis_series.h"

#include <cmath>
#include <random>

#include "starcal/core/rotation.h"
#include "starcal/core/units.h"

namespace starcal::analysis::testing {

camera::CameraModel TruthCamera() {
  camera::SensorGeometry sensor{5120, 3840, 6.4};
  return camera::CameraModel::BrownConrady(sensor, 125.0, {0.018, -0.012}, {-1.1e-3, 2.0e-4, 0.0, 1.5e-5, -1.0e-5});
}

Series MakeSeries(const SeriesSpec& sp) {
  Series s;
  s.truth = TruthCamera();
  std::mt19937_64 rng(sp.seed);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> ux(0, s.truth.sensor.width_px - 1), uy(0, s.truth.sensor.height_px - 1);
  std::uniform_int_distribution<int> cls(0, 5);
  const char* classes = "BAFGKM";
  const Eigen::Quaterniond base = CamFromIcrsFromPointing({1.3, 0.5, 0.2});
  const double sigma_px = sp.sigma_um / s.truth.sensor.pixel_pitch_um;
  const Eigen::Vector2d centre = s.truth.sensor.CentrePx();
  const double half_diag_px = 0.5 * std::hypot(s.truth.sensor.width_px - 1.0, s.truth.sensor.height_px - 1.0);
  const int total = sp.series * sp.frames;
  for (int si = 0; si < sp.series; ++si)
    for (int k = 0; k < sp.frames; ++k) {
      const int g = si * sp.frames + k;
      const double t4 = sp.t_start_c + (sp.t_end_c - sp.t_start_c) * (total > 1 ? double(g) / (total - 1) : 0.0);
      camera::CameraModel cam = s.truth;
      cam.focal_length_mm += sp.focal_slope_um_per_c * 1e-3 * (t4 - sp.reference_c);
      FrameContext ctx;
      Eigen::Quaterniond q;
      if (sp.static_mode) {
        ctx.time_s = 4.0 * k;
        q = (base * Eigen::Quaterniond(Eigen::AngleAxisd(kEarthSiderealRateRadPerS * ctx.time_s, Eigen::Vector3d::UnitZ())))
                .normalized();
      } else {
        ctx.time_s = 8.0 * k;
        ctx.platform_angle_deg = k * sp.step_deg;
        q = (Eigen::Quaterniond(Eigen::AngleAxisd(k * sp.step_deg * kDegToRad, Eigen::Vector3d::UnitZ())) * base).normalized();
      }
      calibrate::CalibrationFrame f;
      f.series = "s" + std::to_string(si + 1);
      f.frame_id = f.series + "-" + std::to_string(k);
      f.exposure_ms = k % 2 ? 1000 : 400;
      f.temperatures_c = {{"T2", 25.0 + 3.0 * n(rng)}, {"T3", 0.5 * t4 + 10 + 0.8 * n(rng)}, {"T4", t4 + 0.05 * n(rng)}};
      f.cam_from_icrs = QuaternionFromRotationVector(Eigen::Vector3d(n(rng), n(rng), n(rng)) * 3e-5) * q;
      for (int j = 0; j < sp.stars; ++j) {
        const Eigen::Vector2d px(ux(rng), uy(rng));
        identify::StarObservation o;
        o.spectral_class = classes[cls(rng)];
        o.direction_icrs = q.inverse() * cam.DirectionFromPixel(px);
        Eigen::Vector2d shifted = px;
        auto lc = sp.lateral_colour_um.find(o.spectral_class);
        if (lc != sp.lateral_colour_um.end())
          shifted += (px - centre) * (lc->second / s.truth.sensor.pixel_pitch_um) / half_diag_px;
        o.measured_px = shifted + sigma_px * Eigen::Vector2d(n(rng), n(rng));
        o.sigma_px = sigma_px;
        o.catalog_id = static_cast<uint32_t>(j + 1);
        f.stars.push_back(o);
      }
      s.frames.push_back(f);
      s.contexts.push_back(ctx);
      s.true_attitudes.push_back(q);
    }
  return s;
}

calibrate::CalibrationResult CalibrateSeries(const Series& s, int degree) {
  calibrate::JointOptions o;
  o.distortion_degree = degree;
  return calibrate::CalibrateJoint(s.frames, s.truth.sensor, 125.0, o);
}

}  // namespace starcal::analysis::testing
