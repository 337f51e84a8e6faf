#include "starcal/plan/plan.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <memory>
#include <set>

#include <fmt/format.h>

#include "starcal/calibrate/joint_calibration.h"
#include "starcal/camera/gauge.h"
#include "starcal/camera/mapping_error.h"
#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/sim/simulator.h"

namespace starcal::plan {

bool PlanOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (stars_per_frame < 6 || stars_per_frame > 100000) return fail("stars per frame must be in [6, 100000]");
  if (!(centroid_sigma_um > 0 && centroid_sigma_um < 1000)) return fail("centroid sigma must be in (0, 1000) um");
  if (distortion_degree < 0 || distortion_degree > camera::PolynomialDistortion::kMaxDegree)
    return fail(fmt::format("distortion degree must be in [0, {}]", camera::PolynomialDistortion::kMaxDegree));
  if (!(target_fill > 0 && target_fill <= 1)) return fail("target K_f must be in (0, 1]");
  if (min_points < 0) return fail("minimum points must be >= 0");
  for (int n : table_frame_counts)
    if (n < 1) return fail("table frame counts must be >= 1");
  return grid.IsValid(error);
}

camera::CameraModel NominalCamera(const series::Manifest& m) {
  if (!m.camera.focal_length_mm)
    throw InputError(m.path, "camera.focal_length_mm: a plan needs the nominal focal length");
  const camera::SensorGeometry sensor{m.camera.width_px, m.camera.height_px, m.camera.pixel_pitch_um};
  return camera::CameraModel::Pinhole(sensor, *m.camera.focal_length_mm, Eigen::Vector2d::Zero());
}

std::vector<calibrate::CalibrationFrame> PredictFrames(const series::Manifest& m, const catalog::Catalog& cat,
                                                       const PlanOptions& options) {
  const camera::CameraModel nominal = NominalCamera(m);
  const double sigma_px = options.centroid_sigma_um / nominal.sensor.pixel_pitch_um;
  std::vector<calibrate::CalibrationFrame> out;
  out.reserve(m.frames.size());
  for (size_t i = 0; i < m.frames.size(); ++i) {
    const series::FrameSpec& spec = m.frames[i];
    if (!spec.pointing_hint) throw InputError(m.path, fmt::format("frames[{}].pointing_hint: missing", i));
    calibrate::CalibrationFrame fr;
    fr.frame_id = spec.id;
    fr.series = spec.series;
    fr.exposure_ms = spec.exposure_ms;
    fr.temperatures_c = spec.temperatures_c;
    fr.cam_from_icrs = CamFromIcrsFromPointing(*spec.pointing_hint);
    const astrometry::ApparentPlaces places(spec.time, m.site, m.site ? std::nullopt : spec.velocity_km_s,
                                            options.physics);
    for (const sim::StarOnSensor& on :
         sim::StarsOnSensor(cat, places, nominal, fr.cam_from_icrs, options.stars_per_frame)) {
      const catalog::CatalogStar& star = cat.star(on.catalog_index);
      identify::StarObservation o;
      o.detection_index = static_cast<int>(fr.stars.size());
      o.measured_px = on.px;
      o.sigma_px = sigma_px;
      o.catalog_index = on.catalog_index;
      o.catalog_id = star.id;
      o.direction_icrs = on.direction_icrs;
      o.v_mag = star.v_mag;
      o.b_v = star.b_v;
      o.spectral_class = star.spectral_class;
      fr.stars.push_back(o);
    }
    out.push_back(std::move(fr));
  }
  return out;
}

namespace {

// Camera of a parameter vector [u0_mm, v0_mm, f_mm, c_1..c_K] (CalibrationResult::parameters).
camera::CameraModel CameraOfParameters(const camera::SensorGeometry& sensor, const camera::GaugeFixedPolynomial* gauge,
                                       int degree, const Eigen::VectorXd& p) {
  const Eigen::Vector2d pp(p[0], p[1]);
  if (!gauge) return camera::CameraModel::Pinhole(sensor, p[2], pp);
  return camera::CameraModel::Polynomial(sensor, p[2], pp, degree, gauge->FullFromFree(p.tail(p.size() - 3)));
}

Eigen::Matrix3d Cross(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

}  // namespace

std::pair<double, double> ExpectedMappingErrorUm(const camera::SensorGeometry& sensor, int degree,
                                                 const Eigen::VectorXd& parameters,
                                                 const Eigen::MatrixXd& covariance) {
  const int np = static_cast<int>(parameters.size());
  std::unique_ptr<camera::GaugeFixedPolynomial> gauge;
  if (degree > 0) gauge = std::make_unique<camera::GaugeFixedPolynomial>(degree, sensor);
  if (np != 3 + (gauge ? gauge->num_free() : 0) || covariance.rows() != np || covariance.cols() != np)
    throw OptionsError(fmt::format("mapping error: {} parameters and a {} x {} covariance do not fit degree {}", np,
                                   covariance.rows(), covariance.cols(), degree));
  const camera::MappingErrorOptions grid_options;
  const std::vector<Eigen::Vector2d> grid = camera::PixelGridPx(sensor, grid_options.grid_cols, grid_options.grid_rows);
  const int n = static_cast<int>(grid.size());
  const camera::CameraModel centre = CameraOfParameters(sensor, gauge.get(), degree, parameters);
  // J (3n x np): d direction / d parameter by central differences (steps 0.1 um, 0.1 um of c).
  Eigen::MatrixXd jac(3 * n, np);
  Eigen::MatrixXd rot(3 * n, 3);
  for (int i = 0; i < n; ++i) rot.block<3, 3>(3 * i, 0) = Cross(centre.DirectionFromPixel(grid[i]));
  for (int k = 0; k < np; ++k) {
    const double step = k < 3 ? 1e-4 : 0.1;
    Eigen::VectorXd plus = parameters, minus = parameters;
    plus[k] += step;
    minus[k] -= step;
    const camera::CameraModel cp = CameraOfParameters(sensor, gauge.get(), degree, plus);
    const camera::CameraModel cm = CameraOfParameters(sensor, gauge.get(), degree, minus);
    for (int i = 0; i < n; ++i)
      jac.block<3, 1>(3 * i, k) = (cp.DirectionFromPixel(grid[i]) - cm.DirectionFromPixel(grid[i])) / (2 * step);
  }
  // The best common rotation (d -> d + w x d) taken out: L = (I - A (A^T A)^-1 A^T) J.
  const Eigen::MatrixXd l = jac - rot * (rot.transpose() * rot).ldlt().solve(rot.transpose() * jac);
  const Eigen::MatrixXd lc = l * covariance;
  const double um_per_rad = centre.focal_length_mm * 1e3;
  double sum = 0, worst = 0;
  for (int i = 0; i < n; ++i) {
    double e2 = 0;
    for (int r = 3 * i; r < 3 * i + 3; ++r) e2 += lc.row(r).dot(l.row(r));
    e2 = std::max(e2, 0.0);
    sum += e2;
    worst = std::max(worst, e2);
  }
  return {std::sqrt(sum / n) * um_per_rad, std::sqrt(worst) * um_per_rad};
}

PredictedAccuracy PredictAccuracy(const std::vector<calibrate::CalibrationFrame>& frames, int frame_count,
                                  const camera::CameraModel& nominal, const PlanOptions& options,
                                  calibrate::CalibrationResult* fit) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("plan: " + why);
  frame_count = std::clamp(frame_count, 0, static_cast<int>(frames.size()));
  const std::vector<calibrate::CalibrationFrame> used(frames.begin(), frames.begin() + frame_count);
  PredictedAccuracy a;
  a.frames = frame_count;
  std::vector<int> cells;
  for (const auto& f : used) {
    a.stars += static_cast<int>(f.stars.size());
    for (const auto& s : f.stars) cells.push_back(analysis::CellOfPixel(nominal.sensor, options.grid, s.measured_px));
  }
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  if (!cells.empty() && cells.front() < 0) cells.erase(cells.begin());
  a.field_fill = analysis::FieldFill(cells, options.grid);
  // The estimator of `starcal calibrate --method joint` on exact centroids: no robust loss and
  // no rejection (nothing is an outlier), every star with the planned sigma.
  calibrate::JointOptions jo;
  jo.distortion_degree = options.distortion_degree;
  jo.loss = "none";
  jo.outlier_rounds = 0;
  jo.max_iterations = 1;  // started at the truth: nothing to solve, the covariance is evaluated there
  // No continuation: its steps start with an outlier rejection, which on exact centroids would
  // judge residuals of ~1e-12 sigma by their rounding noise and drop stars at random.
  jo.degree_continuation = false;
  calibrate::CalibrationResult r = calibrate::CalibrateJoint(used, nominal.sensor, nominal.focal_length_mm, jo);
  const auto& s0 = r.series.front();
  a.principal_point_sigma_um = Eigen::Vector2d(s0.sigma_u_mm, s0.sigma_v_mm) * 1e3;
  a.focal_length_sigma_um = s0.sigma_f_mm * 1e3;
  a.residual_rms_um = r.fit.expected_rms_um;
  Eigen::Vector3d marginal = Eigen::Vector3d::Zero(), fixed = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& fs : r.frames) {
    if (!fs.used) continue;
    marginal += fs.attitude_sigma_marginal_rad.cwiseAbs2();
    fixed += fs.attitude_sigma_rad.cwiseAbs2();
    ++n;
  }
  if (n) {
    a.attitude_sigma_arcsec = (fixed / n).cwiseSqrt() * kRadToArcsec;
    a.attitude_sigma_marginal_arcsec = (marginal / n).cwiseSqrt() * kRadToArcsec;
  }
  const auto [rms, max] = ExpectedMappingErrorUm(nominal.sensor, options.distortion_degree, r.parameters, r.covariance);
  a.mapping_error_rms_um = rms;
  a.mapping_error_max_um = max;
  // Determined: a positive definite covariance with finite sigmas (an ill-posed series, e.g.
  // one frame for a degree-5 distortion, gives none).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(r.covariance);
  a.determined = r.covariance.allFinite() && eig.eigenvalues().minCoeff() > 0 && std::isfinite(rms) &&
                 a.attitude_sigma_arcsec.allFinite();
  if (fit) *fit = std::move(r);
  return a;
}

namespace {

std::vector<int> TableCounts(int total, const std::vector<int>& requested) {
  std::set<int> counts;
  if (requested.empty()) {
    // Up to 100 frames (each row is one more joint fit; beyond, sigmas fall as 1/sqrt(frames)).
    for (int base = 1; base <= 10; base *= 10)
      for (int m : {1, 2, 3, 5})
        if (base * m < total) counts.insert(base * m);
    if (100 < total) counts.insert(100);
  } else {
    for (int c : requested) counts.insert(std::min(c, total));
  }
  counts.insert(total);
  return {counts.begin(), counts.end()};
}

}  // namespace

FieldFillInOrder CumulativeFieldFill(const std::vector<calibrate::CalibrationFrame>& frames,
                                     const camera::SensorGeometry& sensor, const PlanOptions& options) {
  const analysis::FillGrid& grid = options.grid;
  FieldFillInOrder out;
  std::vector<bool> covered(grid.cols * grid.rows, false);
  int covered_cells = 0, points = 0;
  for (size_t i = 0; i < frames.size(); ++i) {
    std::vector<Eigen::Vector2d> px;
    for (const auto& s : frames[i].stars) px.push_back(s.measured_px);
    out.frame_cells.push_back(analysis::CellsOfPoints(sensor, grid, px));
    out.frame_points.push_back(static_cast<int>(px.size()));
    for (int c : out.frame_cells.back())
      if (!covered[c]) {
        covered[c] = true;
        ++covered_cells;
      }
    points += static_cast<int>(px.size());
    out.cumulative_field_fill.push_back(double(covered_cells) / (grid.cols * grid.rows));
    if (out.frames_needed < 0 && out.cumulative_field_fill.back() >= options.target_fill - 1e-12 &&
        points >= options.min_points)
      out.frames_needed = static_cast<int>(i) + 1;
  }
  return out;
}

Plan MakePlan(const series::Manifest& manifest, const catalog::Catalog& catalog, const PlanOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw OptionsError("plan: " + why);
  const camera::CameraModel nominal = NominalCamera(manifest);
  const std::vector<calibrate::CalibrationFrame> frames = PredictFrames(manifest, catalog, options);
  Plan plan;
  calibrate::CalibrationResult fit;
  plan.predicted = PredictAccuracy(frames, static_cast<int>(frames.size()), nominal, options, &fit);
  // Per frame: K_f, cumulative K_f, attitude sigmas; the points per cell.
  const analysis::FillGrid& grid = options.grid;
  plan.points_per_cell.assign(grid.cols * grid.rows, 0);
  const FieldFillInOrder fill = CumulativeFieldFill(frames, nominal.sensor, options);
  plan.frames_needed.in_order = fill.frames_needed;
  for (size_t i = 0; i < frames.size(); ++i) {
    PlannedFrameOutcome o;
    o.id = frames[i].frame_id;
    o.series = frames[i].series;
    o.stars = static_cast<int>(frames[i].stars.size());
    for (const auto& s : frames[i].stars) {
      const int c = analysis::CellOfPixel(nominal.sensor, grid, s.measured_px);
      if (c >= 0) ++plan.points_per_cell[c];
    }
    o.field_fill = analysis::FieldFill(fill.frame_cells[i], grid);
    o.cumulative_field_fill = fill.cumulative_field_fill[i];
    const calibrate::FrameSolution& fs = fit.frames[i];
    if (fs.used) {
      o.attitude_sigma_arcsec = fs.attitude_sigma_rad * kRadToArcsec;
      o.attitude_sigma_marginal_arcsec = fs.attitude_sigma_marginal_rad * kRadToArcsec;
    }
    plan.frames.push_back(o);
  }
  analysis::SelectionOptions so;
  so.target_fill = options.target_fill;
  so.min_points = options.min_points;
  so.search_node_limit = 200000;  // bounds the exact search on long plans (~0.1 s); greedy otherwise
  plan.frames_needed.selection = analysis::SelectFrames(fill.frame_cells, fill.frame_points, grid, so);
  for (int count : TableCounts(static_cast<int>(frames.size()), options.table_frame_counts)) {
    if (count == static_cast<int>(frames.size())) {
      plan.by_frames.push_back(plan.predicted);
      continue;
    }
    try {
      plan.by_frames.push_back(PredictAccuracy(frames, count, nominal, options));
    } catch (const SolveError&) {  // too few stars in the first frames: not determined
      PredictedAccuracy a;
      a.frames = count;
      plan.by_frames.push_back(a);
    }
  }
  return plan;
}

}  // namespace starcal::plan
