#pragma once
// The detector gain (e/ADU) of a frame without a GAIN keyword, estimated from its stars' PSF-fit
// residuals (issue 17), and the refit of the stars with it so that the weights, sigma_px and
// SNR include the stars' photon noise.
//
// Model: a pixel of a star's fit window has variance alpha x noise^2 + m / gain + gamma F m
// (ADU^2), noise the background noise map at the star, m the fitted star signal there and F the
// star's flux (ADU), gamma F m the error of a real PSF unlike the fitted Gaussian (it grows as
// F^2 from star to star, photon noise as F). The squared
// residual of the fit has the expectation of that variance through (I - P) V (I - P)^T, P the
// hat matrix of the 5-parameter fit, which is linear in (alpha, 1 / gain, gamma) and is
// computed per pixel. A robust, iteratively re-weighted linear fit of the squared residuals over
// the pixels of the frame's isolated, unsaturated, well-fitted stars gives them.
#include <string>
#include <vector>

#include "starcal/detect/background.h"
#include "starcal/detect/centroid.h"
#include "starcal/detect/detect_options.h"
#include "starcal/detect/detection.h"

namespace starcal::detect {

// The gain estimate of one frame.
struct GainEstimate {
  bool ok = false;                  // enough signal: gain_e_per_adu is usable
  double gain_e_per_adu = 0.0;      // estimate (e/ADU); NaN when not measurable
  double sigma_e_per_adu = 0.0;     // its 1-sigma (e/ADU); NaN when not measurable
  double noise_scale = 0.0;         // fitted alpha: pixel variance / noise map^2 without star light
  double psf_model_error = 0.0;        // gamma: the PSF model error's variance gamma x F x m (ADU^2)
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
  bool fit_psf_model_error = true;  // fit the model-error variance gamma F m beside the photon noise
};

// Estimates the gain from the stars' windows and converged PSF fits with background weights
// (fits[i] of windows[i]; a window with a gain set is left out). usable[i] false leaves star i
// out (saturated, blended, edge).
GainEstimate EstimateGain(const std::vector<StarWindow>& windows, const std::vector<Centroid>& fits,
                          const std::vector<char>& usable, const GainEstimateOptions& options);

// Photon transfer of the background: the slope of noise^2 against level over the background
// tiles (1 / gain, ADU^-1... in ADU^2 per ADU) with its 1-sigma from the tiles' scatter about the
// line, tiles off it by more than 3 scatters left out. Informative where the sky level varies
// across the frame (vignetting, gradients); ok false with fewer than 8 tiles or no level range.
struct BackgroundTransfer {
  bool ok = false;
  double inverse_gain_per_adu = 0.0;  // slope d(noise^2) / d(level) (ADU)
  double sigma_per_adu = 0.0;         // its 1-sigma
};
BackgroundTransfer BackgroundPhotonTransfer(const std::vector<double>& level_adu, const std::vector<double>& noise_adu);

// Whether the stars' excess variance can be the detector's photon noise: false when the
// background's photon transfer measures 1 / gain well (1-sigma below half the stars' 1 / gain)
// and the stars' 1 / gain exceeds it by more than tolerance_sigma combined sigmas and by more
// than 2x (the star residuals then hold another noise or a PSF unlike the model, as on the real
// tetra3 frames). True when either estimate is missing.
bool PhotonLike(const GainEstimate& stars, const BackgroundTransfer& background, double tolerance_sigma);

// Refits each star whose fit is ok with the photon-noise term of gain_e_per_adu (windows[i]'s
// gain is set to it), starting from its current fit; a refit that fails keeps the old fit.
void RefitWithGain(double gain_e_per_adu, std::vector<StarWindow>* windows, std::vector<Centroid>* fits);

// A converged PSF fit's flux, SNR, FWHM and sigma_px into `d`, and its centre for kPsfFit.
void ApplyPsfFit(const Centroid& fit, CentroidMethod method, Detection* d);

// The frame without a gain (DetectStars): the gain estimated from its stars (`windows`, `fits`
// parallel to `detections`, fitted with background weights), checked against the background
// tiles' photon transfer (`background`, tiles of tile_px), and, when accepted, every star
// refitted with it and its detection updated (a star whose SNR then falls below min_snr is
// dropped and counted). The gain fields of `summary` say what happened.
void EstimateGainAndRefit(const DetectOptions& options, const BackgroundMap& background, int tile_px,
                          std::vector<StarWindow>* windows, std::vector<Centroid>* fits,
                          std::vector<Detection>* detections, DetectSummary* summary);

}  // namespace starcal::detect
