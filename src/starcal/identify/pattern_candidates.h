#pragma once
// Which detections may form the image patterns of lost-in-space identification: the ones that
// look like stars, brightest first. A frame's brightest detections are not always stars (lit
// foliage, the Moon, a planet's glare, clouds lit from below are wide blobs brighter than any
// star); a pattern built from them matches nothing and the search wastes its budget on them.
//
// Star-ness, from what a detection carries (detect/detection.h; a detections CSV may carry
// only x, y, flux, and then the order is by flux alone, as before):
//  * the frame's stellar locus: the robust mode of ln(FWHM) over the high-SNR detections
//    (snr >= 20, not saturated, edge, blended, hot pixel or elongated): the centre of the
//    densest window of half-width ln(1.25) among them, at least 5 values, else none;
//  * a detection is off the locus when |ln(FWHM / locus)| > ln(1.5) + 3 / SNR (saturated ones:
//    FWHM > 3 x locus, a saturated star is wider than the PSF but not an extended blob);
//  * flags: hot pixel, elongated, or off the locus = never a pattern star; blended, edge,
//    SNR < 10 or kFlagNotStar on the locus = a second choice, after every clean star.
// Every detection stays usable for the verification of a hypothesis (this only picks the
// pattern stars); a blob that happens to fall on a predicted star only raises the
// false-match probability's trial count, never makes a match.
#include <vector>

#include "starcal/detect/detection.h"

namespace starcal::identify {

// The frame's stellar-locus FWHM (px) over detections[usable] as described above; NaN when
// fewer than 5 detections qualify (or none carries SNR and FWHM).
double StellarLocusFwhm(const std::vector<detect::Detection>& detections, const std::vector<int>& usable);

// How a detection ranks as a pattern star.
enum class PatternRank {
  kStar,      // star-like: first choice
  kDegraded,  // blended, at the edge, faint (SNR < 10) or flagged not-star yet on the locus
  kExcluded,  // hot pixel, elongated, or off the stellar locus (extended): never a pattern star
};

// Rank of one detection given the frame's locus FWHM (NaN: no locus test).
PatternRank RankPatternStar(const detect::Detection& detection, double locus_fwhm_px);

// At most max_count indices of detections[usable] for image patterns: the kStar detections by
// decreasing flux, then the kDegraded ones by decreasing flux; kExcluded never.
std::vector<int> PatternCandidates(const std::vector<detect::Detection>& detections,
                                   const std::vector<int>& usable, int max_count);

}  // namespace starcal::identify
