#pragma once
// The detector gain (e/ADU) of a frame without a GAIN keyword, estimated from its stars' PSF-fit
// residuals (issue 17), and the refit of the stars with it so that the weights, sigma_px and
// SNR include the stars' photon noise.
//
// Model: a pixel of a star's fit window has variance alpha x noise^2 + m / gain (ADU^2), noise
// the background noise map at the star, m the fitted star signal there (ADU). The squared
// residual of the fit has the expectation of that variance through (I - P) V (I - P)^T, P the
// hat matrix of the weighted 5-parameter fit, which is linear in (alpha, 1 / gain) and is
// computed per pixel. A robust, iteratively re-weighted linear fit of the squared residuals over
// the pixels of the frame's isolated, unsaturated, well-fitted stars gives alpha and 1 / gain.
#include <string>
#include <vector>

#include "starcal/detect/centroid.h"

namespace starcal::detect {

// The gain estimate of one frame.
struct GainEstimate {
  bool ok = false;                  // enough signal: gain_e_per_adu is usable
  double gain_e_per_adu = 0.0;      // estimate (e/ADU); NaN when not measurable
  double sigma_e_per_adu = 0.0;     // its 1-sigma (e/ADU); NaN when not measurable
  double noise_scale = 0.0;         // fitted alpha: pixel variance / noise map^2 without star light
  int stars = 0;                    // stars whose pixels were used
  int pixels = 0;                   // pixels in the final fit (after clipping)
  std::string reason;               // why not ok (empty when ok)
};

// Options of the estimate.
struct GainEstimateOptions {
  double min_snr = 20.0;         // stars below this fit SNR are not used
  int max_stars = 300;           // at most this many stars, the highest-SNR ones
  int min_stars = 5;             // fewer usable stars: not ok
  double max_relative_sigma = 0.2;  // sigma / gain above this: not ok
  double isolation_px = 8.0;     // stars with another star's fit centre closer than this are not used
  double clip_chi2 = 25.0;       // pixels with residual^2 / expected variance above this are left out
};

// Estimates the gain from the stars' windows and converged PSF fits (fits[i] of windows[i],
// fitted with windows[i].gain_e_per_adu, 0 = background weights). usable[i] false leaves star i
// out (saturated, blended, edge). Pure function of its inputs.
GainEstimate EstimateGain(const std::vector<StarWindow>& windows, const std::vector<Centroid>& fits,
                          const std::vector<char>& usable, const GainEstimateOptions& options);

// Refits each star whose fit is ok with the photon-noise term of gain_e_per_adu (windows[i]'s
// gain is set to it), starting from its current fit; a refit that fails keeps the old fit.
void RefitWithGain(double gain_e_per_adu, std::vector<StarWindow>* windows, std::vector<Centroid>* fits);

}  // namespace starcal::detect
