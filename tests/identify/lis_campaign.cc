#include "lis_campaign.h"

#include <algorithm>
#include <cmath>
#include <ctime>

#include "starcal/core/rotation.h"
#include "starcal/core/units.h"

namespace starcal::identify::testing {

namespace {
double Percentile(std::vector<double> t, double q) {
  if (t.empty()) return 0.0;
  std::sort(t.begin(), t.end());
  const size_t i = std::min(t.size() - 1, static_cast<size_t>(std::floor(q * (t.size() - 1) + 0.5)));
  return t[i];
}
}  // namespace

double CampaignStats::PercentileMs(double q) const { return Percentile(times_ms, q); }
double CampaignStats::CpuPercentileMs(double q) const { return Percentile(cpu_ms, q); }

CampaignStats RunCampaign(const std::vector<catalog::CatalogStar>& stars, const LisCamera& camera,
                          const PatternDatabase& db, const LisOptions& options, FrameNoise noise,
                          double max_focal_error, int frames, uint32_t seed) {
  return RunCampaign(stars, camera, camera, {&db}, options, noise, max_focal_error, frames, seed,
                     db.options().epoch_jyear);
}

CampaignStats RunCampaign(const std::vector<catalog::CatalogStar>& stars, const LisCamera& camera,
                          const LisCamera& search_camera,
                          const std::vector<const PatternDatabase*>& databases,
                          const LisOptions& options, FrameNoise noise, double max_focal_error,
                          int frames, uint32_t seed, double epoch_jyear, bool series_focal_prior) {
  std::mt19937 rng(seed);
  double focal_prior_mm = 0.0;  // the first identified frame's f (series_focal_prior)
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  CampaignStats stats;
  for (int f = 0; f < frames; ++f) {
    noise.focal_error_fraction = max_focal_error * uniform(rng);
    const Eigen::Quaterniond truth = RandomAttitude(&rng);
    const SimulatedFrame frame = SimulateFrame(stars, camera, truth, noise, epoch_jyear, &rng);
    const std::clock_t cpu_start = std::clock();
    const LisResult r = focal_prior_mm > 0
                            ? IdentifyLostInSpaceNearFocal(frame.detections, search_camera, databases, options, focal_prior_mm)
                            : IdentifyLostInSpace(frame.detections, search_camera, databases, options);
    stats.cpu_ms.push_back(1000.0 * static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC);
    ++stats.frames;
    stats.times_ms.push_back(r.time_ms);
    if (!r.identified()) {
      if (stats.failures.size() < 10)
        stats.failures.push_back(std::to_string(frame.detections.size()) + " detections: " + r.reason);
      continue;
    }
    ++stats.identified;
    if (series_focal_prior && focal_prior_mm == 0.0) focal_prior_mm = r.focal_length_mm;
    stats.within_focal_prior += r.within_focal_prior;
    stats.lookups += r.lookups;
    stats.hypotheses += r.hypotheses_tried;
    const double error_arcsec = AttitudeErrorRad(r.cam_from_icrs, truth) * kRadToArcsec;
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    const double boresight_arcsec =
        AngleBetween(r.cam_from_icrs.inverse() * z, truth.inverse() * z) * kRadToArcsec;
    stats.max_attitude_error_arcsec = std::max(stats.max_attitude_error_arcsec, error_arcsec);
    stats.max_boresight_error_arcsec = std::max(stats.max_boresight_error_arcsec, boresight_arcsec);
    const double focal_error = std::abs(r.focal_length_mm / frame.focal_length_mm - 1.0);
    stats.max_focal_error_fraction = std::max(stats.max_focal_error_fraction, focal_error);
    int wrong_here = 0;
    for (const LisMatch& m : r.matches)
      if (frame.true_catalog_id[m.detection_index] != m.catalog_id)
        ++wrong_here;
    stats.matches += static_cast<int>(r.matches.size());
    stats.wrong_matches += wrong_here;
    if (focal_error > 0.004 && stats.failures.size() < 10)
      stats.failures.push_back("POOR: focal error " + std::to_string(focal_error) + ", " +
                               std::to_string(r.matches.size()) + " matches, " +
                               std::to_string(wrong_here) + " wrong, rms " +
                               std::to_string(r.residual_rms_px) + " px, boresight " +
                               std::to_string(boresight_arcsec) + " arcsec, p " +
                               std::to_string(r.false_match_probability));
    // Wrong: the boresight is off by more than a match radius, or most matches are not true.
    if (boresight_arcsec > 360.0 || 2 * wrong_here > static_cast<int>(r.matches.size())) {
      ++stats.wrong;
      if (stats.failures.size() < 10)
        stats.failures.push_back("WRONG: boresight error " + std::to_string(boresight_arcsec) +
                                 " arcsec, " + std::to_string(wrong_here) + " wrong matches");
    }
  }
  return stats;
}

}  // namespace starcal::identify::testing
