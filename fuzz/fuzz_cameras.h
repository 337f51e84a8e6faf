#pragma once
// The made-up camera shared by the seed writer and the targets that need a valid camera of
// their own (fuzz_design_grid's, fuzz_temperature_table's fallback, the report run folder's).
#include <cmath>

#include <Eigen/Core>

#include "starcal/camera/camera_model.h"
#include "starcal/camera/polynomial_distortion.h"

namespace starcal::fuzz {

// A 640 x 480 px, 5 um camera, f = 25 mm, with a few um of degree-3 distortion.
inline camera::CameraModel PolynomialCamera() {
  using camera::PolynomialDistortion;
  const int n = PolynomialDistortion::NumTerms(3);
  Eigen::VectorXd c = Eigen::VectorXd::Zero(2 * n);
  for (int k = 3; k < n; ++k) {
    c[k] = 1.5 * std::sin(1.0 + k);
    c[n + k] = -1.1 * std::cos(0.5 + k);
  }
  return camera::CameraModel::Polynomial({640, 480, 5.0}, 25.0, {0.01, -0.02}, 3, c);
}

}  // namespace starcal::fuzz
