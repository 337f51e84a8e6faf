#pragma once
// Background level and noise of integer pixel values that are a Gaussian rounded to integers
// and clipped below at zero (8-bit cameras with the bias at or near 0, short exposures): the
// maximum-likelihood fit of a censored, quantised, upper-truncated normal to a histogram.
//
// Model: a background pixel is x ~ N(mu, sigma^2); the file holds q = max(0, round(x)). The
// probability of the integer k is P(k) = Phi((k + 1/2 - mu) / sigma) - Phi((k - 1/2 - mu) / sigma)
// for k > 0 and P(0) = Phi((1/2 - mu) / sigma) when the histogram starts at 0 (censoring; when
// it does not, the bin at its first value is an ordinary interval). Star pixels are kept out by
// truncating at an upper value U = round(mu + clip * sigma), iterated: the likelihood of the
// kept samples is conditional on q <= U, L = sum_k n_k log(P(k) / P(q <= U)). Maximised by
// Fisher scoring in (mu, log sigma) with step halving.
#include <cstddef>

namespace starcal::detect {

struct ClippedGaussianFit {
  double mu_adu = 0.0;             // latent background level (may be below 0)
  double sigma_adu = 0.0;          // latent noise (ADU, 1 sigma), without the quantisation
  double mean_adu = 0.0;           // expected stored value E[q] of a background pixel
  double noise_adu = 0.0;          // sqrt(sigma^2 + 1/12): noise of an unclipped quantised pixel
  double clipped_fraction = 0.0;   // model probability of a background pixel stored as 0
  bool censored = false;           // the histogram starts at 0 (clipping modelled)
};

// Fits the model to `counts[b]` = number of samples of value first_value + b, b in [0, bins).
// clip_sigma: the upper truncation in units of sigma. Returns false when there are too few
// samples (< 16) or all of them share one value (nothing to fit).
bool FitClippedGaussian(const unsigned* counts, int first_value, int bins, double clip_sigma,
                        ClippedGaussianFit* fit);

}  // namespace starcal::detect
