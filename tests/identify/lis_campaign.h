#pragma once
// Runs many simulated frames through IdentifyLostInSpace and scores them against the truth.
#include <random>
#include <string>
#include <vector>

#include "lis_sky_helper.h"

namespace starcal::identify::testing {

struct CampaignStats {
  int frames = 0;
  int identified = 0;
  int wrong = 0;              // accepted with boresight error > 0.1 deg or mostly wrong matches
  int wrong_matches = 0;      // accepted matches whose detection is another star
  int matches = 0;            // accepted matches in total
  double max_attitude_error_arcsec = 0.0;   // full rotation error (roll included)
  double max_boresight_error_arcsec = 0.0;
  double max_focal_error_fraction = 0.0;
  std::vector<double> times_ms;  // per frame (wall)
  std::vector<double> cpu_ms;    // per frame (process CPU time: load-independent)
  long lookups = 0, hypotheses = 0;  // summed over the identified frames
  int within_focal_prior = 0;        // series prior: frames identified within the prior's range
  std::vector<std::string> failures;  // reasons of the first unidentified frames
  double Rate() const { return frames ? static_cast<double>(identified) / frames : 0.0; }
  double PercentileMs(double q) const;
  double CpuPercentileMs(double q) const;
};

// `frames` random pointings of the sky `stars`; the focal error is drawn uniformly in
// +-max_focal_error. Matches are scored by catalogue id (the database may hold fewer stars).
CampaignStats RunCampaign(const std::vector<catalog::CatalogStar>& stars, const LisCamera& camera,
                          const PatternDatabase& db, const LisOptions& options, FrameNoise noise,
                          double max_focal_error, int frames, uint32_t seed);

// The same with frames simulated through `camera` (its nominal f, off by up to
// +-max_focal_error) and identified with `search_camera` (e.g. a focal range and no nominal);
// with series_focal_prior, as the pipeline identifies a series (IdentifyLostInSpaceNearFocal):
// the frames after the first identified one are searched near its focal length first
// over `databases` (scale bands); star positions at epoch_jyear.
CampaignStats RunCampaign(const std::vector<catalog::CatalogStar>& stars, const LisCamera& camera,
                          const LisCamera& search_camera,
                          const std::vector<const PatternDatabase*>& databases,
                          const LisOptions& options, FrameNoise noise, double max_focal_error,
                          int frames, uint32_t seed, double epoch_jyear, bool series_focal_prior = false);

}  // namespace starcal::identify::testing
