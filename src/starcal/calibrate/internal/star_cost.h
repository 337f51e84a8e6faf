#pragma once
// Cost function of one identified star, shared by the joint fit and the covariance.
//
// Model (SPEC eq. 1, Smetanin et al. 2017), sensor coordinates in mm:
//     u - u0 + Du(u, v) = f X / Z,     v - v0 + Dv(u, v) = f Y / Z
// with (u, v) the MEASURED position of the star (sensor mm from the centre), (u0, v0) the
// principal point offset (mm), f the focal length (mm), (X, Y, Z) = R(q) d the catalogue
// direction d (ICRS axes, apparent place) rotated into the camera by cam_from_icrs q, and
// D = [Du; Dv] = M(s, t) G c the gauge-fixed polynomial distortion: M holds the monomials at
// the measured (s, t) = (u, v) / R, G = GaugeFixedPolynomial::full_from_free() (um per unit
// of c), c the free distortion parameters. Because (s, t) is measured, the two rows
// [M G_du ; M G_dv] (2 x num_free) are constants of the star, computed once (DistortionRows).
// Residual (dimensionless, whitened by the star's 1-sigma position error sigma in mm):
//     r = ( [u - u0 + Du - f X/Z ;  v - v0 + Dv - f Y/Z] ) / sigma
// Jacobians (analytic):
//     dr/du0 = [-1; 0] / sigma,  dr/dv0 = [0; -1] / sigma,  dr/df = -[X/Z; Y/Z] / sigma
//     dr/dc  = M G * 1e-3 / sigma           (G is in um, r in mm / sigma)
//     dr/dq  = -f / sigma * [1/Z 0 -X/Z^2; 0 1/Z -Y/Z^2] * dv/dq, with v = R(q) d and, for
//              q = (w, x) = (w, e):  v = (w^2 - e.e) d + 2 (e.d) e + 2 w (e x d)
//              dv/dw = 2 w d + 2 e x d,
//              dv/de = -2 d e^T + 2 e d^T + 2 (e.d) I - 2 w [d]_x
// Parameter blocks: q (4, Ceres quaternion order w, x, y, z, on the quaternion manifold),
// intrinsics [u0_mm, v0_mm, f_mm] (3), distortion c (num_free; absent for a pinhole fit).
#include <ceres/ceres.h>

#include <Eigen/Core>

namespace starcal::calibrate {

class StarCost : public ceres::CostFunction {
 public:
  // measured_mm: measured sensor position (mm); direction_icrs: unit vector; sigma_mm: 1-sigma
  // per axis; distortion_rows: the 2 x num_free rows M G (um per unit of c, row-major; pointer
  // kept, must outlive the cost) or nullptr for a pinhole (num_free = 0).
  StarCost(const Eigen::Vector2d& measured_mm, const Eigen::Vector3d& direction_icrs,
           double sigma_mm, const double* distortion_rows, int num_free);

  // The rows M G of a star from its monomial values (NumTerms each) and G (2N x num_free):
  // rows[0..K) = M G_du, rows[K..2K) = M G_dv.
  static void DistortionRows(const double* monomials, const Eigen::MatrixXd& full_from_free,
                             double* rows);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  // Residual and Jacobian with respect to a small rotation theta of the camera frame
  // (R -> exp([theta]_x) R), for covariance in the tangent space: 2 x (3 + 3 + num_free).
  void EvaluateTangent(const double* q, const double* intrinsics, const double* coeffs,
                       Eigen::Vector2d* residual, Eigen::MatrixXd* jacobian) const;

  // Residual and Jacobians as the joint solver uses them, without allocation: j_rotation (2 x 3)
  // with respect to a small rotation theta of the camera frame (as EvaluateTangent),
  // j_intrinsics (2 x 3) with respect to [u0, v0, f]; the distortion Jacobian is the constant
  // distortion rows (2 x num_free, row-major) times DistortionRowScale(). q must be unit.
  void Linearize(const double* q, const double* intrinsics, const double* coeffs, Eigen::Vector2d* residual,
                 Eigen::Matrix<double, 2, 3>* j_rotation, Eigen::Matrix<double, 2, 3>* j_intrinsics) const {
    LinearizeStar(measured_mm_, direction_, inv_sigma_, q, intrinsics, DistortionMm(coeffs), residual, j_rotation,
                  j_intrinsics);
  }
  // The same from a star's data and its distortion D (mm) at the measured position, without a
  // StarCost (no allocation: the joint solver's loop). inv_sigma_mm = 1 gives the residual in mm.
  static void LinearizeStar(const Eigen::Vector2d& measured_mm, const Eigen::Vector3d& direction_icrs,
                            double inv_sigma_mm, const double* q, const double* intrinsics,
                            const Eigen::Vector2d& distortion_mm, Eigen::Vector2d* residual,
                            Eigen::Matrix<double, 2, 3>* j_rotation, Eigen::Matrix<double, 2, 3>* j_intrinsics);
  // dr/dc = rows * DistortionRowScale() (G is in um, r in mm / sigma).
  double DistortionRowScale() const { return 1e-3 * inv_sigma_; }

  // Distortion (mm) at the measured position for coefficients c.
  Eigen::Vector2d DistortionMm(const double* coeffs) const;

 private:
  Eigen::Vector2d measured_mm_;
  Eigen::Vector3d direction_;
  double inv_sigma_;
  const double* rows_;
  int num_free_ = 0;
};

}  // namespace starcal::calibrate
