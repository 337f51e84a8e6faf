// JointSolver::Finish: covariance, camera in the documented gauge, per-frame and per-star outputs.
#include "starcal/calibrate/internal/joint_solver.h"

namespace starcal::calibrate::internal {

void JointSolver::Finish(CalibrationResult* result) {
  const int ns = static_cast<int>(intrinsics_.size());
  const int nc = degree_ > 0 ? static_cast<int>(coeffs_.size()) : 0;
  // Refraction: the zenith's two tangent axes, A and (when fitted) B.
  const int nr = refraction_active_ ? (options_.refraction.fit_b ? 4 : 3) : 0;
  const int np = 3 * ns + nc + nr;
  const size_t nf = frames_.size();
  // Normal equations in the tangent space of each attitude (unit weights), eliminated frame by
  // frame below.
  NormalEquations ne;
  Accumulate(0, 1.0, UsedFeatureGram(), &ne);  // (refreshes the mapped coefficients ResidualMm uses)
  std::vector<Eigen::Matrix3d>& a = ne.a;
  const Eigen::MatrixXd& c = ne.c;
  auto b = [&ne](size_t i) { return ne.b.middleRows<3>(3 * i); };  // B_i, 3 x np
  const double chi2 = 2.0 * ne.cost;
  double ss_mm2 = 0;
  int nobs = 0, rejected = 0;
  for (size_t k = 0; k < stars_.size(); ++k) {
    const auto& p = stars_[k];
    if (!frame_used_[p.frame]) continue;
    if (!p.used) {
      ++rejected;
      continue;
    }
    ss_mm2 += ResidualMm(k).squaredNorm();
    ++nobs;
  }
  // A held principal point: no information and no variance (its rows decoupled below).
  std::vector<int> held;
  if (options_.hold_principal_point)
    for (int s = 0; s < ns; ++s) held.insert(held.end(), {3 * s, 3 * s + 1});
  int used_frames = 0;
  Eigen::MatrixXd schur = c;
  std::vector<Eigen::Matrix3d> a_inv(nf, Eigen::Matrix3d::Zero());
  for (size_t i = 0; i < nf; ++i) {
    if (!frame_used_[i]) continue;
    ++used_frames;
    a_inv[i] = a[i].inverse();
    schur -= b(i).transpose() * a_inv[i] * b(i);
  }
  for (int i : held) {
    schur.row(i).setZero();
    schur.col(i).setZero();
    schur(i, i) = 1.0;
    ne.b.col(i).setZero();
  }
  const int total_params = 3 * used_frames + np - static_cast<int>(held.size());
  const int nres = 2 * nobs;
  const double uws = nres > total_params ? std::sqrt(chi2 / (nres - total_params)) : NAN;
  const double cov_scale = sigma_known_ ? 1.0 : uws * uws;
  Eigen::MatrixXd cov = schur.ldlt().solve(Eigen::MatrixXd::Identity(np, np)) * cov_scale;
  for (int i : held) cov(i, i) = 0.0;

  // The camera in the gauge of gauge.h. Several series: the pooled camera, x0, y0, f the
  // frame-weighted mean of the series' (each series' own in result->series), its covariance
  // propagated through that mean: T maps the solver's parameters to [x0, y0, f, c].
  std::vector<double> weight(ns, 0.0);
  for (const CalibrationFrame* fr : frames_) weight[series_index_.at(fr->series)] += 1.0 / nf;
  std::array<double, 3> in0 = {0, 0, 0};
  for (int s = 0; s < ns; ++s)
    for (int i = 0; i < 3; ++i) in0[i] += weight[s] * intrinsics_[s][i];
  Eigen::VectorXd full;
  const int nd = nc ? num_dist_ : 0;  // distortion part of the coefficients; the rest: pixel phase
  if (nc) full = gauge_->FullFromFree(Eigen::Map<const Eigen::VectorXd>(coeffs_.data(), nd));
  auto camera_for = [&](int s) {
    const auto& in = s < 0 ? in0 : intrinsics_[s];
    return nc ? camera::CameraModel::Polynomial(sensor_, in[2], {in[0], in[1]}, degree_, full)
              : camera::CameraModel::Pinhole(sensor_, in[2], {in[0], in[1]});
  };
  result->camera = camera_for(ns > 1 ? -1 : 0);
  result->camera_definition = ns > 1 ? "pooled: frame-weighted mean of the per-series x0, y0, f (fit.series), "
                                       "shared distortion"
                                     : "single series";
  result->parameter_names = {"principal_point_u_mm", "principal_point_v_mm", "focal_length_mm"};
  result->parameters.resize(3 + nd);
  result->parameters.head<3>() = Eigen::Vector3d(in0[0], in0[1], in0[2]);
  Eigen::MatrixXd t = Eigen::MatrixXd::Zero(3 + nd, np);
  for (int s = 0; s < ns; ++s)
    for (int i = 0; i < 3; ++i) t(i, 3 * s + i) = ns > 1 ? weight[s] : 1.0;
  for (int k = 0; k < nd; ++k) {
    result->parameter_names.push_back(fmt::format("distortion_free_{}_um", k + 1));
    result->parameters[3 + k] = coeffs_[k];
    t(3 + k, 3 * ns + k) = 1.0;
  }
  result->covariance = t * cov * t.transpose();
  if (nc) {
    const Eigen::MatrixXd g = gauge_->full_from_free();
    const Eigen::MatrixXd cf = g * cov.block(3 * ns, 3 * ns, nd, nd) * g.transpose();
    result->distortion_sigma_um = cf.diagonal().cwiseMax(0).cwiseSqrt();
  }
  result->pixel_phase = PixelPhaseCorrection();
  if (nc > nd) {
    const int kp = (nc - nd) / 2;
    PixelPhaseCorrection& pp = result->pixel_phase;
    pp.estimated = true;
    for (int h = 0; h < kp; ++h) {
      const int ix = nd + h, iy = nd + kp + h;
      pp.x_sin_px.push_back(coeffs_[ix]);
      pp.y_sin_px.push_back(coeffs_[iy]);
      pp.x_sigma_px.push_back(std::sqrt(std::max(0.0, cov(3 * ns + ix, 3 * ns + ix))));
      pp.y_sigma_px.push_back(std::sqrt(std::max(0.0, cov(3 * ns + iy, 3 * ns + iy))));
    }
  }
  result->series.clear();
  for (int s = 0; s < ns; ++s) {
    SeriesIntrinsics si;
    si.series = series_names_[s];
    si.principal_point_u_mm = intrinsics_[s][0];
    si.principal_point_v_mm = intrinsics_[s][1];
    si.focal_length_mm = intrinsics_[s][2];
    si.sigma_u_mm = std::sqrt(cov(3 * s, 3 * s));
    si.sigma_v_mm = std::sqrt(cov(3 * s + 1, 3 * s + 1));
    si.sigma_f_mm = std::sqrt(cov(3 * s + 2, 3 * s + 2));
    for (const CalibrationFrame* fr : frames_)
      if (series_index_.at(fr->series) == s) ++si.frames;
    result->series.push_back(si);
  }
  // Frames.
  result->frames.assign(nf, FrameSolution());
  std::vector<double> frame_ss(nf, 0.0);
  std::vector<int> frame_n(nf, 0);
  for (size_t k = 0; k < stars_.size(); ++k)
    if (stars_[k].used && frame_used_[stars_[k].frame]) {
      frame_ss[stars_[k].frame] += ResidualMm(k).squaredNorm();
      ++frame_n[stars_[k].frame];
    }
  for (size_t i = 0; i < nf; ++i) {
    FrameSolution& fs = result->frames[i];
    const auto& q = quats_[i];
    fs.cam_from_icrs = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
    fs.used = frame_used_[i];
    if (!fs.used) {
      fs.reason = fmt::format("fewer than {} usable stars", options_.min_stars_per_frame);
      continue;
    }
    // Attitude 1-sigma with the calibration held fixed (what the calibrated tracker reaches),
    // and the marginal including the uncertainty of the intrinsics.
    fs.attitude_sigma_rad = (a_inv[i] * cov_scale).diagonal().cwiseMax(0).cwiseSqrt();
    const Eigen::Matrix3d marginal =
        (a_inv[i] + a_inv[i] * b(i) * (cov / cov_scale) * b(i).transpose() * a_inv[i]) * cov_scale;
    fs.attitude_sigma_marginal_rad = marginal.diagonal().cwiseMax(0).cwiseSqrt();
    fs.stars_used = frame_n[i];
    fs.residual_rms_um = frame_n[i] ? std::sqrt(frame_ss[i] / (2.0 * frame_n[i])) * 1e3 : NAN;
  }
  // Stars.
  std::vector<camera::CameraModel> cameras;
  for (int s = 0; s < ns; ++s) cameras.push_back(camera_for(s));
  result->stars.clear();
  result->stars.reserve(stars_.size());
  double sigma_ss = 0;
  for (size_t k = 0; k < stars_.size(); ++k) {
    const auto& p = stars_[k];
    StarSolution st;
    st.frame = p.frame;
    st.star = p.star;
    st.used = p.used && frame_used_[p.frame];
    if (frame_used_[p.frame]) {
      st.residual_um = ResidualMm(k) * 1e3;
      const camera::CameraModel& cam = cameras[series_index_.at(frames_[p.frame]->series)];
      const Eigen::Vector3d v = result->frames[p.frame].cam_from_icrs * Direction(k);
      if (auto px = cam.PixelFromDirection(v)) st.predicted_px = *px;
    }
    if (st.used) sigma_ss += p.sigma_mm * p.sigma_mm;
    result->stars.push_back(st);
  }
  FitStatistics& fit = result->fit;
  fit.observations = nobs;
  fit.rejected = rejected;
  fit.residuals = nres;
  fit.parameters = total_params;
  fit.residual_rms_um = nobs ? std::sqrt(ss_mm2 / nres) * 1e3 : NAN;
  fit.expected_rms_um = nobs ? std::sqrt(sigma_ss / nobs) * 1e3 * std::sqrt(1.0 - double(total_params) / nres) : NAN;
  fit.unit_weight_sigma = uws;
  fit.iterations = iterations_;
  result->refraction = Refraction();
  if (nr) {
    const int c0 = 3 * ns + nc;
    auto sd = [&](int i) { return std::sqrt(std::max(0.0, cov(i, i))); };
    result->refraction.sigma_zenith_rad = std::sqrt(0.5 * (cov(c0, c0) + cov(c0 + 1, c0 + 1)));
    result->refraction.sigma_a_rad = sd(c0 + 2);
    if (nr == 4) result->refraction.sigma_b_rad = sd(c0 + 3);
  }
}

void JointSolver::FinishCameras(CalibrationResult* result) const {
  const int nd = degree_ > 0 ? num_dist_ : 0;
  Eigen::VectorXd full;
  if (nd) full = gauge_->FullFromFree(Eigen::Map<const Eigen::VectorXd>(coeffs_.data(), nd));
  result->series.clear();
  for (size_t s = 0; s < intrinsics_.size(); ++s) {
    SeriesIntrinsics si;
    si.series = series_names_[s];
    si.principal_point_u_mm = intrinsics_[s][0];
    si.principal_point_v_mm = intrinsics_[s][1];
    si.focal_length_mm = intrinsics_[s][2];
    result->series.push_back(si);
  }
  const auto& in = intrinsics_[0];
  result->camera = nd ? camera::CameraModel::Polynomial(sensor_, in[2], {in[0], in[1]}, degree_, full)
                      : camera::CameraModel::Pinhole(sensor_, in[2], {in[0], in[1]});
  result->refraction = Refraction();
  result->pixel_phase = PixelPhaseCorrection();
  const int kp = degree_ > 0 ? (num_free_ - num_dist_) / 2 : 0;
  result->pixel_phase.estimated = kp > 0;
  for (int h = 0; h < kp; ++h) {
    result->pixel_phase.x_sin_px.push_back(coeffs_[num_dist_ + h]);
    result->pixel_phase.y_sin_px.push_back(coeffs_[num_dist_ + kp + h]);
  }
}

double JointSolver::PinholeResidualsUm(std::vector<StarSolution>* stars) const {
  std::vector<std::array<double, 4>> quats = quats_;
  std::vector<std::array<double, 3>> intr = intrinsics_;
  const size_t nf = frames_.size();
  // The used stars of frame i: its range [frame_first_star_[i], [i + 1]) with the flag.
  auto used = [&](size_t k) { return stars_[k].used && frame_used_[stars_[k].frame]; };
  auto rotation = [&](size_t i) {
    return Eigen::Quaterniond(quats[i][0], quats[i][1], quats[i][2], quats[i][3]).normalized();
  };
  for (int round = 0; round < 4; ++round) {
    for (size_t i = 0; i < nf; ++i) {
      FrameFitInput in;
      for (size_t k = frame_first_star_[i]; k < frame_first_star_[i + 1]; ++k) {
        if (!used(k)) continue;
        in.measured_mm.push_back(MeasuredMm(k));
        in.directions_icrs.push_back(Direction(k));
        in.sigma_mm.push_back(stars_[k].sigma_mm);
      }
      if (in.measured_mm.size() < 3) continue;
      const auto& si = intr[series_index_.at(frames_[i]->series)];
      const FrameFitResult fit = FitFrame(in, rotation(i), si[0], si[1], si[2], false, false);
      if (fit.ok) quats[i] = {fit.cam_from_icrs.w(), fit.cam_from_icrs.x(), fit.cam_from_icrs.y(), fit.cam_from_icrs.z()};
    }
    std::vector<Eigen::Matrix3d> ata(intr.size(), Eigen::Matrix3d::Zero());
    std::vector<Eigen::Vector3d> atb(intr.size(), Eigen::Vector3d::Zero());
    for (size_t i = 0; i < nf; ++i) {
      const Eigen::Matrix3d r = rotation(i).toRotationMatrix();
      const int s = series_index_.at(frames_[i]->series);
      for (size_t k = frame_first_star_[i]; k < frame_first_star_[i + 1]; ++k) {
        if (!used(k)) continue;
        const Eigen::Vector3d v = r * Direction(k);
        const double w = 1.0 / (stars_[k].sigma_mm * stars_[k].sigma_mm);
        // u = u0 + f X/Z and v = v0 + f Y/Z: linear in (u0, v0, f).
        const Eigen::Vector3d ju(1, 0, v.x() / v.z()), jv(0, 1, v.y() / v.z());
        const Eigen::Vector2d m = MeasuredMm(k);
        ata[s] += w * (ju * ju.transpose() + jv * jv.transpose());
        atb[s] += w * (ju * m.x() + jv * m.y());
      }
    }
    for (size_t s = 0; s < intr.size(); ++s) {
      if (ata[s].determinant() <= 0) continue;
      const Eigen::Vector3d x = ata[s].ldlt().solve(atb[s]);
      intr[s] = {x[0], x[1], x[2]};
    }
  }
  double ss = 0;
  int n = 0;
  for (size_t k = 0; k < stars_.size(); ++k) {
    const auto& p = stars_[k];
    if (!frame_used_[p.frame]) continue;
    const auto& si = intr[series_index_.at(frames_[p.frame]->series)];
    const Eigen::Vector3d v = rotation(p.frame) * Direction(k);
    const Eigen::Vector2d r = (MeasuredMm(k) - Eigen::Vector2d(si[0], si[1]) - si[2] * v.head<2>() / v.z()) * 1e3;
    (*stars)[k].residual_uncorrected_um = r;
    if (p.used) {
      ss += r.squaredNorm();
      ++n;
    }
  }
  return n ? std::sqrt(ss / (2.0 * n)) : NAN;
}

}  // namespace starcal::calibrate::internal
