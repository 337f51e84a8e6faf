#include "starcal/identify/lost_in_space.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "starcal/core/error.h"
#include "starcal/core/rotation.h"
#include "starcal/core/units.h"
#include "starcal/identify/lis_verify.h"
#include "starcal/identify/pattern_candidates.h"

namespace starcal::identify {
namespace {

constexpr int kMaxKeysPerPattern = 243;  // 3 bins in each of the 5 ratios

using Clock = std::chrono::steady_clock;
double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::string ScientificText(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1e", value);
  return text;
}

// Finite detections on (or within a pixel of) the sensor, brightest first.
std::vector<int> UsableDetections(const std::vector<detect::Detection>& detections,
                                  const LisCamera& camera) {
  std::vector<int> usable;
  for (int i = 0; i < static_cast<int>(detections.size()); ++i) {
    const detect::Detection& d = detections[i];
    if (!std::isfinite(d.x_px) || !std::isfinite(d.y_px) || !std::isfinite(d.flux)) continue;
    if (d.x_px < -1.0 || d.y_px < -1.0 || d.x_px > camera.width_px || d.y_px > camera.height_px)
      continue;
    usable.push_back(i);
  }
  std::stable_sort(usable.begin(), usable.end(),
                   [&](int a, int b) { return detections[a].flux > detections[b].flux; });
  return usable;
}

// All keys whose bins lie within ratio +- tolerance in every dimension.
bool KeysWithinTolerance(const PatternShape& shape, const std::array<double, kPatternRatios>& tol,
                         double bin_width, std::vector<uint64_t>* keys) {
  std::array<int, kPatternRatios> lo, hi;
  size_t count = 1;
  for (int k = 0; k < kPatternRatios; ++k) {
    lo[k] = std::max(0, RatioBin(shape.ratios[k] - tol[k], bin_width));
    hi[k] = RatioBin(std::min(1.0, shape.ratios[k] + tol[k]), bin_width);
    count *= static_cast<size_t>(hi[k] - lo[k] + 1);
  }
  if (count > kMaxKeysPerPattern) return false;
  keys->clear();
  std::array<int, kPatternRatios> bins = lo;
  while (true) {
    keys->push_back(PatternKeyFromBins(bins));
    int k = 0;
    while (k < kPatternRatios && ++bins[k] > hi[k]) bins[k] = lo[k], ++k;
    if (k == kPatternRatios) return true;
  }
}

}  // namespace

const char* LisStatusName(LisStatus status) {
  switch (status) {
    case LisStatus::kIdentified: return "identified";
    case LisStatus::kTooFewDetections: return "too_few_detections";
    case LisStatus::kNoMatch: return "no_match";
    case LisStatus::kTimeLimit: return "time_limit";
  }
  return "?";
}

bool LisCamera::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (width_px < 16 || height_px < 16) return fail("image must be at least 16 x 16 px");
  if (!(pixel_pitch_um > 0.0 && std::isfinite(pixel_pitch_um)))
    return fail("pixel_pitch_um must be positive");
  if (!(focal_length_mm > 0.0 && std::isfinite(focal_length_mm)))
    return fail("focal_length_mm must be positive");
  if (!(focal_tolerance >= 0.0 && focal_tolerance < 0.5))
    return fail("focal_tolerance must be in [0, 0.5)");
  return true;
}

void SetFocalRangeFromHorizontalFov(double min_fov_deg, double max_fov_deg, LisCamera* camera) {
  const double half_width_mm = 0.5 * camera->width_px * camera->pixel_pitch_um * kMmPerUm;
  const double f_long = half_width_mm / std::tan(0.5 * min_fov_deg * kDegToRad);
  const double f_short = half_width_mm / std::tan(0.5 * max_fov_deg * kDegToRad);
  camera->focal_length_mm = 0.5 * (f_long + f_short);
  camera->focal_tolerance = (f_long - f_short) / (f_long + f_short);
}

bool LisOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (max_pattern_detections < kPatternStars || max_pattern_detections > 64)
    return fail("max_pattern_detections must be in [4, 64]");
  if (!(centroid_sigma_px > 0.0)) return fail("centroid_sigma_px must be positive");
  if (!(ratio_tolerance >= 0.0 && ratio_tolerance < 0.1)) return fail("ratio_tolerance must be in [0, 0.1)");
  if (!(match_radius_fraction > 0.0 && match_radius_fraction < 0.05))
    return fail("match_radius_fraction must be in (0, 0.05)");
  if (!(min_match_radius_px > 0.0)) return fail("min_match_radius_px must be positive");
  if (verification_stars < 10) return fail("verification_stars must be >= 10");
  if (min_matches < kPatternStars + 1) return fail("min_matches must be >= 5");
  if (!(max_false_match_probability > 0.0 && max_false_match_probability < 0.01))
    return fail("max_false_match_probability must be in (0, 0.01)");
  if (!(time_limit_ms > 0.0)) return fail("time_limit_ms must be positive");
  return true;
}

LisResult IdentifyLostInSpace(const std::vector<detect::Detection>& detections,
                              const LisCamera& camera, const PatternDatabase& database,
                              const LisOptions& options) {
  const Clock::time_point start = Clock::now();
  std::string why;
  if (!camera.IsValid(&why)) throw OptionsError("lost-in-space camera: " + why);
  if (!options.IsValid(&why)) throw OptionsError("lost-in-space options: " + why);
  LisResult result;
  auto finish = [&](LisStatus status, std::string reason) {
    result.status = status;
    result.reason = std::move(reason);
    result.time_ms = MillisecondsSince(start);
    return result;
  };

  const std::vector<int> usable = UsableDetections(detections, camera);
  if (usable.size() < static_cast<size_t>(kPatternStars))
    return finish(LisStatus::kTooFewDetections,
                  std::to_string(usable.size()) + " usable detections, at least 4 needed");
  if (database.patterns().empty())
    return finish(LisStatus::kNoMatch, "pattern database holds no pattern (catalogue too sparse)");

  LisPinhole nominal;
  nominal.width_px = camera.width_px;
  nominal.height_px = camera.height_px;
  nominal.cx_px = 0.5 * (camera.width_px - 1);
  nominal.cy_px = 0.5 * (camera.height_px - 1);
  nominal.focal_px = camera.focal_length_mm / (camera.pixel_pitch_um * kMmPerUm);
  const double f_min_px = nominal.focal_px * (1.0 - camera.focal_tolerance);
  const double f_max_px = nominal.focal_px * (1.0 + camera.focal_tolerance);
  const double diagonal_px = std::hypot(camera.width_px, camera.height_px);
  const DetectionGrid grid(detections, usable, camera.width_px, camera.height_px,
                           std::max(options.min_match_radius_px,
                                    options.match_radius_fraction * diagonal_px) * 4.0);

  // Pattern stars: the star-like detections, brightest first (pattern_candidates.h).
  const std::vector<int> pattern = PatternCandidates(detections, usable, options.max_pattern_detections);
  if (pattern.size() < static_cast<size_t>(kPatternStars))
    return finish(LisStatus::kTooFewDetections,
                  std::to_string(pattern.size()) + " star-like detections, at least 4 needed");
  const int n = static_cast<int>(pattern.size());
  std::vector<Eigen::Vector3d> cam_nominal(n);
  for (int i = 0; i < n; ++i)
    cam_nominal[i] = nominal.CamVector(detections[pattern[i]].x_px, detections[pattern[i]].y_px);

  std::vector<Parity> parities;
  if (camera.parity != Parity::kFlipped) parities.push_back(Parity::kNormal);
  if (camera.parity != Parity::kNormal) parities.push_back(Parity::kFlipped);

  const double bin_width = database.options().ratio_bin_width;
  std::vector<uint64_t> keys;
  double best_rejected_probability = 1.0;
  // Image patterns in order of their faintest member: brightest combinations first.
  for (int l = kPatternStars - 1; l < n; ++l)
    for (int k = 2; k < l; ++k)
      for (int j = 1; j < k; ++j)
        for (int i = 0; i < j; ++i) {
          if (MillisecondsSince(start) > options.time_limit_ms)
            return finish(LisStatus::kTimeLimit,
                          "time limit of " + std::to_string(options.time_limit_ms) +
                              " ms reached after " + std::to_string(result.patterns_tried) +
                              " image patterns");
          const std::array<int, kPatternStars> members = {i, j, k, l};
          std::array<Eigen::Vector3d, kPatternStars> image_vectors;
          for (int m = 0; m < kPatternStars; ++m) image_vectors[m] = cam_nominal[members[m]];
          const PatternShape shape = ShapeOfPattern(image_vectors);
          const double largest_px = shape.edges_rad[kPatternEdges - 1] * nominal.focal_px;
          if (largest_px < 20.0 * options.centroid_sigma_px) continue;
          std::array<double, kPatternRatios> tol;
          for (int m = 0; m < kPatternRatios; ++m)
            tol[m] = options.ratio_tolerance +
                     3.0 * std::sqrt(2.0) * options.centroid_sigma_px * (1.0 + shape.ratios[m]) /
                         largest_px;
          if (!KeysWithinTolerance(shape, tol, bin_width, &keys)) continue;
          ++result.patterns_tried;
          for (uint64_t key : keys) {
            bool done = false;
            database.ForEachWithKey(key, [&](const Pattern& p) {
              for (int m = 0; m < kPatternRatios; ++m)
                if (std::abs(p.ratios[m] / 65535.0 - shape.ratios[m]) > tol[m]) return true;
              // Angles scale like 1/f: the focal length this pattern implies.
              const double f_implied_px =
                  nominal.focal_px * shape.edges_rad[kPatternEdges - 1] / p.max_edge_rad;
              if (f_implied_px < f_min_px * 0.98 || f_implied_px > f_max_px * 1.02) return true;
              std::array<Eigen::Vector3d, kPatternStars> sky;
              for (int m = 0; m < kPatternStars; ++m) sky[m] = database.stars()[p.stars[m]].icrs_unit;
              std::array<int, kPatternStars> order;
              BestCorrespondence(image_vectors, sky, &order);
              for (Parity parity : parities) {
                LisPinhole pinhole = nominal;
                pinhole.focal_px = f_implied_px;
                pinhole.mirror_x = parity == Parity::kFlipped ? -1.0 : 1.0;
                std::vector<PixelStarPair> pairs;
                for (int m = 0; m < kPatternStars; ++m)
                  pairs.push_back({pattern[members[m]], p.stars[order[m]]});
                const Eigen::Matrix3d attitude =
                    FitAttitudeAndFocal(detections, pairs, database, &pinhole);
                // A mirrored fit leaves large residuals: reject before the costly check.
                double worst_px = 0.0;
                for (const PixelStarPair& pair : pairs) {
                  double x, y;
                  if (!pinhole.Project(attitude * database.stars()[pair.star_index].icrs_unit, &x, &y)) {
                    worst_px = 1e9;
                    break;
                  }
                  worst_px = std::max(worst_px, std::hypot(x - detections[pair.detection_index].x_px,
                                                           y - detections[pair.detection_index].y_px));
                }
                if (worst_px > 4.0 * options.centroid_sigma_px + options.ratio_tolerance * largest_px)
                  continue;
                if (pinhole.focal_px < f_min_px || pinhole.focal_px > f_max_px) continue;
                ++result.hypotheses_tried;
                const Verification v = VerifyHypothesis(detections, usable, grid, database, options,
                                                        attitude, pinhole, result.hypotheses_tried);
                if (!v.matches.empty())
                  best_rejected_probability = std::min(best_rejected_probability, v.false_match_probability);
                if (!v.accepted) continue;
                if (v.focal_px < f_min_px || v.focal_px > f_max_px) continue;
                result.cam_from_icrs = Eigen::Quaterniond(v.cam_from_icrs).normalized();
                result.focal_length_mm = v.focal_px * camera.pixel_pitch_um * kMmPerUm;
                result.parity = parity;
                result.matches = v.matches;
                result.false_match_probability = v.false_match_probability;
                result.residual_rms_px = v.residual_rms_px;
                result.match_radius_px = v.match_radius_px;
                done = true;
                return false;
              }
              return true;
            });
            if (done) return finish(LisStatus::kIdentified, "");
          }
        }
  return finish(LisStatus::kNoMatch,
                "no pattern verified after " + std::to_string(result.patterns_tried) +
                    " image patterns and " + std::to_string(result.hypotheses_tried) +
                    " hypotheses (best false-match probability " +
                    ScientificText(best_rejected_probability) + ")");
}

}  // namespace starcal::identify
