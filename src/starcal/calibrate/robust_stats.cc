#include "starcal/calibrate/robust_stats.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace starcal::calibrate {

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  const double hi = v[mid];
  if (v.size() % 2) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + mid));
}

void MeanAndStd(const std::vector<double>& v, double* mean, double* std_dev) {
  *mean = NAN;
  *std_dev = NAN;
  if (v.empty()) return;
  double s = 0;
  for (double x : v) s += x;
  *mean = s / v.size();
  if (v.size() < 2) return;
  double ss = 0;
  for (double x : v) ss += (x - *mean) * (x - *mean);
  *std_dev = std::sqrt(ss / (v.size() - 1));
}

double RobustSigmaFromNorms(std::vector<double> norms) {
  return Median(std::move(norms)) / std::sqrt(2.0 * std::log(2.0));
}

double StarSigmaMm(double sigma_px, double pixel_pitch_um, double sigma_floor_px, double default_sigma_um) {
  const double pitch_mm = pixel_pitch_um * 1e-3;
  if (sigma_px > 0) return std::hypot(sigma_px, sigma_floor_px) * pitch_mm;
  return std::max(default_sigma_um * 1e-3, sigma_floor_px * pitch_mm);
}

}  // namespace starcal::calibrate
