// JointSolver's normal equations: the stars linearised at the current solution and summed
// per frame and over the series (the model and the Levenberg-Marquardt that uses them:
// joint_solver_solve.cc). The coefficient part of J_p is a constant linear map of the star's
// features (its monomials and phase basis, SetDegree): J_c = s (f_x^T Px; f_y^T Py), so every
// coefficient product is summed in the smaller feature space and mapped once (sum w J_c^T J_c =
// Px^T (sum w s^2 f_x f_x^T) Px + the same for y); the unit-weight part of that sum is the Gram
// matrix of the used stars' features (UsedFeatureGram, once per solve), plus (w - 1) terms for
// the stars the loss down-weights. The sums run over fixed chunks of frames added in chunk order:
// the result does not depend on the thread count.
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <thread>

#include "starcal/calibrate/internal/joint_solver.h"

namespace starcal::calibrate::internal {

namespace {

constexpr int kFramesPerChunk = 8;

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

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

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
  StarCost::LinearizeStar(MeasuredMm(k), Direction(k), 1.0 / p.sigma_mm, quats_[p.frame].data(),
                          intrinsics_[out->series].data(), DistortionMm(k, out->fx, out->fy), &out->r,
                          &out->j_rotation, &out->j_intrinsics);
  if (!columns.nr) return;
  // The refraction Jacobians do not involve the distortion: the cost without its block.
  const RefractedStarCost rc(MeasuredMm(k), CatalogueDirection(k), p.sigma_mm, nullptr, 0);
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

ZenithSearchResult JointSolver::SearchForZenith() const {
  std::vector<int> column_of_frame(frames_.size(), -1);
  int m = 0;
  for (size_t i = 0; i < frames_.size(); ++i)
    if (frame_used_[i]) {
      column_of_frame[i] = m;
      m += 3;
    }
  const int intrinsics_col = m;
  const int nc = degree_ > 0 ? num_free_ : 0;
  m += 3 * static_cast<int>(intrinsics_.size()) + nc;
  std::vector<size_t> used;
  for (size_t k = 0; k < stars_.size(); ++k)
    if (stars_[k].used && frame_used_[stars_[k].frame]) used.push_back(k);
  if (static_cast<double>(2 * used.size()) * m > kMaxSearchJacobianEntries)
    throw SolveError(fmt::format("refraction: {} stars x {} parameters is too large for the zenith search; "
                                 "give a zenith start", used.size(), m));
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(2 * used.size(), m);
  Eigen::VectorXd r(2 * used.size());
  std::vector<ZenithSearchStar> search_stars;
  RefreshMappedCoefficients();
  const CameraColumns columns = Columns();
  StarLinearization lin;
  std::vector<double> rows(2 * std::max(nc, 1));
  for (size_t row = 0; row < used.size(); ++row) {
    const size_t k = used[row];
    const auto& p = stars_[k];
    const int s = series_index_.at(frames_[p.frame]->series);
    Linearize(k, columns, &lin);
    r.segment<2>(2 * row) = lin.r;
    j.block<2, 3>(2 * row, column_of_frame[p.frame]) = lin.j_rotation;
    j.block<2, 3>(2 * row, intrinsics_col + 3 * s) = lin.j_intrinsics;
    if (nc) {
      RowsFromFeatures(lin.fx, lin.fy, rows.data());
      j.block(2 * row, m - nc, 2, nc) =
          Eigen::Map<const Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor>>(rows.data(), 2, nc) * lin.row_scale;
    }
    const auto& q = quats_[p.frame];
    search_stars.push_back({CatalogueDirection(k), Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix(),
                            intrinsics_[s][2], p.sigma_mm});
  }
  return SearchZenith(search_stars, r, j, options_.refraction.min_elevation_deg * kDegToRad,
                      options_.refraction.search_points);
}

}  // namespace starcal::calibrate::internal
