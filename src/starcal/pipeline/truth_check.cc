#include "starcal/pipeline/truth_check.h"

#include <algorithm>
#include <cmath>

#include "starcal/core/error.h"

namespace starcal::pipeline {

RunTruthComparison CompareRunWithTruth(const calibrate::CalibrationResult& result,
                                       const std::vector<calibrate::CalibrationFrame>& frames,
                                       const sim::Truth& truth, int distortion_degree,
                                       const std::string& truth_source) {
  std::vector<Eigen::Quaterniond> true_att;
  std::vector<double> true_f;
  for (const auto& f : frames) {
    const auto it = std::find(truth.frame_ids.begin(), truth.frame_ids.end(), f.frame_id);
    if (it == truth.frame_ids.end()) throw InputError(truth_source, "no truth for frame " + f.frame_id);
    true_att.push_back(truth.cam_from_icrs[it - truth.frame_ids.begin()]);
    true_f.push_back(truth.focal_length_mm[it - truth.frame_ids.begin()]);
  }
  RunTruthComparison out;
  calibrate::TruthComparison& pooled = out.pooled;
  Eigen::Vector3d att_err2 = Eigen::Vector3d::Zero(), att_sig2 = Eigen::Vector3d::Zero();
  double map2 = 0, x02 = 0, y02 = 0, f2 = 0;
  for (const auto& si : result.series) {
    calibrate::CalibrationResult one = result;
    one.camera.focal_length_mm = si.focal_length_mm;
    one.camera.principal_point_mm = {si.principal_point_u_mm, si.principal_point_v_mm};
    double fsum = 0;
    int n = 0;
    for (size_t k = 0; k < frames.size(); ++k) {
      if (frames[k].series != si.series && result.series.size() > 1) {
        one.frames[k].used = false;
        continue;
      }
      fsum += true_f[k];
      ++n;
    }
    if (n == 0) continue;
    camera::CameraModel true_cam = truth.camera;
    true_cam.focal_length_mm = fsum / n;
    const calibrate::TruthComparison c = calibrate::CompareWithTruth(one, true_cam, true_att, std::max(1, distortion_degree));
    out.series.push_back({si.series, c});
    map2 += c.mapping_rms_um * c.mapping_rms_um;
    pooled.mapping_max_um = std::max(pooled.mapping_max_um, c.mapping_max_um);
    att_err2 += c.attitude_error_rms_arcsec.cwiseAbs2() * c.frames;
    att_sig2 += c.attitude_sigma_rms_arcsec.cwiseAbs2() * c.frames;
    pooled.frames += c.frames;
    x02 += c.x0_error_um * c.x0_error_um, y02 += c.y0_error_um * c.y0_error_um, f2 += c.f_error_um * c.f_error_um;
  }
  const double ns = std::max<size_t>(1, out.series.size());
  pooled.mapping_rms_um = std::sqrt(map2 / ns);
  if (pooled.frames > 0) {
    pooled.attitude_error_rms_arcsec = (att_err2 / pooled.frames).cwiseSqrt();
    pooled.attitude_sigma_rms_arcsec = (att_sig2 / pooled.frames).cwiseSqrt();
  }
  // One series: its signed errors; several: their RMS over the series.
  const bool one_series = out.series.size() == 1;
  pooled.x0_error_um = one_series ? out.series[0].comparison.x0_error_um : std::sqrt(x02 / ns);
  pooled.y0_error_um = one_series ? out.series[0].comparison.y0_error_um : std::sqrt(y02 / ns);
  pooled.f_error_um = one_series ? out.series[0].comparison.f_error_um : std::sqrt(f2 / ns);
  return out;
}

nlohmann::json AccuracyJson(const RunTruthComparison& comparison, const calibrate::CalibrationResult& result) {
  const calibrate::TruthComparison& c = comparison.pooled;
  nlohmann::json per_series = nlohmann::json::array();
  for (const auto& s : comparison.series)
    per_series.push_back({{"series", s.series}, {"frames", s.comparison.frames},
                          {"mapping_error_rms_um", s.comparison.mapping_rms_um},
                          {"mapping_error_max_um", s.comparison.mapping_max_um},
                          {"x0_error_um", s.comparison.x0_error_um}, {"y0_error_um", s.comparison.y0_error_um},
                          {"f_error_um", s.comparison.f_error_um}});
  auto triple = [](const Eigen::Vector3d& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
  return {{"mapping_error_rms_um", c.mapping_rms_um},
          {"mapping_error_max_um", c.mapping_max_um},
          {"attitude_error_rms_arcsec", triple(c.attitude_error_rms_arcsec)},
          {"attitude_sigma_rms_arcsec", triple(c.attitude_sigma_rms_arcsec)},
          {"x0_error_um", c.x0_error_um}, {"y0_error_um", c.y0_error_um}, {"f_error_um", c.f_error_um},
          {"residual_rms_um", result.fit.residual_rms_um}, {"expected_rms_um", result.fit.expected_rms_um},
          {"residual_rms_uncorrected_um", result.fit.residual_rms_uncorrected_um},
          {"frames", c.frames}, {"method", result.method}, {"seconds", result.fit.seconds},
          {"series", per_series}};
}

}  // namespace starcal::pipeline
