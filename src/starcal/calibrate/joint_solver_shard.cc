// JointSolver::ReduceAtCamera: one shard's reduced normal equations of the camera (shards.h).
//
// With the camera p held, the cost 1/2 sum_k rho(|r_k|^2) separates into one attitude problem
// per frame; each is solved by Gauss-Newton on its small rotation theta_i (the robust weights
// w_k = rho'(s_k) of the current residuals, iteratively reweighted):
//     theta_i = -A_i^-1 g_i,   A_i = sum w J_th^T J_th,  g_i = sum w J_th^T r.
// At those attitudes (g_i = 0) the attitudes are eliminated from the Gauss-Newton system of the
// whole problem (Schur complement, joint_solver_solve.cc):
//     S = sum_i (C_i - B_i^T A_i^-1 B_i),   g = sum_i (g_p,i - B_i^T A_i^-1 g_i),
// the reduced camera system of these frames; frames enter S and g as sums, so the reductions of
// disjoint shards add up to that of their union, and S dp = -g is the joint Gauss-Newton step of
// the camera (variable projection: the attitudes follow the camera).
#include <Eigen/Geometry>

#include "starcal/calibrate/internal/joint_solver.h"

namespace starcal::calibrate::internal {

namespace {
constexpr int kMaxAttitudeIterations = 20;
constexpr double kAttitudeStepToleranceRad = 1e-12;
}  // namespace

void JointSolver::FitAttitudesAtFixedCamera() {
  MarkUsedFrames();
  const size_t nf = frames_.size();
  const int loss_kind = LossKind();
  const FeatureGram gram = UsedFeatureGram();
  NormalEquations ne;
  for (int it = 0; it < kMaxAttitudeIterations; ++it) {
    Accumulate(loss_kind, options_.loss_scale, gram, &ne);
    double largest = 0;
    for (size_t i = 0; i < nf; ++i) {
      if (!frame_used_[i]) continue;
      const Eigen::Vector3d t = -ne.a[i].ldlt().solve(ne.g_frame.segment<3>(3 * i));
      if (!t.allFinite()) continue;
      largest = std::max(largest, t.norm());
      const double angle = t.norm();
      if (angle == 0) continue;
      const Eigen::Quaterniond dq(Eigen::AngleAxisd(angle, t / angle));
      auto& q = quats_[i];
      const Eigen::Quaterniond u = (dq * Eigen::Quaterniond(q[0], q[1], q[2], q[3])).normalized();
      q = {u.w(), u.x(), u.y(), u.z()};
    }
    if (largest < kAttitudeStepToleranceRad) break;
  }
}

void JointSolver::ReduceAtCamera(int degree, const std::array<double, 3>& intrinsics,
                                 const std::vector<double>& coeffs, Eigen::MatrixXd* information,
                                 Eigen::VectorXd* gradient, double* cost, double* chi2) {
  SetDegree(degree);
  if (degree > 0) {
    if (coeffs.size() != coeffs_.size())
      throw OptionsError(fmt::format("shard camera: degree {} has {} free coefficients, {} given", degree,
                                     coeffs_.size(), coeffs.size()));
    coeffs_ = coeffs;
  }
  for (auto& in : intrinsics_) in = intrinsics;
  for (auto& p : stars_) p.used = true;
  for (int round = 0; round <= options_.outlier_rounds; ++round) {
    FitAttitudesAtFixedCamera();
    if (round == options_.outlier_rounds || !RejectOutliers()) break;
  }
  MarkUsedFrames();
  NormalEquations ne;
  Accumulate(LossKind(), options_.loss_scale, UsedFeatureGram(), &ne);
  *information = ne.c;
  *gradient = ne.g;
  for (size_t i = 0; i < frames_.size(); ++i) {
    if (!frame_used_[i]) continue;
    const auto b = ne.b.middleRows<3>(3 * i);
    const Eigen::MatrixXd aib = ne.a[i].inverse() * b;
    information->noalias() -= b.transpose() * aib;
    gradient->noalias() -= aib.transpose() * ne.g_frame.segment<3>(3 * i);
  }
  *cost = ne.cost;
  double ss = 0;
  for (size_t k = 0; k < stars_.size(); ++k)
    if (stars_[k].used && frame_used_[stars_[k].frame]) {
      ss += ResidualMm(k).squaredNorm() / (stars_[k].sigma_mm * stars_[k].sigma_mm);
    }
  *chi2 = ss;
  solved_ = true;
}

}  // namespace starcal::calibrate::internal
