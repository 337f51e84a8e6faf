#include "starcal/identify/attitude_solver.h"

#include <Eigen/Cholesky>
#include <cmath>

#include "starcal/core/rotation.h"

namespace starcal::identify {

namespace {

// The normal matrix restricted to the fitted parameters.
Eigen::MatrixXd ActiveBlock(const Eigen::Matrix<double, 6, 6>& jtj, const std::vector<int>& active) {
  const int np = static_cast<int>(active.size());
  Eigen::MatrixXd a(np, np);
  for (int p = 0; p < np; ++p)
    for (int s = 0; s < np; ++s) a(p, s) = jtj(active[p], active[s]);
  return a;
}

}  // namespace

AttitudeSolution SolveAttitude(const AttitudeStars& in, const Eigen::Quaterniond& start,
                               const Eigen::Vector2d& principal_point, double focal_length,
                               const AttitudeSolverOptions& options) {
  AttitudeSolution out;
  const size_t n = in.position.size();
  std::vector<int> active = {0, 1, 2};
  if (options.fit_principal_point) active.insert(active.end(), {3, 4});
  if (options.fit_focal_length) active.push_back(5);
  const int np = static_cast<int>(active.size());
  Eigen::Quaterniond q = start.normalized();
  double u0 = principal_point.x(), v0 = principal_point.y(), f = focal_length;
  bool finite = n * 2 >= static_cast<size_t>(np) + 2;
  Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
  for (int iter = 0; finite && iter < options.max_iterations; ++iter) {
    jtj.setZero();
    Eigen::Matrix<double, 6, 1> jtr = Eigen::Matrix<double, 6, 1>::Zero();
    const Eigen::Matrix3d r = q.toRotationMatrix();
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d v = r * in.directions_icrs[i];
      const double X = v.x() / v.z(), Y = v.y() / v.z();
      const double w = in.sigma.empty() ? 1.0 : 1.0 / in.sigma[i];
      const Eigen::Vector2d res = (in.position[i] - Eigen::Vector2d(u0, v0) - f * Eigen::Vector2d(X, Y)) * w;
      Eigen::Matrix<double, 2, 6> j;
      // d(residual)/d(theta, c_x, c_y, f); the rotation part is minus d(f X/Z, f Y/Z)/dtheta.
      j << f * X * Y, -f * (1 + X * X), f * Y, -1, 0, -X,  //
          f * (1 + Y * Y), -f * X * Y, -f * X, 0, -1, -Y;
      j *= w;
      jtj += j.transpose() * j;
      jtr += j.transpose() * res;
    }
    Eigen::VectorXd b(np);
    for (int p = 0; p < np; ++p) b[p] = jtr[active[p]];
    const Eigen::VectorXd step = -ActiveBlock(jtj, active).ldlt().solve(b);
    if (!step.allFinite()) {
      finite = false;
      break;
    }
    Eigen::Matrix<double, 6, 1> full = Eigen::Matrix<double, 6, 1>::Zero();
    for (int p = 0; p < np; ++p) full[active[p]] = step[p];
    q = (QuaternionFromRotationVector(full.head<3>()) * q).normalized();
    u0 += full[3];
    v0 += full[4];
    f += full[5];
    if (full.head<3>().norm() < options.rotation_tolerance_rad &&
        full.tail<3>().norm() < options.length_tolerance)
      break;
  }
  if (finite) {
    const Eigen::MatrixXd cov = ActiveBlock(jtj, active).ldlt().solve(Eigen::MatrixXd::Identity(np, np));
    for (int p = 0; p < np; ++p)
      for (int s = 0; s < np; ++s) out.covariance(active[p], active[s]) = cov(p, s);
  }
  const Eigen::Matrix3d r = q.toRotationMatrix();
  out.residual.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d v = r * in.directions_icrs[i];
    out.residual[i] = in.position[i] - Eigen::Vector2d(u0, v0) - f * v.head<2>() / v.z();
    out.sum_sq += out.residual[i].squaredNorm();
  }
  out.ok = finite && std::isfinite(out.sum_sq);
  out.cam_from_icrs = q;
  out.principal_point = Eigen::Vector2d(u0, v0);
  out.focal_length = f;
  return out;
}

}  // namespace starcal::identify
