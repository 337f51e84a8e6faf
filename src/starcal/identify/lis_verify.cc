#include "starcal/identify/lis_verify.h"

#include <algorithm>
#include <cmath>

#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/identify/attitude_solver.h"

namespace starcal::identify {

Eigen::Vector3d LisPinhole::CamVector(double x_px, double y_px) const {
  return Eigen::Vector3d(mirror_x * (x_px - cx_px), y_px - cy_px, focal_px).normalized();
}

bool LisPinhole::Project(const Eigen::Vector3d& v_cam, double* x_px, double* y_px) const {
  if (v_cam.z() <= 1e-9) return false;
  *x_px = cx_px + mirror_x * focal_px * v_cam.x() / v_cam.z();
  *y_px = cy_px + focal_px * v_cam.y() / v_cam.z();
  return true;
}

Eigen::Matrix3d FitAttitudeAndFocal(const std::vector<detect::Detection>& detections,
                                    const std::vector<PixelStarPair>& pairs,
                                    const PatternDatabase& db, LisPinhole* pinhole) {
  const size_t n = pairs.size();
  std::vector<Eigen::Vector3d> cam(n);
  AttitudeStars stars;  // unweighted, tangent plane in px about the sensor centre
  stars.position.resize(n);
  stars.directions_icrs.resize(n);
  for (size_t i = 0; i < n; ++i) {
    stars.directions_icrs[i] = db.stars()[pairs[i].star_index].icrs_unit;
    const detect::Detection& d = detections[pairs[i].detection_index];
    cam[i] = pinhole->CamVector(d.x_px, d.y_px);
    // The pinhole's mirror undone: |p - f (X, Y)| is then the pixel residual's length.
    stars.position[i] = Eigen::Vector2d(pinhole->mirror_x * (d.x_px - pinhole->cx_px), d.y_px - pinhole->cy_px);
  }
  // Start: best rotation at the current f; then attitude and f jointly (they are correlated when
  // stars cluster).
  const Eigen::Quaterniond start(BestRotation(stars.directions_icrs, cam));
  AttitudeSolverOptions options;
  options.fit_focal_length = true;
  options.max_iterations = 6;
  options.rotation_tolerance_rad = 1e-10;
  options.length_tolerance = 1e-10 * pinhole->focal_px;  // px
  const AttitudeSolution s =
      SolveAttitude(stars, start, Eigen::Vector2d::Zero(), pinhole->focal_px, options);
  if (s.focal_length > 0.0 && std::isfinite(s.focal_length)) pinhole->focal_px = s.focal_length;
  return s.cam_from_icrs.toRotationMatrix();
}

double BinomialUpperTail(int trials, int successes, double p) {
  if (successes <= 0) return 1.0;
  if (successes > trials) return 0.0;
  if (p <= 0.0) return 0.0;
  if (p >= 1.0) return 1.0;
  const double log_p = std::log(p), log_q = std::log1p(-p);
  double sum = 0.0;
  for (int i = successes; i <= trials; ++i) {
    const double log_term = std::lgamma(trials + 1.0) - std::lgamma(i + 1.0) -
                            std::lgamma(trials - i + 1.0) + i * log_p + (trials - i) * log_q;
    const double term = std::exp(log_term);
    sum += term;
    if (i > trials * p && term < sum * 1e-16) break;
  }
  return std::min(1.0, sum);
}

DetectionGrid::DetectionGrid(const std::vector<detect::Detection>& detections,
                             const std::vector<int>& usable, int width_px, int height_px,
                             double cell_px)
    : detections_(detections), cell_px_(std::max(1.0, cell_px)) {
  cols_ = std::max(1, static_cast<int>(std::ceil(width_px / cell_px_)));
  rows_ = std::max(1, static_cast<int>(std::ceil(height_px / cell_px_)));
  cells_.resize(static_cast<size_t>(cols_) * rows_);
  for (int i : usable) {
    const int cx = std::clamp(static_cast<int>(detections[i].x_px / cell_px_), 0, cols_ - 1);
    const int cy = std::clamp(static_cast<int>(detections[i].y_px / cell_px_), 0, rows_ - 1);
    cells_[static_cast<size_t>(cy) * cols_ + cx].push_back(i);
  }
}

void DetectionGrid::Near(double x_px, double y_px, double radius_px, std::vector<int>* out) const {
  out->clear();
  const int x0 = std::clamp(static_cast<int>((x_px - radius_px) / cell_px_), 0, cols_ - 1);
  const int x1 = std::clamp(static_cast<int>((x_px + radius_px) / cell_px_), 0, cols_ - 1);
  const int y0 = std::clamp(static_cast<int>((y_px - radius_px) / cell_px_), 0, rows_ - 1);
  const int y1 = std::clamp(static_cast<int>((y_px + radius_px) / cell_px_), 0, rows_ - 1);
  const double r2 = radius_px * radius_px;
  for (int cy = y0; cy <= y1; ++cy)
    for (int cx = x0; cx <= x1; ++cx)
      for (int i : cells_[static_cast<size_t>(cy) * cols_ + cx]) {
        const double dx = detections_[i].x_px - x_px, dy = detections_[i].y_px - y_px;
        if (dx * dx + dy * dy <= r2) out->push_back(i);
      }
}

namespace {

struct Predicted {
  uint32_t star_index;
  double x_px, y_px;
};

// Brightest `limit` catalogue stars that fall on the sensor.
std::vector<Predicted> PredictStars(const PatternDatabase& db, const Eigen::Matrix3d& cam_from_icrs,
                                    const LisPinhole& pinhole, int limit) {
  const double half_diagonal_px = 0.5 * std::hypot(pinhole.width_px, pinhole.height_px);
  const double radius_rad = std::atan(half_diagonal_px / pinhole.focal_px) * 1.02;
  const Eigen::Vector3d boresight_icrs = cam_from_icrs.transpose() * Eigen::Vector3d::UnitZ();
  const std::vector<uint32_t> in_cone =
      db.sky_index().QueryCone(boresight_icrs, radius_rad);  // brightest first
  std::vector<Predicted> out;
  for (uint32_t s : in_cone) {
    double x, y;
    if (!pinhole.Project(cam_from_icrs * db.stars()[s].icrs_unit, &x, &y)) continue;
    if (x < -0.5 || y < -0.5 || x > pinhole.width_px - 0.5 || y > pinhole.height_px - 0.5) continue;
    out.push_back({s, x, y});
    if (static_cast<int>(out.size()) == limit) break;
  }
  return out;
}

struct Candidate {
  double distance_px;
  int predicted;
  int detection;
};

// One-to-one matching of predicted stars and detections within radius_px, closest first.
std::vector<std::pair<int, int>> MatchPredicted(const std::vector<detect::Detection>& detections,
                                                const DetectionGrid& grid,
                                                const std::vector<Predicted>& predicted,
                                                double radius_px) {
  std::vector<Candidate> candidates;
  std::vector<int> near;
  for (int p = 0; p < static_cast<int>(predicted.size()); ++p) {
    grid.Near(predicted[p].x_px, predicted[p].y_px, radius_px, &near);
    for (int d : near)
      candidates.push_back({std::hypot(detections[d].x_px - predicted[p].x_px,
                                       detections[d].y_px - predicted[p].y_px), p, d});
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.distance_px < b.distance_px; });
  std::vector<char> p_used(predicted.size(), 0);
  std::vector<std::pair<int, int>> pairs;
  std::vector<int> d_used;
  for (const Candidate& c : candidates) {
    if (p_used[c.predicted] || std::find(d_used.begin(), d_used.end(), c.detection) != d_used.end())
      continue;
    p_used[c.predicted] = 1;
    d_used.push_back(c.detection);
    pairs.emplace_back(c.predicted, c.detection);
  }
  return pairs;
}

}  // namespace

Verification VerifyHypothesis(const std::vector<detect::Detection>& detections,
                              const std::vector<int>& usable, const DetectionGrid& grid,
                              const PatternDatabase& db, const LisOptions& options,
                              const Eigen::Matrix3d& cam_from_icrs, LisPinhole pinhole,
                              int hypotheses_tried) {
  Verification v;
  const double diagonal_px = std::hypot(pinhole.width_px, pinhole.height_px);
  const double final_radius =
      std::max(options.min_match_radius_px, options.match_radius_fraction * diagonal_px);
  const double radii[3] = {4.0 * final_radius, 2.0 * final_radius, final_radius};
  Eigen::Matrix3d attitude = cam_from_icrs;
  std::vector<Predicted> predicted;
  std::vector<std::pair<int, int>> pairs;
  for (double radius : radii) {
    predicted = PredictStars(db, attitude, pinhole, options.verification_stars);
    pairs = MatchPredicted(detections, grid, predicted, radius);
    if (static_cast<int>(pairs.size()) < std::max(4, options.min_matches)) return v;
    std::vector<PixelStarPair> fit_pairs;
    for (const auto& [p, d] : pairs) fit_pairs.push_back({d, predicted[p].star_index});
    attitude = FitAttitudeAndFocal(detections, fit_pairs, db, &pinhole);
  }
  predicted = PredictStars(db, attitude, pinhole, options.verification_stars);
  pairs = MatchPredicted(detections, grid, predicted, final_radius);
  const int n = static_cast<int>(pairs.size());
  if (n < options.min_matches) return v;
  // Null hypothesis: the detections fall at random; the 4 pattern stars match by construction.
  const double area_px = static_cast<double>(pinhole.width_px) * pinhole.height_px;
  const double p_hit =
      std::min(1.0, predicted.size() * kPi * final_radius * final_radius / area_px);
  const int trials = std::max(0, static_cast<int>(usable.size()) - kPatternStars);
  const double p_false = BinomialUpperTail(trials, n - kPatternStars, p_hit) *
                         std::max(1, hypotheses_tried);
  v.false_match_probability = std::min(1.0, p_false);
  v.cam_from_icrs = attitude;
  v.focal_px = pinhole.focal_px;
  v.match_radius_px = final_radius;
  double sum2 = 0.0;
  for (const auto& [p, d] : pairs) {
    LisMatch m;
    m.detection_index = d;
    m.star_index = predicted[p].star_index;
    m.catalog_index = db.stars()[m.star_index].catalog_index;
    m.catalog_id = db.stars()[m.star_index].catalog_id;
    m.residual_px = std::hypot(detections[d].x_px - predicted[p].x_px,
                               detections[d].y_px - predicted[p].y_px);
    sum2 += m.residual_px * m.residual_px;
    v.matches.push_back(m);
  }
  std::sort(v.matches.begin(), v.matches.end(),
            [](const LisMatch& a, const LisMatch& b) { return a.detection_index < b.detection_index; });
  v.residual_rms_px = std::sqrt(sum2 / n);
  v.accepted = v.false_match_probability <= options.max_false_match_probability;
  return v;
}

}  // namespace starcal::identify
