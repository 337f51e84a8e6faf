#include "starcal/identify/pattern_candidates.h"

#include <algorithm>
#include <cmath>

namespace starcal::identify {
namespace {

constexpr double kLocusMinSnr = 20.0;         // detections that define the locus
constexpr double kLocusWindow = 0.2231435513;  // ln(1.25): half-width of the mode window
constexpr int kLocusMinStars = 5;
constexpr double kOffLocus = 0.4054651081;     // ln(1.5): FWHM tolerance at high SNR
constexpr double kSaturatedMaxRatio = 3.0;     // a saturated star is at most this much wider
constexpr double kPatternMinSnr = 10.0;        // fainter: second choice

constexpr uint32_t kLocusExcludedFlags = detect::kFlagSaturated | detect::kFlagEdge | detect::kFlagBlended |
                                         detect::kFlagHotPixel | detect::kFlagElongated;

}  // namespace

double StellarLocusFwhm(const std::vector<detect::Detection>& detections, const std::vector<int>& usable) {
  std::vector<double> log_fwhm;
  for (int i : usable) {
    const detect::Detection& d = detections[i];
    if (d.snr >= kLocusMinSnr && std::isfinite(d.fwhm_px) && d.fwhm_px > 0 && !(d.flags & kLocusExcludedFlags))
      log_fwhm.push_back(std::log(d.fwhm_px));
  }
  const int n = static_cast<int>(log_fwhm.size());
  if (n < kLocusMinStars) return std::nan("");
  std::sort(log_fwhm.begin(), log_fwhm.end());
  // Densest window [v_i, v_i + 2 w] (two pointers); ties go to the narrowest FWHM (stars are the
  // narrowest real sources once hot pixels are out).
  int best_first = 0, best_count = 0;
  for (int first = 0, last = 0; first < n; ++first) {
    while (last < n && log_fwhm[last] <= log_fwhm[first] + 2.0 * kLocusWindow) ++last;
    if (last - first > best_count) best_count = last - first, best_first = first;
  }
  // The median of the window's values: the mode's estimate.
  return std::exp(log_fwhm[best_first + best_count / 2]);
}

PatternRank RankPatternStar(const detect::Detection& d, double locus_fwhm_px) {
  if (d.flags & (detect::kFlagHotPixel | detect::kFlagElongated)) return PatternRank::kExcluded;
  const bool saturated = (d.flags & detect::kFlagSaturated) != 0;
  if (std::isfinite(locus_fwhm_px) && std::isfinite(d.fwhm_px) && d.fwhm_px > 0) {
    const double log_ratio = std::log(d.fwhm_px / locus_fwhm_px);
    if (saturated) {
      if (log_ratio > std::log(kSaturatedMaxRatio)) return PatternRank::kExcluded;
    } else {
      const double snr = std::isfinite(d.snr) ? std::max(d.snr, 1.0) : kPatternMinSnr;
      if (std::abs(log_ratio) > kOffLocus + 3.0 / snr) return PatternRank::kExcluded;
    }
  }
  if (d.flags & (detect::kFlagBlended | detect::kFlagEdge | detect::kFlagNotStar)) return PatternRank::kDegraded;
  if (std::isfinite(d.snr) && d.snr < kPatternMinSnr) return PatternRank::kDegraded;
  return PatternRank::kStar;
}

std::vector<int> PatternCandidates(const std::vector<detect::Detection>& detections,
                                   const std::vector<int>& usable, int max_count) {
  const double locus = StellarLocusFwhm(detections, usable);
  std::vector<int> stars, degraded;
  for (int i : usable) {
    const PatternRank rank = RankPatternStar(detections[i], locus);
    if (rank == PatternRank::kStar) stars.push_back(i);
    else if (rank == PatternRank::kDegraded) degraded.push_back(i);
  }
  const auto by_flux = [&](int a, int b) { return detections[a].flux > detections[b].flux; };
  std::stable_sort(stars.begin(), stars.end(), by_flux);
  std::stable_sort(degraded.begin(), degraded.end(), by_flux);
  stars.insert(stars.end(), degraded.begin(), degraded.end());
  if (static_cast<int>(stars.size()) > max_count) stars.resize(std::max(0, max_count));
  return stars;
}

}  // namespace starcal::identify
