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

// One trial scale: image patterns computed at focal_px and looked up in `database`, accepting
// the catalogue patterns whose implied focal length lies in [f_lo_px, f_hi_px].
struct TrialScale {
  const PatternDatabase* database = nullptr;
  double focal_px = 0.0;
  double f_lo_px = 0.0, f_hi_px = 0.0;
  double ratio_slack = 0.0;               // edge-ratio error of computing at focal_px
  std::vector<Eigen::Vector3d> cam;       // pattern detections as unit vectors at focal_px
};

// Edge-ratio error (gnomonic) of computing a pattern at f * exp(+-log_half_width) instead of
// f, for a pattern reaching tan(angle) = x off axis: d ln(ratio) / d ln f = 1 - x / (atan(x)
// (1 + x^2)) ~ (2/3) x^2.
double ScaleRatioError(double x, double log_half_width) {
  return (1.0 - x / (std::atan(x) * (1.0 + x * x))) * log_half_width;
}

// The trial scales covering [f_min_px, f_max_px] over the databases (ascending pattern field):
// database k serves the focal lengths at which the short side spans between its pattern field
// and that of database k+1. Each scale is as wide as max_ratio_error allows (at most +-20 %).
// One database and a nominal whose +-range is within the error: one scale at the nominal.
std::vector<TrialScale> TrialScales(const LisCamera& camera,
                                    const std::vector<const PatternDatabase*>& databases,
                                    double f_min_px, double f_max_px, double max_ratio_error) {
  const double half_short_px = 0.5 * std::min(camera.width_px, camera.height_px);
  const double half_diag_px = 0.5 * std::hypot(camera.width_px, camera.height_px);
  std::vector<TrialScale> scales;
  const bool nominal_given = camera.focal_max_mm <= 0.0;
  if (databases.size() == 1 && nominal_given) {
    const double f_nominal_px = 0.5 * (f_min_px + f_max_px);
    const double x = half_diag_px / f_min_px;
    if (ScaleRatioError(x, std::log(f_max_px / f_nominal_px)) <= max_ratio_error) {
      TrialScale t;
      t.database = databases[0];
      t.focal_px = f_nominal_px;
      t.f_lo_px = f_min_px;
      t.f_hi_px = f_max_px;
      scales.push_back(t);
      return scales;
    }
  }
  auto fits_px = [&](const PatternDatabase* db) {
    return half_short_px / std::tan(0.5 * db->options().pattern_fov_deg * kDegToRad);
  };
  const int n = static_cast<int>(databases.size());
  for (int k = 0; k < n; ++k) {
    const double serve_hi = k == 0 ? f_max_px : std::min(f_max_px, fits_px(databases[k]));
    const double serve_lo = k == n - 1 ? f_min_px : std::max(f_min_px, fits_px(databases[k + 1]));
    for (double hi = serve_hi; hi > serve_lo * (1.0 + 1e-9);) {
      double half = 0.2;
      for (int it = 0; it < 3; ++it) {  // the error grows at the short end: iterate the width
        const double x = half_diag_px / (hi * std::exp(-2.0 * half));
        const double per_unit = ScaleRatioError(x, 1.0);
        half = std::clamp(max_ratio_error / std::max(per_unit, 1e-12), 0.002, 0.2);
      }
      const double lo = std::max(serve_lo, hi * std::exp(-2.0 * half));
      TrialScale t;
      t.database = databases[k];
      t.focal_px = std::sqrt(lo * hi);
      t.f_lo_px = lo;
      t.f_hi_px = hi;
      t.ratio_slack = ScaleRatioError(half_diag_px / lo, std::log(hi / t.focal_px));
      scales.push_back(t);
      hi = lo;
    }
  }
  return scales;
}

}  // namespace

const char* LisStatusName(LisStatus status) {
  switch (status) {
    case LisStatus::kIdentified: return "identified";
    case LisStatus::kTooFewDetections: return "too_few_detections";
    case LisStatus::kNoMatch: return "no_match";
    case LisStatus::kBudgetExhausted: return "budget_exhausted";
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
  if (focal_max_mm > 0.0 || focal_min_mm != 0.0) {
    if (!(focal_min_mm > 0.0 && focal_max_mm > focal_min_mm && std::isfinite(focal_max_mm)))
      return fail("focal range must satisfy 0 < focal_min_mm < focal_max_mm");
    return true;
  }
  if (!(focal_length_mm > 0.0 && std::isfinite(focal_length_mm)))
    return fail("focal_length_mm must be positive");
  if (!(focal_tolerance >= 0.0 && focal_tolerance < 0.5))
    return fail("focal_tolerance must be in [0, 0.5)");
  return true;
}

double LisCamera::MinFocalMm() const {
  return focal_max_mm > 0.0 ? focal_min_mm : focal_length_mm * (1.0 - focal_tolerance);
}
double LisCamera::MaxFocalMm() const {
  return focal_max_mm > 0.0 ? focal_max_mm : focal_length_mm * (1.0 + focal_tolerance);
}

void SetFocalRangeFromHorizontalFov(double min_fov_deg, double max_fov_deg, LisCamera* camera) {
  const double half_width_mm = 0.5 * camera->width_px * camera->pixel_pitch_um * kMmPerUm;
  const double f_long = half_width_mm / std::tan(0.5 * min_fov_deg * kDegToRad);
  const double f_short = half_width_mm / std::tan(0.5 * max_fov_deg * kDegToRad);
  camera->focal_min_mm = f_short;
  camera->focal_max_mm = f_long;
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
  if (!(max_residual_fraction > 0.0 && max_residual_fraction <= 1.0))
    return fail("max_residual_fraction must be in (0, 1]");
  if (max_lookups < 1) return fail("max_lookups must be >= 1");
  if (max_hypotheses < 1) return fail("max_hypotheses must be >= 1");
  if (!(scale_step_ratio_error > 0.0 && scale_step_ratio_error < 0.05))
    return fail("scale_step_ratio_error must be in (0, 0.05)");
  return true;
}

LisResult IdentifyLostInSpace(const std::vector<detect::Detection>& detections,
                              const LisCamera& camera, const PatternDatabase& database,
                              const LisOptions& options) {
  return IdentifyLostInSpace(detections, camera, std::vector<const PatternDatabase*>{&database}, options);
}

LisResult IdentifyLostInSpace(const std::vector<detect::Detection>& detections,
                              const LisCamera& camera,
                              const std::vector<const PatternDatabase*>& databases,
                              const LisOptions& options) {
  const Clock::time_point start = Clock::now();
  std::string why;
  if (!camera.IsValid(&why)) throw OptionsError("lost-in-space camera: " + why);
  if (!options.IsValid(&why)) throw OptionsError("lost-in-space options: " + why);
  if (databases.empty()) throw OptionsError("lost-in-space: no pattern database given");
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
  bool any_pattern = false;
  for (const PatternDatabase* db : databases) any_pattern = any_pattern || !db->patterns().empty();
  if (!any_pattern)
    return finish(LisStatus::kNoMatch, "pattern database holds no pattern (catalogue too sparse)");

  const double pitch_mm = camera.pixel_pitch_um * kMmPerUm;
  const double f_min_px = camera.MinFocalMm() / pitch_mm;
  const double f_max_px = camera.MaxFocalMm() / pitch_mm;
  LisPinhole nominal;
  nominal.width_px = camera.width_px;
  nominal.height_px = camera.height_px;
  nominal.cx_px = 0.5 * (camera.width_px - 1);
  nominal.cy_px = 0.5 * (camera.height_px - 1);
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
  std::vector<TrialScale> scales =
      TrialScales(camera, databases, f_min_px, f_max_px, options.scale_step_ratio_error);
  result.trial_scales = static_cast<int>(scales.size());
  for (TrialScale& t : scales) {
    LisPinhole at = nominal;
    at.focal_px = t.focal_px;
    t.cam.resize(n);
    for (int i = 0; i < n; ++i)
      t.cam[i] = at.CamVector(detections[pattern[i]].x_px, detections[pattern[i]].y_px);
  }

  std::vector<Parity> parities;
  if (camera.parity != Parity::kFlipped) parities.push_back(Parity::kNormal);
  if (camera.parity != Parity::kNormal) parities.push_back(Parity::kFlipped);

  std::vector<uint64_t> keys;
  double best_rejected_probability = 1.0;
  auto budget_reason = [&]() {
    return "search budget (" + std::to_string(options.max_lookups) + " lookups, " +
           std::to_string(options.max_hypotheses) + " hypotheses) spent after " +
           std::to_string(result.patterns_tried) + " image patterns, " +
           std::to_string(result.lookups) + " lookups and " +
           std::to_string(result.hypotheses_tried) + " hypotheses";
  };
  // Image patterns in order of their faintest member: brightest combinations first; each at
  // every trial scale before the next pattern.
  for (int l = kPatternStars - 1; l < n; ++l)
    for (int k = 2; k < l; ++k)
      for (int j = 1; j < k; ++j)
        for (int i = 0; i < j; ++i) {
          const std::array<int, kPatternStars> members = {i, j, k, l};
          bool pattern_counted = false;
          // Off-axis reach of this pattern: trial scales of one database are merged while the
          // pattern's own ratio error stays within the budget (central patterns: few lookups).
          double reach_px = 1.0;
          for (int m = 0; m < kPatternStars; ++m)
            reach_px = std::max(reach_px, std::hypot(detections[pattern[members[m]]].x_px - nominal.cx_px,
                                                     detections[pattern[members[m]]].y_px - nominal.cy_px));
          for (size_t first = 0, last = 0; first < scales.size(); first = last + 1) {
            last = first;
            const double group_hi_px = scales[first].f_hi_px;
            while (last + 1 < scales.size() && scales[last + 1].database == scales[first].database) {
              const double lo_px = scales[last + 1].f_lo_px, half = 0.5 * std::log(group_hi_px / lo_px);
              if (half > 0.2 || ScaleRatioError(reach_px / lo_px, half) > options.scale_step_ratio_error) break;
              ++last;
            }
            struct { double focal_px, f_lo_px, f_hi_px, ratio_slack; } scale = {
                scales[first].focal_px, scales[first].f_lo_px, scales[first].f_hi_px, scales[first].ratio_slack};
            std::array<Eigen::Vector3d, kPatternStars> image_vectors;
            if (last == first) {
              for (int m = 0; m < kPatternStars; ++m) image_vectors[m] = scales[first].cam[members[m]];
            } else {
              scale.f_lo_px = scales[last].f_lo_px;
              scale.focal_px = std::sqrt(scale.f_hi_px * scale.f_lo_px);
              scale.ratio_slack = ScaleRatioError(reach_px / scale.f_lo_px, std::log(scale.f_hi_px / scale.focal_px));
              LisPinhole at = nominal;
              at.focal_px = scale.focal_px;
              for (int m = 0; m < kPatternStars; ++m)
                image_vectors[m] = at.CamVector(detections[pattern[members[m]]].x_px, detections[pattern[members[m]]].y_px);
            }
            const PatternDatabase& database = *scales[first].database;
            if (database.patterns().empty()) continue;
            if (result.lookups >= options.max_lookups || result.hypotheses_tried >= options.max_hypotheses)
              return finish(LisStatus::kBudgetExhausted, budget_reason());
            const PatternShape shape = ShapeOfPattern(image_vectors);
            const double largest_px = shape.edges_rad[kPatternEdges - 1] * scale.focal_px;
            if (largest_px < 20.0 * options.centroid_sigma_px) continue;
            std::array<double, kPatternRatios> tol;
            for (int m = 0; m < kPatternRatios; ++m)
              tol[m] = options.ratio_tolerance + scale.ratio_slack +
                       3.0 * std::sqrt(2.0) * options.centroid_sigma_px * (1.0 + shape.ratios[m]) /
                           largest_px;
            if (!KeysWithinTolerance(shape, tol, database.options().ratio_bin_width, &keys)) continue;
            if (!pattern_counted) ++result.patterns_tried, pattern_counted = true;
            ++result.lookups;
            for (uint64_t key : keys) {
              bool done = false;
              database.ForEachWithKey(key, [&](const Pattern& p) {
                for (int m = 0; m < kPatternRatios; ++m)
                  if (std::abs(p.ratios[m] / 65535.0 - shape.ratios[m]) > tol[m]) return true;
                // Angles scale like 1/f: the focal length this pattern implies.
                const double f_implied_px =
                    scale.focal_px * shape.edges_rad[kPatternEdges - 1] / p.max_edge_rad;
                if (f_implied_px < scale.f_lo_px * 0.98 || f_implied_px > scale.f_hi_px * 1.02) return true;
                std::array<Eigen::Vector3d, kPatternStars> sky;
                for (int m = 0; m < kPatternStars; ++m) sky[m] = database.stars()[p.stars[m]].icrs_unit;
                std::array<int, kPatternStars> order;
                BestCorrespondence(image_vectors, sky, &order);
                for (Parity parity : parities) {
                  if (result.hypotheses_tried >= options.max_hypotheses) return false;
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
                  if (v.residual_rms_px > options.max_residual_fraction * v.match_radius_px) continue;
                  result.cam_from_icrs = Eigen::Quaterniond(v.cam_from_icrs).normalized();
                  result.focal_length_mm = v.focal_px * pitch_mm;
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
              if (result.hypotheses_tried >= options.max_hypotheses)
                return finish(LisStatus::kBudgetExhausted, budget_reason());
            }
          }
        }
  return finish(LisStatus::kNoMatch,
                "no pattern verified after " + std::to_string(result.patterns_tried) +
                    " image patterns, " + std::to_string(result.lookups) + " lookups and " +
                    std::to_string(result.hypotheses_tried) +
                    " hypotheses (best false-match probability " +
                    ScientificText(best_rejected_probability) + ")");
}

LisResult IdentifyLostInSpaceNearFocal(const std::vector<detect::Detection>& detections, const LisCamera& camera,
                                       const std::vector<const PatternDatabase*>& databases,
                                       const LisOptions& options, double focal_prior_mm, double prior_tolerance) {
  if (!(focal_prior_mm > 0) || !(prior_tolerance > 0 && prior_tolerance < 0.5))
    throw OptionsError("lost-in-space: focal prior must be > 0 mm with a tolerance in (0, 0.5)");
  LisCamera narrow = camera;
  narrow.focal_length_mm = 0.0;
  narrow.focal_min_mm = std::max(camera.MinFocalMm(), focal_prior_mm * (1.0 - prior_tolerance));
  narrow.focal_max_mm = std::min(camera.MaxFocalMm(), focal_prior_mm * (1.0 + prior_tolerance));
  LisResult first;
  if (narrow.focal_min_mm < narrow.focal_max_mm) {
    first = IdentifyLostInSpace(detections, narrow, databases, options);
    if (first.identified()) {
      first.within_focal_prior = true;
      return first;
    }
  }
  LisResult whole = IdentifyLostInSpace(detections, camera, databases, options);
  whole.patterns_tried += first.patterns_tried;
  whole.lookups += first.lookups;
  whole.trial_scales += first.trial_scales;
  whole.hypotheses_tried += first.hypotheses_tried;
  whole.time_ms += first.time_ms;
  return whole;
}

}  // namespace starcal::identify
