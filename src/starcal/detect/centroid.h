#pragma once
// Centroiding of one star in a small background-subtracted window: the paper's thresholded
// first moment, an iteratively windowed Gaussian-weighted centroid, and a weighted
// least-squares fit of a pixel-integrated 2-D Gaussian whose Fisher matrix gives the
// Cramer-Rao position uncertainty from photon and read noise.
#include <vector>

namespace starcal::detect {

// Pixels [x0, x0 + width) x [y0, y0 + height) of a frame around one star.
struct StarWindow {
  int x0 = 0, y0 = 0, width = 0, height = 0;
  std::vector<double> value_adu;  // pixel minus background (ADU), row-major
  std::vector<char> usable;       // 0 for pixels left out (saturated, masked, outliers, other peaks)
  double noise_adu = 1.0;         // background noise per pixel (ADU, 1 sigma; read + sky)
  double gain_e_per_adu = 0.0;    // > 0: the star's own photon noise is added to the variance
  double value(int x, int y) const { return value_adu[(y - y0) * width + (x - x0)]; }
};

// A centroid in frame pixel coordinates (SPEC section 3).
struct Centroid {
  double x_px = 0.0, y_px = 0.0;
  double flux_adu = 0.0;       // star flux (ADU)
  double sigma_px = 0.0;       // 1-sigma position error per axis (px), Cramer-Rao (PSF fit only)
  double snr = 0.0;            // flux / its 1-sigma error (PSF fit) or aperture SNR
  double psf_sigma_px = 0.0;   // Gaussian sigma of the PSF (fit) or second-moment width
  double background_adu = 0.0; // local background left in the window (PSF fit only)
  double axis_ratio = 1.0;     // major / minor axis from second moments (first moment only)
  double minor_sigma_px = 0.0; // second-moment width across the minor axis (first moment only)
  int pixels = 0;              // pixels above the threshold (first moment only)
  bool ok = false;             // converged / enough signal
};

// First moment of the usable pixels whose value exceeds threshold_adu (the paper's energy
// centre); saturated and masked pixels (usable 0) are left out, not clipped in.
Centroid FirstMomentCentroid(const StarWindow& window, double threshold_adu);

// Gaussian-weighted centroid iterated to its fixed point (window sigma `weight_sigma_px`),
// x += 2 sum(w v dx) / sum(w v), the update of SExtractor's XWIN_IMAGE.
Centroid WindowedCentroid(const StarWindow& window, double x_start_px, double y_start_px, double weight_sigma_px);

// Levenberg-Marquardt fit of b + F * pixel-integrated Gaussian(x, y, sigma) with weights from
// the model variance noise^2 + (F g) / gain; sigma_px and snr from the inverse Fisher matrix.
// single_step: one Gauss-Newton step from a start already at a fit's solution (a refit under
// changed weights, detect/gain_estimate.h), the Fisher matrix at the start.
Centroid PsfFitCentroid(const StarWindow& window, double x_start_px, double y_start_px, double sigma_start_px,
                        double flux_start_adu, bool single_step = false);

}  // namespace starcal::detect
