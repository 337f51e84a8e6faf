#include "starcal/calibrate/internal/star_cost.h"

#include <Eigen/Geometry>

namespace starcal::calibrate {

StarCost::StarCost(const Eigen::Vector2d& measured_mm, const Eigen::Vector3d& direction_icrs,
                   double sigma_mm, const double* distortion_rows, int num_free)
    : measured_mm_(measured_mm),
      direction_(direction_icrs),
      inv_sigma_(1.0 / sigma_mm),
      rows_(distortion_rows),
      num_free_(distortion_rows ? num_free : 0) {
  set_num_residuals(2);
  mutable_parameter_block_sizes()->push_back(4);
  mutable_parameter_block_sizes()->push_back(3);
  if (num_free_ > 0) mutable_parameter_block_sizes()->push_back(num_free_);
}

void StarCost::DistortionRows(const double* monomials, const Eigen::MatrixXd& g, double* rows) {
  const int nt = static_cast<int>(g.rows() / 2), k = static_cast<int>(g.cols());
  const Eigen::Map<const Eigen::VectorXd> m(monomials, nt);
  Eigen::Map<Eigen::VectorXd>(rows, k) = g.topRows(nt).transpose() * m;
  Eigen::Map<Eigen::VectorXd>(rows + k, k) = g.bottomRows(nt).transpose() * m;
}

Eigen::Vector2d StarCost::DistortionMm(const double* coeffs) const {
  if (num_free_ == 0) return Eigen::Vector2d::Zero();
  const Eigen::Map<const Eigen::VectorXd> c(coeffs, num_free_);
  const Eigen::Map<const Eigen::VectorXd> du(rows_, num_free_), dv(rows_ + num_free_, num_free_);
  return Eigen::Vector2d(du.dot(c), dv.dot(c)) * 1e-3;
}

bool StarCost::Evaluate(double const* const* parameters, double* residuals,
                        double** jacobians) const {
  const double* q = parameters[0];
  const double* in = parameters[1];
  const double w = q[0];
  const Eigen::Vector3d e(q[1], q[2], q[3]);
  const Eigen::Vector3d& d = direction_;
  const Eigen::Vector3d v = (w * w - e.dot(e)) * d + 2.0 * e.dot(d) * e + 2.0 * w * e.cross(d);
  const double f = in[2];
  const double iz = 1.0 / v.z();
  const double X = v.x() * iz, Y = v.y() * iz;
  const Eigen::Vector2d dist = DistortionMm(num_free_ ? parameters[2] : nullptr);
  residuals[0] = (measured_mm_.x() - in[0] + dist.x() - f * X) * inv_sigma_;
  residuals[1] = (measured_mm_.y() - in[1] + dist.y() - f * Y) * inv_sigma_;
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 2, 3> dr_dv;
    dr_dv << iz, 0, -X * iz, 0, iz, -Y * iz;
    dr_dv *= -f * inv_sigma_;
    Eigen::Matrix<double, 3, 4> dv_dq;
    dv_dq.col(0) = 2.0 * w * d + 2.0 * e.cross(d);
    Eigen::Matrix3d dx;
    dx << 0, -d.z(), d.y(), d.z(), 0, -d.x(), -d.y(), d.x(), 0;
    dv_dq.rightCols<3>() = -2.0 * d * e.transpose() + 2.0 * e * d.transpose() +
                           2.0 * e.dot(d) * Eigen::Matrix3d::Identity() - 2.0 * w * dx;
    Eigen::Map<Eigen::Matrix<double, 2, 4, Eigen::RowMajor>> jq(jacobians[0]);
    jq = dr_dv * dv_dq;
  }
  if (jacobians[1] != nullptr) {
    double* j = jacobians[1];
    j[0] = -inv_sigma_; j[1] = 0; j[2] = -X * inv_sigma_;
    j[3] = 0; j[4] = -inv_sigma_; j[5] = -Y * inv_sigma_;
  }
  if (num_free_ > 0 && jacobians[2] != nullptr) {
    const double scale = 1e-3 * inv_sigma_;
    for (int k = 0; k < 2 * num_free_; ++k) jacobians[2][k] = rows_[k] * scale;
  }
  return true;
}

void StarCost::LinearizeStar(const Eigen::Vector2d& measured_mm, const Eigen::Vector3d& direction_icrs,
                             double inv_sigma_mm, const double* q, const double* intrinsics,
                             const Eigen::Vector2d& dist, Eigen::Vector2d* residual,
                             Eigen::Matrix<double, 2, 3>* j_rotation, Eigen::Matrix<double, 2, 3>* j_intrinsics) {
  const Eigen::Vector3d v = Eigen::Quaterniond(q[0], q[1], q[2], q[3]) * direction_icrs;
  const double iz = 1.0 / v.z();
  const double X = v.x() * iz, Y = v.y() * iz, f = intrinsics[2];
  (*residual)[0] = (measured_mm.x() - intrinsics[0] + dist.x() - f * X) * inv_sigma_mm;
  (*residual)[1] = (measured_mm.y() - intrinsics[1] + dist.y() - f * Y) * inv_sigma_mm;
  // Small rotation theta of the camera frame: dv = theta x v = -[v]_x theta, so
  // d(f X/Z)/dtheta = f [-X Y, 1 + X^2, -Y] and d(f Y/Z)/dtheta = f [-(1 + Y^2), X Y, X]
  // (see guided_match.cc); the residual has the minus sign.
  *j_rotation << -X * Y, 1 + X * X, -Y, -(1 + Y * Y), X * Y, X;
  *j_rotation *= -f * inv_sigma_mm;
  *j_intrinsics << -inv_sigma_mm, 0, -X * inv_sigma_mm, 0, -inv_sigma_mm, -Y * inv_sigma_mm;
}

void StarCost::EvaluateTangent(const double* q, const double* intrinsics, const double* coeffs,
                               Eigen::Vector2d* residual, Eigen::MatrixXd* jacobian) const {
  Eigen::Matrix<double, 2, 3> jr, ji;
  const Eigen::Quaterniond unit = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  const double qu[4] = {unit.w(), unit.x(), unit.y(), unit.z()};
  Linearize(qu, intrinsics, coeffs, residual, &jr, &ji);
  const int nc = num_free_;
  jacobian->resize(2, 6 + nc);
  jacobian->leftCols<3>() = jr;
  jacobian->block<2, 3>(0, 3) = ji;
  if (nc)
    jacobian->rightCols(nc) =
        Eigen::Map<const Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>>(rows_, 2, nc) * DistortionRowScale();
}

}  // namespace starcal::calibrate
