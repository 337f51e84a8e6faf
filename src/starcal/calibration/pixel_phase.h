#pragma once
// Pixel-phase (S-curve) bias of the centroids, estimated by the joint fit.
//
// A centroid of an undersampled star image (FWHM of 1-2 px) is biased by an amount that depends
// on where the star falls inside its pixel: the phase phi = x - round(x) in [-0.5, 0.5). For a
// centroider symmetric about the pixel centre the bias is odd and 1-periodic in phi, so
//     x_true = x_measured + sum_k a_k sin(2 pi k phi_x),   y likewise with b_k and phi_y,
// with a few harmonics k = 1..K shared by every star of the series (same detector, same
// centroider, similar PSF). The correction belongs to the measuring chain (sensor + centroider),
// not to the lens: it is written apart from the camera model and applied only to centroids
// measured the same way.
#include <Eigen/Core>

#include <vector>

namespace starcal {

struct PixelPhaseCorrection {
  bool estimated = false;         // false: no correction
  std::vector<double> x_sin_px;   // a_k (px), k = 1..K
  std::vector<double> y_sin_px;   // b_k (px), k = 1..K
  std::vector<double> x_sigma_px, y_sigma_px;  // 1-sigma of a_k, b_k (px)

  // The corrected centroid (px) of a measured one; the measured one when not estimated.
  Eigen::Vector2d CorrectPx(const Eigen::Vector2d& measured_px) const;
  // The inverse: the centroid (px) such a chain measures for a star at true_px (fixed-point
  // iteration; converges while 2 pi sum_k k |a_k| < 1, i.e. for any realistic bias).
  Eigen::Vector2d MeasuredPx(const Eigen::Vector2d& true_px) const;
  // Basis values sin(2 pi k phi), k = 1..harmonics, of one coordinate (px) into out[0..K).
  static void Basis(double coordinate_px, int harmonics, double* out);
};

}  // namespace starcal
