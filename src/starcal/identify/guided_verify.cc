#include "starcal/identify/guided_verify.h"

#include <algorithm>
#include <cmath>

#include "starcal/core/units.h"
#include "starcal/identify/lis_verify.h"

namespace starcal::identify {

double GuidedMatchFalseMatchProbability(const IdentifiedFrame& frame,
                                        const std::vector<detect::Detection>& detections,
                                        const std::vector<CandidateStar>& candidates,
                                        const camera::CameraModel& camera_in, const GuidedMatchOptions& options) {
  if (!frame.ok) return 1.0;
  camera::CameraModel camera = camera_in;
  camera.focal_length_mm = frame.focal_length_mm;
  const Eigen::Matrix3d r = frame.cam_from_icrs.toRotationMatrix();
  const double w = camera.sensor.width_px, h = camera.sensor.height_px;
  int on_sensor = 0;
  for (const CandidateStar& c : candidates) {
    const Eigen::Vector3d v = r * c.direction_icrs;
    if (v.z() <= 0.1) continue;
    const auto px = camera.PixelFromDirection(v);
    if (px && px->x() >= -0.5 && px->y() >= -0.5 && px->x() <= w - 0.5 && px->y() <= h - 0.5) ++on_sensor;
  }
  const double tolerance_px = options.final_tolerance_px;
  const double p_hit = std::min(1.0, on_sensor * kPi * tolerance_px * tolerance_px / (w * h));
  // Hypotheses of the coarse vote (guided_match.cc: scale steps of 0.02, roll steps of 1 deg,
  // translations within the margin tan(max pointing error) f 1.2).
  const double f_px = camera_in.focal_length_mm / (camera.sensor.pixel_pitch_um * kMmPerUm);
  const double margin_px = std::tan(options.max_pointing_error_deg * kDegToRad) * f_px * 1.2;
  const double scales = 2.0 * std::ceil(options.max_focal_error / 0.02) + 1.0;
  const double rolls = 2.0 * std::ceil(options.max_pointing_error_deg) + 1.0;
  const double translations = std::max(1.0, kPi * std::pow(margin_px / tolerance_px, 2));
  const double tail = BinomialUpperTail(static_cast<int>(detections.size()), static_cast<int>(frame.stars.size()), p_hit);
  return std::min(1.0, tail * scales * rolls * translations);
}

}  // namespace starcal::identify
