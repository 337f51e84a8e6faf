#pragma once
// Small robust statistics helpers.
#include <vector>

namespace starcal::calibrate {

// Median of the values (copied; empty -> NaN).
double Median(std::vector<double> values);
// Sample mean and standard deviation (n - 1); NaN when fewer than 2 values.
void MeanAndStd(const std::vector<double>& values, double* mean, double* std_dev);

// The robust scale of every outlier test of the calibration: the per-axis sigma of 2-D
// residuals from the norms |r| of the kept ones. For a 2-D Gaussian of per-axis sigma s, |r| is
// Rayleigh distributed with median s * sqrt(2 ln 2), so s = median(|r|) / sqrt(2 ln 2)
// (breakdown point 50 %). Empty -> NaN.
double RobustSigmaFromNorms(std::vector<double> norms);

// The 1-sigma per-axis error of one measured star position (mm on the sensor), the one rule of
// every fit: the detector's sigma_px combined in quadrature with the floor, or, when the
// detector gave none (sigma_px <= 0 or NaN), the larger of default_sigma_um and the floor.
double StarSigmaMm(double sigma_px, double pixel_pitch_um, double sigma_floor_px, double default_sigma_um);

}  // namespace starcal::calibrate
