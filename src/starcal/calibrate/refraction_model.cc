#include "starcal/calibrate/refraction_model.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "starcal/calibrate/internal/refracted_star_cost.h"
#include "starcal/calibrate/internal/star_cost.h"

namespace starcal::calibrate {

bool RefractionFitOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  const double zn = zenith_start_icrs.norm();
  if (!std::isfinite(zn) || (zn != 0.0 && std::abs(zn - 1.0) > 1e-6))
    return fail("refraction zenith start must be a unit vector or zero (search)");
  if (!(a_start_arcsec >= 0 && a_start_arcsec < 600)) return fail("refraction A start must be in [0, 600) arcsec");
  if (!(std::abs(b_start_arcsec) < 60)) return fail("refraction B start must be within +-60 arcsec");
  if (!(min_elevation_deg >= 0 && min_elevation_deg < 80)) return fail("refraction min elevation must be in [0, 80) deg");
  if (search_points < 100 || search_points > 1000000) return fail("refraction search points must be in [100, 1e6]");
  return true;
}

RefractedStarCost::RefractedStarCost(const Eigen::Vector2d& measured_mm, const Eigen::Vector3d& direction_icrs,
                                     double sigma_mm, const double* distortion_rows, int num_free)
    : measured_mm_(measured_mm),
      direction_(direction_icrs),
      sigma_mm_(sigma_mm),
      rows_(distortion_rows),
      num_free_(distortion_rows ? num_free : 0) {
  set_num_residuals(2);
  mutable_parameter_block_sizes()->push_back(4);
  mutable_parameter_block_sizes()->push_back(3);
  if (num_free_ > 0) mutable_parameter_block_sizes()->push_back(num_free_);
  mutable_parameter_block_sizes()->push_back(3);
  mutable_parameter_block_sizes()->push_back(2);
}

bool RefractedStarCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int zi = num_free_ > 0 ? 3 : 2;  // index of the zenith block
  const Eigen::Map<const Eigen::Vector3d> z(parameters[zi]);
  const double a = parameters[zi + 1][0], b = parameters[zi + 1][1];
  const bool want_refraction_jac = jacobians && (jacobians[zi] || jacobians[zi + 1]);
  Eigen::Vector3d dref;
  Eigen::Matrix3d d_dz;
  Eigen::Vector3d d_da, d_db;
  RefractedDirection(direction_, z, a, b, &dref, want_refraction_jac ? &d_dz : nullptr,
                     want_refraction_jac ? &d_da : nullptr, want_refraction_jac ? &d_db : nullptr);
  const StarCost inner(measured_mm_, dref, sigma_mm_, rows_, num_free_);
  const double* inner_params[3] = {parameters[0], parameters[1], num_free_ > 0 ? parameters[2] : nullptr};
  double* inner_jacs[3] = {nullptr, nullptr, nullptr};
  if (jacobians) {
    inner_jacs[0] = jacobians[0];
    inner_jacs[1] = jacobians[1];
    if (num_free_ > 0) inner_jacs[2] = jacobians[2];
  }
  inner.Evaluate(inner_params, residuals, jacobians ? inner_jacs : nullptr);
  if (!want_refraction_jac) return true;
  // dr/dd' = dr/dv * R(q), v = R(q) d' with the (unnormalised-quaternion) formula of star_cost.h.
  const double* q = parameters[0];
  const double w = q[0];
  const Eigen::Vector3d e(q[1], q[2], q[3]);
  auto rotate = [&](const Eigen::Vector3d& d) {
    return Eigen::Vector3d((w * w - e.dot(e)) * d + 2.0 * e.dot(d) * e + 2.0 * w * e.cross(d));
  };
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) r.col(i) = rotate(Eigen::Vector3d::Unit(i));
  const Eigen::Vector3d v = r * dref;
  const double iz = 1.0 / v.z(), x = v.x() * iz, y = v.y() * iz, f = parameters[1][2];
  Eigen::Matrix<double, 2, 3> dr_dv;
  dr_dv << iz, 0, -x * iz, 0, iz, -y * iz;
  dr_dv *= -f / sigma_mm_;
  const Eigen::Matrix<double, 2, 3> dr_dd = dr_dv * r;
  if (jacobians[zi]) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> jz(jacobians[zi]);
    jz = dr_dd * d_dz;
  }
  if (jacobians[zi + 1]) {
    Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>> jab(jacobians[zi + 1]);
    jab.col(0) = dr_dd * d_da;
    jab.col(1) = dr_dd * d_db;
  }
  return true;
}

}  // namespace starcal::calibrate
