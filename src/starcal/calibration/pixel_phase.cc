#include "starcal/calibration/pixel_phase.h"

#include <algorithm>
#include <cmath>

namespace starcal {

void PixelPhaseCorrection::Basis(double coordinate_px, int harmonics, double* out) {
  const double phase = coordinate_px - std::round(coordinate_px);
  for (int k = 1; k <= harmonics; ++k) out[k - 1] = std::sin(2.0 * M_PI * k * phase);
}

Eigen::Vector2d PixelPhaseCorrection::CorrectPx(const Eigen::Vector2d& measured_px) const {
  if (!estimated) return measured_px;
  Eigen::Vector2d out = measured_px;
  double basis[16];
  const int kx = static_cast<int>(std::min<size_t>(x_sin_px.size(), 16));
  Basis(measured_px.x(), kx, basis);
  for (int k = 0; k < kx; ++k) out.x() += x_sin_px[k] * basis[k];
  const int ky = static_cast<int>(std::min<size_t>(y_sin_px.size(), 16));
  Basis(measured_px.y(), ky, basis);
  for (int k = 0; k < ky; ++k) out.y() += y_sin_px[k] * basis[k];
  return out;
}

Eigen::Vector2d PixelPhaseCorrection::MeasuredPx(const Eigen::Vector2d& true_px) const {
  if (!estimated) return true_px;
  Eigen::Vector2d measured = true_px;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Eigen::Vector2d next = true_px - (CorrectPx(measured) - measured);
    const bool done = (next - measured).cwiseAbs().maxCoeff() < 1e-12;
    measured = next;
    if (done) break;
  }
  return measured;
}

}  // namespace starcal
