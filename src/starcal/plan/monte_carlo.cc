#include "starcal/plan/monte_carlo.h"

#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "starcal/calibrate/joint_calibration.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/series/manifest.h"

namespace starcal::plan {

series::Manifest PlannedManifestOfSimulation(const std::string& dir) {
  series::Manifest m = series::ReadManifest(dir + "/manifest.json");
  const sim::Truth truth = sim::ReadTruth(dir + "/truth.json");
  if (truth.cam_from_icrs.size() != m.frames.size())
    throw InputError(dir + "/truth.json", "frame count differs from the manifest's");
  for (size_t i = 0; i < m.frames.size(); ++i) {
    m.frames[i].pointing_hint = PointingFromCamFromIcrs(truth.cam_from_icrs[i]);
    m.frames[i].detections_path.clear();
    m.frames[i].image_path.clear();
  }
  return m;
}

namespace {

// The identified frames of a simulated series, as identification hands them to calibration:
// the detected stars with their measured centroid, its sigma and the apparent direction.
std::vector<calibrate::CalibrationFrame> CalibrationFramesOf(const std::vector<sim::SimulatedFrame>& sim_frames,
                                                             const catalog::Catalog& cat,
                                                             const sim::SimulationOptions& o) {
  std::vector<calibrate::CalibrationFrame> out;
  for (const auto& sf : sim_frames) {
    calibrate::CalibrationFrame fr;
    fr.frame_id = sf.id;
    fr.series = sf.series;
    fr.exposure_ms = o.exposure_ms;
    fr.temperatures_c = sf.temperatures_c;
    fr.cam_from_icrs = sf.cam_from_icrs;
    const astrometry::ApparentPlaces places(sf.time, o.site, std::nullopt, o.physics);
    for (const auto& ts : sf.stars) {
      if (!ts.detected) continue;
      const long index = cat.FindById(ts.catalog_id);
      if (index < 0) throw SolveError(fmt::format("star {} of frame {} is not in the catalogue", ts.catalog_id, sf.id));
      identify::StarObservation ob;
      ob.detection_index = static_cast<int>(fr.stars.size());
      ob.measured_px = ts.measured_px;
      ob.sigma_px = o.centroid_sigma_um / o.pixel_pitch_um;
      ob.catalog_index = static_cast<uint32_t>(index);
      ob.catalog_id = ts.catalog_id;
      ob.direction_icrs = places.DirectionIcrs(cat.star(index));
      ob.v_mag = ts.v_mag;
      fr.stars.push_back(ob);
    }
    out.push_back(std::move(fr));
  }
  return out;
}

}  // namespace

MonteCarloResult RunMonteCarlo(const catalog::Catalog& cat, const catalog::CatalogOptions& catalog_options,
                               const MonteCarloOptions& o) {
  if (o.draws < 1) throw OptionsError("Monte Carlo: draws must be >= 1");
  if (o.scratch_dir.empty()) throw OptionsError("Monte Carlo: a scratch folder is needed");
  if (o.simulation.sigma_by_magnitude)
    throw OptionsError("Monte Carlo: the plan assumes one centroid sigma (sigma_by_magnitude off)");
  MonteCarloResult r;
  PlanOptions po;
  po.stars_per_frame = o.simulation.stars_per_frame;
  po.centroid_sigma_um = o.simulation.centroid_sigma_um;
  po.distortion_degree = o.distortion_degree;
  po.physics = o.simulation.physics;
  calibrate::JointOptions jo;  // as `starcal calibrate --method joint`
  jo.distortion_degree = o.distortion_degree;
  const camera::CameraModel truth = sim::TrueCamera(o.simulation);
  Eigen::Vector3d att2 = Eigen::Vector3d::Zero();
  double map2 = 0;
  for (int d = 0; d < o.draws; ++d) {
    sim::SimulationOptions so = o.simulation;
    so.seed = o.simulation.seed + d;
    const std::string dir = fmt::format("{}/draw{:03d}", o.scratch_dir, d);
    const std::vector<sim::SimulatedFrame> frames = sim::SimulateSeries(so, cat, catalog_options, dir);
    if (d == 0) {
      const series::Manifest planned = PlannedManifestOfSimulation(dir);
      r.predicted = PredictAccuracy(PredictFrames(planned, cat, po), static_cast<int>(planned.frames.size()),
                                    NominalCamera(planned), po);
    }
    const auto cal_frames = CalibrationFramesOf(frames, cat, so);
    const calibrate::CalibrationResult fit =
        calibrate::CalibrateJoint(cal_frames, truth.sensor, o.simulation.focal_length_mm * (1 + so.nominal_focal_error), jo);
    std::vector<Eigen::Quaterniond> attitudes;
    for (const auto& f : frames) attitudes.push_back(f.cam_from_icrs);
    const calibrate::TruthComparison c = calibrate::CompareWithTruth(fit, truth, attitudes, o.distortion_degree);
    r.per_draw.push_back(c);
    const Eigen::Vector2d pp(c.x0_error_um, c.y0_error_um);
    r.principal_point_error_rms_um += pp.cwiseAbs2();
    r.principal_point_error_mean_um += pp;
    r.focal_length_error_rms_um += c.f_error_um * c.f_error_um;
    r.focal_length_error_mean_um += c.f_error_um;
    map2 += c.mapping_rms_um * c.mapping_rms_um;
    // CompareWithTruth's RMS about the mean over frames, made unbiased (N / (N - 1)).
    att2 += c.attitude_error_rms_arcsec.cwiseAbs2() * (c.frames > 1 ? c.frames / (c.frames - 1.0) : 1.0);
    r.residual_rms_um += fit.fit.residual_rms_um;
  }
  const double n = o.draws;
  r.draws = o.draws;
  r.principal_point_error_rms_um = (r.principal_point_error_rms_um / n).cwiseSqrt();
  r.principal_point_error_mean_um /= n;
  r.focal_length_error_rms_um = std::sqrt(r.focal_length_error_rms_um / n);
  r.focal_length_error_mean_um /= n;
  r.mapping_error_rms_um = std::sqrt(map2 / n);
  r.attitude_error_rms_arcsec = (att2 / n).cwiseSqrt();
  r.residual_rms_um /= n;
  return r;
}

}  // namespace starcal::plan
