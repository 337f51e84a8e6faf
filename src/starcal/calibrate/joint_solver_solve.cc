// JointSolver::SolveOnce: the joint fit's robust least squares, a Levenberg-Marquardt on the
// reduced camera system.
//
// Unknowns: per frame i a small rotation theta_i (3) of its camera (R_i -> exp([theta_i]_x) R_i),
// and the shared camera vector p (CameraColumns: per-series u0, v0, f; the free coefficients;
// refraction). Cost 1/2 sum_k rho(|r_k|^2) over the used stars, r_k whitened (star_cost.h),
// rho the robust loss (Huber / Cauchy / none, scale a: rho(s) = s for s <= a^2 else
// 2 a sqrt(s) - a^2; rho(s) = a^2 log(1 + s / a^2)). Each iteration linearises every star
// (weight w_k = rho'(s_k), iteratively reweighted Gauss-Newton) and accumulates per frame
//     A_i = sum w J_th^T J_th (3 x 3),  B_i = sum w J_th^T J_p (3 x P),  g_i = sum w J_th^T r,
// and over all frames C = sum w J_p^T J_p (P x P), g_p = sum w J_p^T r. With the
// Levenberg-Marquardt damping D = diag(H) / mu (diagonal clamped to [1e-6, 1e32], as Ceres'
// LEVENBERG_MARQUARDT strategy does) the attitudes are eliminated (Schur complement):
//     (C + D_p - sum_i B_i^T (A_i + D_i)^-1 B_i) dp = -(g_p - sum_i B_i^T (A_i + D_i)^-1 g_i)
//     dtheta_i = -(A_i + D_i)^-1 (g_i + B_i dp).
// The step is kept when the cost falls by more than 1e-3 of the decrease the linear model
// predicts; mu then grows by 1 / max(1/3, 1 - (2 rho - 1)^3) (Nielsen), else it shrinks by a
// doubling factor. It stops when a kept step lowers the cost by less than
// options.function_tolerance of it, the step is below 1e-9 of the parameters, or after
// options.max_iterations.
//
// Why not Ceres here (it stays the interface of the cost functions, star_cost.h, and solves the
// test reference and the OpenCV export): memory per star is what the star
// needs (no Jacobian and no distortion rows are stored: per frame only A_i, B_i, g_i), and the
// coefficient part of J_p is a constant linear map of the star's features (its monomials and
// phase basis, SetDegree): J_c = s (f_x^T Px; f_y^T Py). So every coefficient product is summed
// in the smaller feature space and mapped once (sum w J_c^T J_c = Px^T (sum w s^2 f_x f_x^T) Px
// + the same for y), and the unit-weight part of that sum is the Gram matrix of the used stars'
// features, computed once per solve, plus (w - 1) terms for the few stars the loss down-weights;
// Ceres' Schur eliminator re-multiplied the full rows every iteration (issue 18).
// The per-frame sums run over fixed chunks of frames, added in chunk order: the result does
// not depend on the thread count.
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "starcal/calibrate/internal/joint_solver.h"

namespace starcal::calibrate::internal {

namespace {

constexpr double kInitialMu = 1e4;          // Ceres' initial trust-region radius
constexpr double kMinRelativeDecrease = 1e-3;
constexpr double kParameterTolerance = 1e-9;
constexpr double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;

// The state the solver changes, saved to try a step.
struct SolverState {
  std::vector<std::array<double, 4>> quats;
  std::vector<std::array<double, 3>> intrinsics;
  std::vector<double> coeffs;
  std::array<double, 3> zenith;
  std::array<double, 2> refraction_ab;
};

}  // namespace

void JointSolver::MarkUsedFrames() {
  // Frames with too few used stars are left out.
  const size_t nf = frames_.size();
  std::vector<int> count(nf, 0);
  for (const auto& p : stars_)
    if (p.used) ++count[p.frame];
  bool any = false;
  for (size_t i = 0; i < nf; ++i) {
    frame_used_[i] = count[i] >= options_.min_stars_per_frame;
    any = any || (frame_used_[i] && count[i] > 0);
  }
  if (!any) throw SolveError("no frame has enough identified stars to calibrate");
}

void JointSolver::SolveOnce() {
  MarkUsedFrames();
  const size_t nf = frames_.size();
  for (auto& q : quats_) {
    const Eigen::Quaterniond u = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    q = {u.w(), u.x(), u.y(), u.z()};
  }
  const int loss_kind = LossKind();
  CameraColumns cols = Columns();
  const int np = cols.np, nc = cols.nc, nr = cols.nr, co = cols.coeffs(), ro = cols.refraction();
  const FeatureGram gram = UsedFeatureGram();
  auto linearize = [&](NormalEquations* ne) {
    Accumulate(loss_kind, options_.loss_scale, gram, ne);
    cols = Columns();
  };

  // Columns the data do not reach (a held principal point, a series without a used frame).
  std::vector<bool> pinned(np, false);
  {
    std::vector<bool> series_used(cols.ns, false);
    for (size_t i = 0; i < nf; ++i)
      if (frame_used_[i]) series_used[series_index_.at(frames_[i]->series)] = true;
    for (int s = 0; s < cols.ns; ++s) {
      if (!series_used[s]) pinned[3 * s] = pinned[3 * s + 1] = pinned[3 * s + 2] = true;
      if (options_.hold_principal_point) pinned[3 * s] = pinned[3 * s + 1] = true;
    }
  }

  auto save = [&] { return SolverState{quats_, intrinsics_, coeffs_, zenith_, refraction_ab_}; };
  auto restore = [&](const SolverState& s) {
    quats_ = s.quats;
    intrinsics_ = s.intrinsics;
    coeffs_ = s.coeffs;
    zenith_ = s.zenith;
    refraction_ab_ = s.refraction_ab;
    UpdateRefracted();
  };
  // Applies the step (theta per frame, dp) to the current state.
  auto apply = [&](const Eigen::VectorXd& theta, const Eigen::VectorXd& dp) {
    for (size_t i = 0; i < nf; ++i) {
      if (!frame_used_[i]) continue;
      const Eigen::Vector3d t = theta.segment<3>(3 * i);
      const double angle = t.norm();
      const Eigen::Quaterniond dq =
          angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, t / angle)) : Eigen::Quaterniond::Identity();
      auto& q = quats_[i];
      const Eigen::Quaterniond u = (dq * Eigen::Quaterniond(q[0], q[1], q[2], q[3])).normalized();
      q = {u.w(), u.x(), u.y(), u.z()};
    }
    for (int s = 0; s < cols.ns; ++s)
      for (int j = 0; j < 3; ++j) intrinsics_[s][j] += dp[3 * s + j];
    for (int j = 0; j < nc; ++j) coeffs_[j] += dp[co + j];
    if (nr) {
      Eigen::Vector3d z = Eigen::Vector3d(zenith_[0], zenith_[1], zenith_[2]) + dp[ro] * cols.zenith_e1 +
                          dp[ro + 1] * cols.zenith_e2;
      z.normalize();
      zenith_ = {z.x(), z.y(), z.z()};
      refraction_ab_[0] += dp[ro + 2];
      if (nr == 4) refraction_ab_[1] += dp[ro + 3];
      UpdateRefracted();
    }
  };
  auto state_norm = [&] {
    double ss = 0;
    for (size_t i = 0; i < nf; ++i)
      if (frame_used_[i]) ss += 1.0;  // unit quaternions
    for (const auto& in : intrinsics_) ss += in[0] * in[0] + in[1] * in[1] + in[2] * in[2];
    for (int j = 0; j < nc; ++j) ss += coeffs_[j] * coeffs_[j];
    if (nr) ss += 1.0 + refraction_ab_[0] * refraction_ab_[0] + refraction_ab_[1] * refraction_ab_[1];
    return std::sqrt(ss);
  };

  NormalEquations ne, trial;
  linearize(&ne);
  if (!std::isfinite(ne.cost)) throw SolveError("joint fit failed: the cost at the start is not finite");
  const double initial_cost = ne.cost;
  double mu = kInitialMu, decrease = 2.0;
  int iterations = 1;
  std::string termination = "NO_CONVERGENCE";
  Eigen::VectorXd theta(3 * nf);
  std::vector<Eigen::Matrix3d> a_inv(nf);
  for (; iterations <= options_.max_iterations; ++iterations) {
    // The damped reduced system.
    auto damp = [&](double h) { return std::clamp(h, kMinDiagonal, kMaxDiagonal) / mu; };
    Eigen::MatrixXd s = ne.c;
    Eigen::VectorXd rhs = -ne.g;
    for (int j = 0; j < np; ++j) s(j, j) += damp(ne.c(j, j));
    for (size_t i = 0; i < nf; ++i) {
      if (!frame_used_[i]) continue;
      Eigen::Matrix3d ad = ne.a[i];
      for (int j = 0; j < 3; ++j) ad(j, j) += damp(ne.a[i](j, j));
      a_inv[i] = ad.inverse();
      const auto b = ne.b.middleRows<3>(3 * i);
      const Eigen::MatrixXd aib = a_inv[i] * b;
      s.noalias() -= b.transpose() * aib;
      rhs.noalias() += aib.transpose() * ne.g_frame.segment<3>(3 * i);
    }
    for (int j = 0; j < np; ++j)
      if (pinned[j]) {
        s.row(j).setZero();
        s.col(j).setZero();
        s(j, j) = 1.0;
        rhs[j] = 0.0;
      }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(s);
    Eigen::VectorXd dp = ldlt.solve(rhs);
    bool step_ok = ldlt.info() == Eigen::Success && dp.allFinite();
    double model_decrease = 0, step_ss = dp.squaredNorm();
    if (step_ok) {
      double quad = dp.dot(ne.c * dp), lin = ne.g.dot(dp);
      for (size_t i = 0; i < nf; ++i) {
        if (!frame_used_[i]) {
          theta.segment<3>(3 * i).setZero();
          continue;
        }
        const auto b = ne.b.middleRows<3>(3 * i);
        const Eigen::Vector3d bdp = b * dp;
        const Eigen::Vector3d t = -a_inv[i] * (ne.g_frame.segment<3>(3 * i) + bdp);
        theta.segment<3>(3 * i) = t;
        quad += t.dot(ne.a[i] * t) + 2.0 * t.dot(bdp);
        lin += ne.g_frame.segment<3>(3 * i).dot(t);
        step_ss += t.squaredNorm();
      }
      model_decrease = -(lin + 0.5 * quad);
      step_ok = theta.allFinite() && model_decrease > 0;
    }
    if (step_ok && std::sqrt(step_ss) <= kParameterTolerance * (state_norm() + kParameterTolerance)) {
      termination = "CONVERGENCE (parameter tolerance)";
      break;
    }
    bool accepted = false;
    if (step_ok) {
      const SolverState before = save();
      apply(theta, dp);
      linearize(&trial);
      const double actual = ne.cost - trial.cost;
      const double ratio = actual / model_decrease;
      if (std::isfinite(trial.cost) && ratio > kMinRelativeDecrease) {
        accepted = true;
        std::swap(ne, trial);
        mu /= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * ratio - 1.0, 3));
        decrease = 2.0;
        if (std::abs(actual) <= options_.function_tolerance * (ne.cost + actual)) {
          termination = "CONVERGENCE";
          ++iterations;
          break;
        }
      } else {
        restore(before);
        cols = Columns();
      }
    }
    if (!accepted) {
      mu /= decrease;
      decrease *= 2.0;
      if (mu < 1e-32) {
        termination = "CONVERGENCE (no step lowers the cost)";
        break;
      }
    }
  }
  iterations_ += iterations;
  solved_ = true;
  if (std::getenv("STARCAL_TRACE_SOLVER"))
    std::fprintf(stderr, "joint degree %d: LM reduced camera: Iterations: %d, Initial cost: %e, Final cost: %e, Termination: %s\n",
                 degree_, iterations, initial_cost, ne.cost, termination.c_str());
  UpdateRefracted();
}

}  // namespace starcal::calibrate::internal
