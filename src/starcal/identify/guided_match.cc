#include "starcal/identify/guided_match.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "starcal/core/rotation.h"
#include "starcal/identify/attitude_solver.h"
#include "starcal/core/units.h"

namespace starcal::identify {

bool GuidedMatchOptions::IsValid(std::string* error) const {
  auto fail = [error](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(max_pointing_error_deg > 0 && max_pointing_error_deg < 30))
    return fail("max_pointing_error_deg must be in (0, 30)");
  if (!(max_focal_error >= 0 && max_focal_error < 0.5)) return fail("max_focal_error must be in [0, 0.5)");
  if (bright_detections < 3 || bright_candidates < 3) return fail("need at least 3 bright stars");
  if (!(final_tolerance_px > 0)) return fail("final_tolerance_px must be positive");
  if (!(ambiguity_ratio >= 1)) return fail("ambiguity_ratio must be >= 1");
  if (min_matches < 3) return fail("min_matches must be >= 3");
  return true;
}

double RefineAttitude(const std::vector<Eigen::Vector2d>& measured_px,
                      const std::vector<Eigen::Vector3d>& directions_icrs,
                      const camera::CameraModel& camera, bool fit_focal_length,
                      Eigen::Quaterniond* cam_from_icrs, double* focal_length_mm) {
  const size_t n = measured_px.size();
  AttitudeStars stars;  // unweighted, in tangent-plane mm about the principal point
  stars.position.resize(n);
  for (size_t i = 0; i < n; ++i) stars.position[i] = camera.TangentPlaneMm(measured_px[i]);
  stars.directions_icrs = directions_icrs;
  AttitudeSolverOptions options;
  options.fit_focal_length = fit_focal_length;
  options.max_iterations = 8;
  options.rotation_tolerance_rad = 1e-12;
  options.length_tolerance = 1e-9;  // mm
  const AttitudeSolution s =
      SolveAttitude(stars, *cam_from_icrs, Eigen::Vector2d::Zero(), *focal_length_mm, options);
  // A failed solve still holds the last finite iterate: matching goes on from it.
  *cam_from_icrs = s.cam_from_icrs;
  *focal_length_mm = s.focal_length;
  const double rms_mm = std::sqrt(s.sum_sq / std::max<size_t>(n, 1));  // per star, both axes
  return rms_mm * kUmPerMm / camera.sensor.pixel_pitch_um;
}

namespace {

struct Projected {
  Eigen::Vector2d px;
  size_t candidate;
};

// Pinhole-plus-distortion projection of every candidate with the given attitude and f.
std::vector<Projected> ProjectAll(const std::vector<CandidateStar>& candidates,
                                  const camera::CameraModel& camera, const Eigen::Quaterniond& q,
                                  double margin_px) {
  const Eigen::Matrix3d r = q.toRotationMatrix();
  std::vector<Projected> out;
  const double w = camera.sensor.width_px, h = camera.sensor.height_px;
  for (size_t i = 0; i < candidates.size(); ++i) {
    const Eigen::Vector3d v = r * candidates[i].direction_icrs;
    if (v.z() <= 0.1) continue;
    const auto px = camera.PixelFromDirection(v);
    if (!px) continue;
    if ((*px).x() < -margin_px || (*px).y() < -margin_px || (*px).x() > w - 1 + margin_px ||
        (*px).y() > h - 1 + margin_px)
      continue;
    out.push_back({*px, i});
  }
  return out;
}

struct Pairing {
  size_t detection;
  size_t candidate;
  double distance_px;
};

// Mutual nearest neighbours within tolerance, rejecting ambiguous ones.
std::vector<Pairing> MatchNearest(const std::vector<detect::Detection>& detections,
                                  const std::vector<Projected>& projected, double tolerance_px,
                                  double ambiguity_ratio) {
  std::vector<Pairing> out;
  const size_t nd = detections.size(), np = projected.size();
  std::vector<int> best_for_det(nd, -1), best_for_proj(np, -1);
  std::vector<double> d1(nd, 1e300), d2(nd, 1e300), p1(np, 1e300);
  // Spatial hash of detections with cell = tolerance.
  const double cell = std::max(tolerance_px * ambiguity_ratio, 1.0);
  std::unordered_map<unsigned long long, std::vector<size_t>> grid;
  // Cell (cx, cy) -> key: both indices as 32-bit two's complement, unsigned arithmetic (a left
  // shift of a negative signed value is undefined behaviour; cells left of or above the sensor
  // have negative indices).
  auto cell_key = [](long long cx, long long cy) {
    return (static_cast<unsigned long long>(static_cast<uint32_t>(cx)) << 32) | static_cast<uint32_t>(cy);
  };
  auto key = [cell, &cell_key](double x, double y) {
    return cell_key(static_cast<long long>(std::floor(x / cell)), static_cast<long long>(std::floor(y / cell)));
  };
  for (size_t i = 0; i < nd; ++i) grid[key(detections[i].x_px, detections[i].y_px)].push_back(i);
  for (size_t j = 0; j < np; ++j) {
    const double x = projected[j].px.x(), y = projected[j].px.y();
    const long long cx = static_cast<long long>(std::floor(x / cell));
    const long long cy = static_cast<long long>(std::floor(y / cell));
    for (long long gx = cx - 1; gx <= cx + 1; ++gx)
      for (long long gy = cy - 1; gy <= cy + 1; ++gy) {
        auto it = grid.find(cell_key(gx, gy));
        if (it == grid.end()) continue;
        for (size_t i : it->second) {
          const double d = std::hypot(detections[i].x_px - x, detections[i].y_px - y);
          if (d < d1[i]) {
            d2[i] = d1[i];
            d1[i] = d;
            best_for_det[i] = static_cast<int>(j);
          } else if (d < d2[i]) {
            d2[i] = d;
          }
          if (d < p1[j]) {
            p1[j] = d;
            best_for_proj[j] = static_cast<int>(i);
          }
        }
      }
  }
  // Second-nearest detection for each projected star, for ambiguity.
  for (size_t i = 0; i < nd; ++i) {
    const int j = best_for_det[i];
    if (j < 0 || d1[i] > tolerance_px) continue;
    if (best_for_proj[j] != static_cast<int>(i)) continue;
    if (d2[i] < ambiguity_ratio * std::max(d1[i], 0.5 * tolerance_px)) continue;
    out.push_back({i, projected[j].candidate, d1[i]});
  }
  (void)key;
  return out;
}

}  // namespace

IdentifiedFrame GuidedMatch(const std::vector<detect::Detection>& detections,
                            const std::vector<CandidateStar>& candidates,
                            const camera::CameraModel& camera_in,
                            const Eigen::Quaterniond& cam_from_icrs_hint,
                            const GuidedMatchOptions& options) {
  IdentifiedFrame result;
  result.stars_detected = static_cast<int>(detections.size());
  std::string why;
  if (!options.IsValid(&why)) {
    result.reason = "invalid options: " + why;
    return result;
  }
  if (detections.size() < static_cast<size_t>(options.min_matches)) {
    result.reason = fmt::format("only {} detections (need {})", detections.size(), options.min_matches);
    return result;
  }
  if (candidates.size() < static_cast<size_t>(options.min_matches)) {
    result.reason = fmt::format("only {} catalogue stars near the pointing", candidates.size());
    return result;
  }
  camera::CameraModel camera = camera_in;
  const double pitch_mm = camera.sensor.pixel_pitch_um * kMmPerUm;
  const double f_px = camera.focal_length_mm / pitch_mm;
  const double margin_px = std::tan(options.max_pointing_error_deg * kDegToRad) * f_px * 1.2;

  // (1) Coarse vote over focal scale and roll offset for the image translation.
  std::vector<size_t> det_order(detections.size());
  std::iota(det_order.begin(), det_order.end(), 0);
  std::sort(det_order.begin(), det_order.end(),
            [&](size_t a, size_t b) { return detections[a].flux > detections[b].flux; });
  det_order.resize(std::min<size_t>(det_order.size(), options.bright_detections));
  std::vector<Projected> proj = ProjectAll(candidates, camera, cam_from_icrs_hint, margin_px);
  std::sort(proj.begin(), proj.end(), [&](const Projected& a, const Projected& b) {
    return candidates[a.candidate].v_mag < candidates[b.candidate].v_mag;
  });
  const size_t nbright = std::min<size_t>(proj.size(), options.bright_candidates);
  const Eigen::Vector2d centre((camera.sensor.width_px - 1) / 2.0, (camera.sensor.height_px - 1) / 2.0);
  const double diag_px = std::hypot(camera.sensor.width_px, camera.sensor.height_px) / 2;
  // Bins sized to the smearing left by the scale and roll grids at the field edge.
  const double scale_step = 0.02, roll_step = 1.0 * kDegToRad;
  const int n_scale = static_cast<int>(std::ceil(options.max_focal_error / scale_step));
  const int n_roll = static_cast<int>(std::ceil(options.max_pointing_error_deg * kDegToRad / roll_step));
  const double bin = std::max(8.0, 0.6 * diag_px * std::max(scale_step, roll_step));
  // Dense vote grid over translations within the margin.
  const int half_cells = static_cast<int>(std::ceil((margin_px + 0.5 * diag_px * options.max_focal_error) / bin)) + 2;
  const int cells = 2 * half_cells + 1;
  std::vector<int> hist(static_cast<size_t>(cells) * cells);
  int best_votes = 0;
  double best_scale = 1, best_roll = 0;
  Eigen::Vector2d best_t(0, 0);
  for (int is = -n_scale; is <= n_scale; ++is) {
    const double s = 1.0 + is * scale_step;
    for (int ir = -n_roll; ir <= n_roll; ++ir) {
      const double rho = ir * roll_step;
      const Eigen::Rotation2Dd rot(rho);
      std::fill(hist.begin(), hist.end(), 0);
      for (size_t jb = 0; jb < nbright; ++jb) {
        const Eigen::Vector2d q = centre + s * (rot * (proj[jb].px - centre));
        for (size_t i : det_order) {
          const Eigen::Vector2d t = Eigen::Vector2d(detections[i].x_px, detections[i].y_px) - q;
          // Vote into the 2x2 block of cells nearest to t so a peak never splits over an edge.
          const double gx = t.x() / bin + half_cells, gy = t.y() / bin + half_cells;
          const int bx = static_cast<int>(std::floor(gx)), by = static_cast<int>(std::floor(gy));
          if (bx < 0 || by < 0 || bx + 1 >= cells || by + 1 >= cells) continue;
          for (int dx = 0; dx < 2; ++dx)
            for (int dy = 0; dy < 2; ++dy) {
              const int v = ++hist[static_cast<size_t>(by + dy) * cells + bx + dx];
              if (v > best_votes) {
                best_votes = v;
                best_scale = s;
                best_roll = rho;
                best_t = Eigen::Vector2d((bx + dx - half_cells) * bin, (by + dy - half_cells) * bin);
              }
            }
        }
      }
    }
  }
  if (best_votes < 5) {
    result.reason = fmt::format("no consistent star pattern near the pointing hint (best vote {})", best_votes);
    return result;
  }
  // Pairs agreeing with the coarse transform.
  std::vector<Eigen::Vector2d> mp;
  std::vector<Eigen::Vector3d> md;
  {
    const Eigen::Rotation2Dd rot(best_roll);
    for (size_t jb = 0; jb < nbright; ++jb) {
      const Eigen::Vector2d q = centre + best_scale * (rot * (proj[jb].px - centre)) + best_t;
      double bd = 1e300;
      size_t bi = 0;
      for (size_t i : det_order) {
        const double d = (Eigen::Vector2d(detections[i].x_px, detections[i].y_px) - q).norm();
        if (d < bd) bd = d, bi = i;
      }
      if (bd < 2.5 * bin) {
        mp.emplace_back(detections[bi].x_px, detections[bi].y_px);
        md.push_back(candidates[proj[jb].candidate].direction_icrs);
      }
    }
  }
  Eigen::Quaterniond q = cam_from_icrs_hint;
  double f = camera.focal_length_mm * best_scale;
  // Start: apply the coarse roll and translation as a rotation, then refine on the pairs. The
  // vote ran in pixel axes; a flipped readout mirrors x (sensor_geometry.h), which reverses the
  // sense of the pixel-plane roll: (t_u, t_v) = (c t_x, t_y) pitch and roll c * rho.
  {
    const double column_sign = camera.sensor.ColumnSign();
    const Eigen::Vector2d t_mm = Eigen::Vector2d(column_sign * best_t.x(), best_t.y()) * pitch_mm;
    const Eigen::Vector3d theta(-t_mm.y() / f, t_mm.x() / f, column_sign * best_roll);
    q = (QuaternionFromRotationVector(theta) * q).normalized();
  }
  camera.focal_length_mm = f;
  if (mp.size() >= 4) {
    RefineAttitude(mp, md, camera, options.fit_focal_length && mp.size() >= 6, &q, &f);
    camera.focal_length_mm = f;
  }
  // (2) Iterative matching with shrinking tolerance.
  std::vector<Pairing> pairs;
  double rms_px = 0;
  for (double tol : {std::max(20.0, bin), 15.0, 8.0, 5.0, options.final_tolerance_px,
                     options.final_tolerance_px}) {
    const double use_tol = std::min(tol, std::max(options.final_tolerance_px, 5 * rms_px + 0.5));
    const auto projected = ProjectAll(candidates, camera, q, 0.0);
    pairs = MatchNearest(detections, projected, tol > 20 ? tol : use_tol, options.ambiguity_ratio);
    if (pairs.size() < static_cast<size_t>(options.min_matches)) break;
    mp.clear();
    md.clear();
    for (const auto& p : pairs) {
      mp.emplace_back(detections[p.detection].x_px, detections[p.detection].y_px);
      md.push_back(candidates[p.candidate].direction_icrs);
    }
    rms_px = RefineAttitude(mp, md, camera, options.fit_focal_length, &q, &f);
    camera.focal_length_mm = f;
  }
  if (pairs.size() < static_cast<size_t>(options.min_matches)) {
    result.reason = fmt::format("only {} stars matched (need {})", pairs.size(), options.min_matches);
    return result;
  }
  result.ok = true;
  result.cam_from_icrs = q;
  result.focal_length_mm = f;
  result.residual_rms_px = rms_px;
  result.stars.reserve(pairs.size());  // exactly: a series keeps millions of these
  for (const auto& p : pairs) {
    StarObservation o;
    const auto& d = detections[p.detection];
    const auto& c = candidates[p.candidate];
    o.detection_index = static_cast<int>(p.detection);
    o.measured_px = Eigen::Vector2d(d.x_px, d.y_px);
    o.sigma_px = std::isfinite(d.sigma_px) ? d.sigma_px : 0.0;
    o.flux = d.flux;
    o.catalog_index = c.catalog_index;
    o.catalog_id = c.catalog_id;
    o.direction_icrs = c.direction_icrs;
    o.v_mag = c.v_mag;
    result.stars.push_back(o);
  }
  std::sort(result.stars.begin(), result.stars.end(),
            [](const StarObservation& a, const StarObservation& b) { return a.detection_index < b.detection_index; });
  return result;
}

}  // namespace starcal::identify
