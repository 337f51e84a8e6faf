#pragma once
// Star / non-star classification of a frame's detections: the frame's point-source FWHM
// (the median over its clean bright stars) and a flag on detections whose shape is not that
// of a point source (FWHM locus, peak-to-flux ratio, elongation).
#include <vector>

#include "starcal/detect/detection.h"

namespace starcal::detect {

// Median FWHM (px) of the detections without flags and with snr >= 20; NaN when fewer than
// 5 of them.
double FramePsfFwhm(const std::vector<Detection>& detections);

// Sets kFlagNotStar on every detection that is elongated, or, when psf_fwhm_px is finite,
// whose FWHM is off the locus (ratio to psf_fwhm_px outside [1 / (1 + t), 1 + t] with
// t = 0.3 + 3 / snr, the width's own scatter at low SNR) or whose peak_adu / flux lies outside
// [p_min / (2 + 6 / snr), p_max (1.5 + 6 / snr)], where p_max and p_min are the fractions of a
// pixel-integrated Gaussian of that FWHM in its brightest pixel when centred on a pixel and on
// a pixel corner. Returns the number flagged.
int ClassifyStars(double psf_fwhm_px, std::vector<Detection>* detections);

}  // namespace starcal::detect
