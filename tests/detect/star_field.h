#pragma once
// Test support: rendered star fields with known truth, the Cramer-Rao bound of each star
// computed here from first principles (Fisher matrix of a pixel-integrated Gaussian with
// Poisson + read + quantisation noise), and matching of detections to truth.
#include <vector>

#include "starcal/detect/detection.h"
#include "starcal/image/render.h"

namespace starcal::detect::testing {

// Cramer-Rao bound for one star fitted with (x, y, flux, sigma, background) free.
struct StarBound {
  double sigma_x_px = 0, sigma_y_px = 0;  // position 1-sigma
  double snr = 0;                          // flux / flux 1-sigma
};

// Bound for `star` under `options` (noise in e, pixels as the renderer integrates them).
StarBound CramerRao(const image::RenderStar& star, const image::RenderOptions& options);

// Flux (e) that gives the star an optimal SNR of `snr` (bisection on CramerRao).
double FluxForSnr(double snr, double x_px, double y_px, const image::RenderOptions& options);

// Stars on a grid with spacing `spacing_px`, margin from the border, sub-pixel phases from a
// seeded generator, all with flux_e.
std::vector<image::RenderStar> GridStars(const image::RenderOptions& options, double spacing_px, double flux_e,
                                         unsigned seed);

// A rendered camera with OG-VT-like noise: read noise 8 e, sky 50 e per pixel, gain 1 e/ADU,
// bias 100 ADU, full well 60000 e, PSF FWHM fwhm_px, noise seed `seed`.
image::RenderOptions NoisyCamera(int width_px, int height_px, double fwhm_px, uint64_t seed);

// 8-bit camera with the bias at 0 (issue 21): 640 x 640 px, 1.5 DN read noise, 100 e/DN
// (photon noise small against the read noise, as on the high-gain 8-bit star camera of the
// issue), no sky, FWHM 1.8 px, noise seed `seed`: most background pixels are stored as 0.
image::RenderOptions ClippedEightBitCamera(uint64_t seed);

// Index of the detection nearest to (x, y) within max_distance_px, or -1.
int Nearest(const std::vector<Detection>& detections, double x_px, double y_px, double max_distance_px);

}  // namespace starcal::detect::testing
