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
// Why not Ceres here (Ceres still solves the frame fits): memory per star is what the star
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

constexpr int kFramesPerChunk = 8;
constexpr double kInitialMu = 1e4;          // Ceres' initial trust-region radius
constexpr double kMinRelativeDecrease = 1e-3;
constexpr double kParameterTolerance = 1e-9;
constexpr double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;


// rho(s) and rho'(s) of the loss named in JointOptions (Ceres' HuberLoss / CauchyLoss).
struct Loss {
  int kind = 0;  // 0 none, 1 huber, 2 cauchy
  double b = 1;  // scale squared
  void Eval(double s, double* rho, double* drho) const {
    if (kind == 1 && s > b) {
      const double r = std::sqrt(s);
      *rho = 2 * std::sqrt(b) * r - b;
      *drho = std::sqrt(b) / r;
    } else if (kind == 2) {
      *rho = b * std::log1p(s / b);
      *drho = 1.0 / (1.0 + s / b);
    } else {
      *rho = s;
      *drho = 1.0;
    }
  }
};

// Runs body(chunk) for chunks 0 .. n-1 on `threads` threads (each chunk on one thread).
template <typename Body>
void ForEachChunk(int n, int threads, Body body) {
  threads = std::max(1, std::min(threads, n));
  if (threads == 1) {
    for (int c = 0; c < n; ++c) body(c);
    return;
  }
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (int c = t; c < n; c += threads) body(c);
    });
  for (auto& th : pool) th.join();
}

}  // namespace

JointSolver::CameraColumns JointSolver::Columns() const {
  CameraColumns c;
  c.ns = static_cast<int>(intrinsics_.size());
  c.nc = degree_ > 0 ? num_free_ : 0;
  c.nr = refraction_active_ ? (options_.refraction.fit_b ? 4 : 3) : 0;
  c.np = 3 * c.ns + c.nc + c.nr;
  if (refraction_active_) {
    const Eigen::Vector3d zen(zenith_[0], zenith_[1], zenith_[2]);
    c.zenith_e1 = zen.unitOrthogonal();
    c.zenith_e2 = zen.cross(c.zenith_e1);
  }
  return c;
}

void JointSolver::Linearize(size_t k, const CameraColumns& columns, StarLinearization* out) const {
  const auto& p = stars_[k];
  out->series = series_of_frame_[p.frame];
  out->row_scale = 1e-3 / p.sigma_mm;  // StarCost::DistortionRowScale
  StarCost::LinearizeStar(p.measured_mm, Direction(k), 1.0 / p.sigma_mm, quats_[p.frame].data(),
                          intrinsics_[out->series].data(), DistortionMm(k, out->fx, out->fy), &out->r,
                          &out->j_rotation, &out->j_intrinsics);
  if (!columns.nr) return;
  // The refraction Jacobians do not involve the distortion: the cost without its block.
  const RefractedStarCost rc(p.measured_mm, directions_[k], p.sigma_mm, nullptr, 0);
  const double* params[4] = {quats_[p.frame].data(), intrinsics_[out->series].data(), zenith_.data(),
                             refraction_ab_.data()};
  double jz[6], jab[4], rr[2];
  double* jacs[4] = {nullptr, nullptr, jz, jab};
  rc.Evaluate(params, rr, jacs);
  const Eigen::Map<const Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> jzm(jz);
  const Eigen::Map<const Eigen::Matrix<double, 2, 2, Eigen::RowMajor>> jabm(jab);
  out->j_refraction.col(0) = jzm * columns.zenith_e1;
  out->j_refraction.col(1) = jzm * columns.zenith_e2;
  out->j_refraction.col(2) = jabm.col(0);
  out->j_refraction.col(3) = columns.nr == 4 ? Eigen::Vector2d(jabm.col(1)) : Eigen::Vector2d::Zero();
}

namespace {

// The state the solver changes, saved to try a step.
struct SolverState {
  std::vector<std::array<double, 4>> quats;
  std::vector<std::array<double, 3>> intrinsics;
  std::vector<double> coeffs;
  std::array<double, 3> zenith;
  std::array<double, 2> refraction_ab;
};

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace

JointSolver::FeatureGram JointSolver::UsedFeatureGram() const {
  const int nfeat = degree_ > 0 ? num_terms_ + num_harmonics_ : 0;
  FeatureGram gram{Eigen::MatrixXd::Zero(nfeat, nfeat), Eigen::MatrixXd::Zero(nfeat, nfeat)};
  if (!nfeat) return gram;
  const size_t nf = frames_.size();
  const int chunks = static_cast<int>((nf + kFramesPerChunk - 1) / kFramesPerChunk);
  std::vector<FeatureGram> part(chunks);
  ForEachChunk(chunks, options_.num_threads, [&](int ch) {
    part[ch] = {Eigen::MatrixXd::Zero(nfeat, nfeat), Eigen::MatrixXd::Zero(nfeat, nfeat)};
    RowMajorMatrix fx, fy;
    for (size_t i = ch * kFramesPerChunk; i < std::min(nf, size_t(ch + 1) * kFramesPerChunk); ++i) {
      if (!frame_used_[i]) continue;
      const size_t k0 = frame_first_star_[i], n = frame_first_star_[i + 1] - k0;
      fx.setZero(n, nfeat);
      fy.setZero(n, nfeat);
      for (size_t j = 0; j < n; ++j) {
        if (!stars_[k0 + j].used) continue;
        StarFeatures(k0 + j, fx.row(j).data(), fy.row(j).data());
        const double s = 1e-3 / stars_[k0 + j].sigma_mm;
        fx.row(j) *= s;
        fy.row(j) *= s;
      }
      part[ch].x.selfadjointView<Eigen::Lower>().rankUpdate(fx.transpose());
      part[ch].y.selfadjointView<Eigen::Lower>().rankUpdate(fy.transpose());
    }
  });
  for (const auto& p : part) {
    gram.x += p.x;
    gram.y += p.y;
  }
  for (Eigen::MatrixXd* m : {&gram.x, &gram.y}) {
    const Eigen::MatrixXd lower = *m;
    m->triangularView<Eigen::StrictlyUpper>() = lower.transpose();
  }
  return gram;
}

void JointSolver::Accumulate(int loss_kind, double loss_scale, const FeatureGram& gram, NormalEquations* ne) const {
  Loss loss;
  loss.kind = loss_kind;
  loss.b = loss_scale * loss_scale;
  RefreshMappedCoefficients();
  const CameraColumns cols = Columns();
  const int np = cols.np, nc = cols.nc, nr = cols.nr, co = cols.coeffs(), ro = cols.refraction();
  const int nfeat = nc ? num_terms_ + num_harmonics_ : 0;
  const size_t nf = frames_.size();
  const int chunks = static_cast<int>((nf + kFramesPerChunk - 1) / kFramesPerChunk);
  ne->a.assign(nf, Eigen::Matrix3d::Zero());
  ne->b.setZero(3 * nf, np);
  ne->g_frame.setZero(3 * nf);
  // Per chunk: C and g without the coefficient products, and those in feature space: the
  // (w - 1) s^2 f f^T corrections, sum w s f r and sum w s f j_refraction (x and y).
  struct Part {
    Eigen::MatrixXd c, corr_x, corr_y, fr_x, fr_y;
    Eigen::VectorXd g, fg_x, fg_y;
    double cost = 0;
  };
  std::vector<Part> parts(chunks);
  ForEachChunk(chunks, options_.num_threads, [&](int ch) {
    Part& P = parts[ch];
    P.c.setZero(np, np);
    P.g.setZero(np);
    P.corr_x.setZero(nfeat, nfeat);
    P.corr_y.setZero(nfeat, nfeat);
    P.fr_x.setZero(nfeat, nr);
    P.fr_y.setZero(nfeat, nr);
    P.fg_x.setZero(nfeat);
    P.fg_y.setZero(nfeat);
    StarLinearization L;
    // Per residual row of a frame (2 j: x, 2 j + 1: y): rotation and intrinsics Jacobians,
    // residual and weight (0 for unused stars); per star its features and w s.
    Eigen::Matrix<double, Eigen::Dynamic, 3> jt, ji, wjt, wji;
    Eigen::Matrix<double, Eigen::Dynamic, 3> tx, ty, ix, iy;  // w s times the x / y rows
    Eigen::VectorXd r, w, rx, ry;                             // rx, ry: w s r of the x / y rows
    RowMajorMatrix fx, fy;
    for (size_t i = ch * kFramesPerChunk; i < std::min(nf, size_t(ch + 1) * kFramesPerChunk); ++i) {
      if (!frame_used_[i]) continue;
      const size_t k0 = frame_first_star_[i], n = frame_first_star_[i + 1] - k0;
      const int s3 = 3 * series_of_frame_[i];
      jt.setZero(2 * n, 3);
      ji.setZero(2 * n, 3);
      r.setZero(2 * n);
      w.setZero(2 * n);
      if (nc) {
        tx.setZero(n, 3);
        ty.setZero(n, 3);
        ix.setZero(n, 3);
        iy.setZero(n, 3);
        rx.setZero(n);
        ry.setZero(n);
        fx.setZero(n, nfeat);
        fy.setZero(n, nfeat);
      }
      auto b = ne->b.middleRows<3>(3 * i);
      for (size_t j = 0; j < n; ++j) {
        const size_t k = k0 + j;
        if (!stars_[k].used) continue;
        Linearize(k, cols, &L);
        double rho, wk;
        loss.Eval(L.r.squaredNorm(), &rho, &wk);
        P.cost += 0.5 * rho;
        jt.middleRows<2>(2 * j) = L.j_rotation;
        ji.middleRows<2>(2 * j) = L.j_intrinsics;
        r.segment<2>(2 * j) = L.r;
        w.segment<2>(2 * j).setConstant(wk);
        if (nc) {
          const double ws = wk * L.row_scale;
          const Eigen::Map<const Eigen::RowVectorXd> fxk(L.fx, nfeat), fyk(L.fy, nfeat);
          fx.row(j) = fxk;
          fy.row(j) = fyk;
          tx.row(j) = ws * L.j_rotation.row(0);
          ty.row(j) = ws * L.j_rotation.row(1);
          ix.row(j) = ws * L.j_intrinsics.row(0);
          iy.row(j) = ws * L.j_intrinsics.row(1);
          rx[j] = ws * L.r[0];
          ry[j] = ws * L.r[1];
          if (wk != 1.0) {
            const double cw = (wk - 1.0) * L.row_scale * L.row_scale;
            P.corr_x.noalias() += cw * fxk.transpose() * fxk;
            P.corr_y.noalias() += cw * fyk.transpose() * fyk;
          }
          if (nr) {
            P.fr_x.noalias() += ws * fxk.transpose() * L.j_refraction.row(0).head(nr);
            P.fr_y.noalias() += ws * fyk.transpose() * L.j_refraction.row(1).head(nr);
          }
        }
        if (nr) {
          const auto jr = L.j_refraction.leftCols(nr);
          b.middleCols(ro, nr).noalias() += wk * L.j_rotation.transpose() * jr;
          P.c.block(s3, ro, 3, nr).noalias() += wk * L.j_intrinsics.transpose() * jr;
          P.c.block(ro, ro, nr, nr).noalias() += wk * jr.transpose() * jr;
          P.g.segment(ro, nr).noalias() += jr.transpose() * (wk * L.r);
        }
      }
      wjt = w.asDiagonal() * jt;
      wji = w.asDiagonal() * ji;
      ne->a[i].noalias() = wjt.transpose() * jt;
      ne->g_frame.segment<3>(3 * i).noalias() = wjt.transpose() * r;
      b.middleCols<3>(s3).noalias() = wjt.transpose() * ji;
      P.c.block<3, 3>(s3, s3).noalias() += wji.transpose() * ji;
      P.g.segment<3>(s3).noalias() += wji.transpose() * r;
      if (nc) {
        b.middleCols(co, nc).noalias() =
            (tx.transpose() * fx) * feature_map_x_ + (ty.transpose() * fy) * feature_map_y_;
        P.c.block(s3, co, 3, nc).noalias() +=
            (ix.transpose() * fx) * feature_map_x_ + (iy.transpose() * fy) * feature_map_y_;
        P.fg_x.noalias() += fx.transpose() * rx;
        P.fg_y.noalias() += fy.transpose() * ry;
      }
    }
  });
  ne->c.setZero(np, np);
  ne->g.setZero(np);
  ne->cost = 0;
  Eigen::MatrixXd feat_x = gram.x, feat_y = gram.y, fr_x = Eigen::MatrixXd::Zero(nfeat, nr),
                  fr_y = Eigen::MatrixXd::Zero(nfeat, nr);
  Eigen::VectorXd fg_x = Eigen::VectorXd::Zero(nfeat), fg_y = Eigen::VectorXd::Zero(nfeat);
  for (const Part& P : parts) {
    ne->c += P.c;
    ne->g += P.g;
    ne->cost += P.cost;
    if (nc) {
      feat_x += P.corr_x;
      feat_y += P.corr_y;
      fg_x += P.fg_x;
      fg_y += P.fg_y;
      fr_x += P.fr_x;
      fr_y += P.fr_y;
    }
  }
  if (nc) {
    ne->c.block(co, co, nc, nc).noalias() = feature_map_x_.transpose() * feat_x * feature_map_x_ +
                                            feature_map_y_.transpose() * feat_y * feature_map_y_;
    ne->g.segment(co, nc).noalias() = feature_map_x_.transpose() * fg_x + feature_map_y_.transpose() * fg_y;
    if (nr)
      ne->c.block(co, ro, nc, nr).noalias() = feature_map_x_.transpose() * fr_x + feature_map_y_.transpose() * fr_y;
  }
  // Only the upper blocks were summed (the diagonal blocks are whole): mirror them.
  const Eigen::MatrixXd upper = ne->c;
  ne->c.triangularView<Eigen::StrictlyLower>() = upper.transpose();
}

void JointSolver::SolveOnce() {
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
  for (auto& q : quats_) {
    const Eigen::Quaterniond u = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    q = {u.w(), u.x(), u.y(), u.z()};
  }
  const int loss_kind = options_.loss == "huber" ? 1 : options_.loss == "cauchy" ? 2 : 0;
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
      if (frame_used_[i]) series_used[series_index_.at(frames_[i].series)] = true;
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
