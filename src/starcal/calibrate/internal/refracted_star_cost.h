#pragma once
// Internal to the calibrate module (not installed: it needs Ceres): the cost function of one star
// with refraction estimated, the model of refraction_model.h inside the residual of star_cost.h.
#include <ceres/ceres.h>

#include <Eigen/Core>

namespace starcal::calibrate {

// Cost of one star with refraction estimated (model and residual of star_cost.h, with the
// catalogue direction d replaced by d'). Parameter blocks: q (4), intrinsics (3), distortion
// (num_free; absent when num_free = 0), zenith (3, on a sphere manifold), constants [A, B] (2, rad).
class RefractedStarCost : public ceres::CostFunction {
 public:
  // Arguments as StarCost; direction_icrs is the unrefracted (geocentric apparent) direction.
  RefractedStarCost(const Eigen::Vector2d& measured_mm, const Eigen::Vector3d& direction_icrs,
                    double sigma_mm, const double* distortion_rows, int num_free);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  Eigen::Vector2d measured_mm_;
  Eigen::Vector3d direction_;
  double sigma_mm_;
  const double* rows_;
  int num_free_ = 0;
};

}  // namespace starcal::calibrate
